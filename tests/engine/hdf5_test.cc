#include "engine/hdf5.h"

#include <gtest/gtest.h>

#include <fstream>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "engine/eval.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

TEST(Hdf5, RoundTripOfDatasetsAndAttributes) {
  const fs::path path = testing::TempDir("h5_roundtrip") / "t.h5";
  {
    h5::File f = h5::File::Create(path);
    h5::Group g = f.CreateGroup("episodes").CreateGroup("7");
    const std::vector<float> robot = {1, 2, 3, 4, 5, 6, 7, 8, 9, 10};
    g.Write<float>("robot", robot, {2, 5});
    g.Write<int32_t>("ints", std::vector<int32_t>{-3, 0, 1 << 30}, {3});
    std::vector<uint8_t> mask(2 * 3 * 4);
    for (size_t i = 0; i < mask.size(); ++i) mask[i] = uint8_t(i % 2);
    g.Write<uint8_t>("mask", mask, {2, 3, 4});
    g.Write<float>("empty", std::vector<float>{}, {0, 3});
    g.SetAttr("scene", std::string("proc:4:16"));
    g.SetAttr("blank", std::string());
    g.SetAttr("steps", int64_t(123456789012));
    g.SetAttr("dist", 0.125);
    g.SetAttr("steps", int64_t(42));  // replaces
    f.SetAttr("format", "x/1");
    f.Flush();
  }
  const h5::File f = h5::File::Open(path);
  EXPECT_EQ(f.StringAttr("format"), "x/1");
  ASSERT_TRUE(f.Has("episodes"));
  EXPECT_FALSE(f.Has("nothing"));
  const h5::Group g = f.OpenGroup("episodes").OpenGroup("7");
  EXPECT_EQ(f.OpenGroup("episodes").Children(), std::vector<std::string>{"7"});
  std::vector<size_t> dims;
  EXPECT_EQ(g.Read<float>("robot", &dims), (std::vector<float>{1, 2, 3, 4, 5, 6, 7, 8, 9, 10}));
  EXPECT_EQ(dims, (std::vector<size_t>{2, 5}));
  EXPECT_EQ(g.Read<int32_t>("ints"), (std::vector<int32_t>{-3, 0, 1 << 30}));
  EXPECT_EQ(g.Read<double>("ints")[2], double(1 << 30));  // converted on read
  const auto mask = g.Read<uint8_t>("mask", &dims);
  EXPECT_EQ(dims, (std::vector<size_t>{2, 3, 4}));
  EXPECT_EQ(mask[5], 1);
  EXPECT_TRUE(g.Read<float>("empty", &dims).empty());
  EXPECT_EQ(dims, (std::vector<size_t>{0, 3}));
  EXPECT_EQ(g.StringAttr("scene"), "proc:4:16");
  EXPECT_EQ(g.StringAttr("blank"), "");
  EXPECT_EQ(g.IntAttr("steps"), 42);
  EXPECT_DOUBLE_EQ(g.DoubleAttr("dist"), 0.125);
  EXPECT_TRUE(g.HasAttr("dist"));
  EXPECT_EQ(g.AttrNames().size(), 4u);
  EXPECT_THROW(g.IntAttr("missing"), InputError);
  EXPECT_THROW(g.Read<float>("missing"), InputError);
  EXPECT_THROW(g.StringAttr("steps"), InputError);
}

TEST(Hdf5, BadFilesAreInputErrors) {
  const fs::path dir = testing::TempDir("h5_bad");
  EXPECT_THROW(h5::File::Open(dir / "none.h5"), InputError);
  WriteFileAtomic(dir / "junk.h5", "not hdf5 at all");
  try {
    h5::File::Open(dir / "junk.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("junk.h5"), std::string::npos);
  }
}

EvalRunConfig TrajConfig(const std::string& local) {
  EvalRunConfig c;
  c.eval.scenes = {"proc:4:16"};
  c.eval.peds = {3};
  c.eval.modes = {"coop", "uncoop"};
  c.eval.episodes = 3;
  c.eval.local = local;
  c.eval.num_envs = 4;
  c.eval.threads = 1;
  c.eval.trajectories = true;
  c.episode.max_steps = 50;
  c.episode.min_path_m = 2;
  c.episode.max_path_m = 6;
  return c;
}

EvalOptions Quiet(const fs::path& dir) {
  EvalOptions o;
  o.out_dir = dir;
  o.progress = false;
  return o;
}

TEST(Trajectories, WrittenByEvalAndReadBack) {
  const fs::path dir = testing::TempDir("h5_traj");
  ASSERT_TRUE(RunEval(TrajConfig("straight"), Quiet(dir / "s")).complete);
  ASSERT_TRUE(RunEval(TrajConfig("random"), Quiet(dir / "r")).complete);
  EXPECT_FALSE(fs::exists(dir / "s" / "trajectories.partial.h5"));
  const h5::File s = h5::File::Open(dir / "s" / "trajectories.h5");
  const h5::File r = h5::File::Open(dir / "r" / "trajectories.h5");
  EXPECT_EQ(s.StringAttr("format"), "socnav-trajectories/1");
  EXPECT_EQ(s.StringAttr("local"), "straight");
  const auto csv = ReadFile(dir / "s" / "episodes.csv");
  const auto names = s.OpenGroup("episodes").Children();
  ASSERT_EQ(names.size(), 6u);
  for (int k = 0; k < 6; ++k) {
    const h5::Group g = s.OpenGroup("episodes").OpenGroup(std::to_string(k));
    const h5::Group gr = r.OpenGroup("episodes").OpenGroup(std::to_string(k));
    std::vector<size_t> rd, pd, ad, wd;
    const auto robot = g.Read<float>("robot", &rd);
    const auto peds = g.Read<float>("peds_xy", &pd);
    const auto active = g.Read<uint8_t>("peds_active", &ad);
    const auto wps = g.Read<float>("waypoints", &wd);
    const int64_t steps = g.IntAttr("steps");
    EXPECT_EQ(rd, (std::vector<size_t>{size_t(steps) + 1, 5}));
    EXPECT_EQ(pd, (std::vector<size_t>{size_t(steps) + 1, 3, 2}));
    EXPECT_EQ(ad, (std::vector<size_t>{size_t(steps) + 1, 3}));
    ASSERT_EQ(wd.size(), 2u);
    EXPECT_EQ(wd[1], 3u);
    ASSERT_GE(wd[0], 1u);
    EXPECT_EQ(wps[0], 0.f);  // the first set is in force from step 0
    for (uint8_t a : active) EXPECT_EQ(a, 1);
    EXPECT_EQ(g.IntAttr("episode"), k);
    EXPECT_EQ(g.StringAttr("scene"), "proc:4:16");
    EXPECT_EQ(g.StringAttr("mode"), k < 3 ? "coop" : "uncoop");
    EXPECT_EQ(g.IntAttr("complete"), 1);
    EXPECT_EQ(g.IntAttr("success") + g.IntAttr("collision") + g.IntAttr("timeout"), 1);
    // The record in the attributes is the one in episodes.csv.
    std::istringstream in(csv);
    std::string line;
    for (int i = 0; i <= k + 1; ++i) std::getline(in, line);
    EXPECT_EQ(line.rfind(std::to_string(k) + ",", 0), 0u) << line;
    EXPECT_NE(line.find("," + std::to_string(steps) + ","), std::string::npos) << line;
    // Both planners start from identical states: robot pose and pedestrians at step 0.
    const auto robot_r = gr.Read<float>("robot");
    const auto peds_r = gr.Read<float>("peds_xy");
    for (int i = 0; i < 3; ++i) EXPECT_EQ(robot[i], robot_r[i]) << k;
    for (int i = 0; i < 6; ++i) EXPECT_EQ(peds[i], peds_r[i]) << k;
    EXPECT_EQ(g.DoubleAttr("goal_x"), gr.DoubleAttr("goal_x"));
    // The path: consecutive robot positions at most max speed * dt apart.
    for (int64_t t = 1; t <= steps; ++t) {
      const float dx = robot[5 * t] - robot[5 * (t - 1)],
                  dy = robot[5 * t + 1] - robot[5 * (t - 1) + 1];
      EXPECT_LE(std::hypot(dx, dy), 0.05f + 1e-4f);
    }
  }
}

TEST(Trajectories, ResumedRunHasEveryEpisode) {
  const fs::path dir = testing::TempDir("h5_resume");
  EvalOptions o = Quiet(dir);
  o.stop_after = 2;
  EXPECT_FALSE(RunEval(TrajConfig("straight"), o).complete);
  EXPECT_TRUE(fs::exists(dir / "trajectories.partial.h5"));
  o.stop_after = -1;
  const EvalResult r = RunEval(TrajConfig("straight"), o);
  ASSERT_TRUE(r.complete);
  EXPECT_GE(r.resumed, 2);
  const h5::File f = h5::File::Open(dir / "trajectories.h5");
  EXPECT_EQ(f.OpenGroup("episodes").Children().size(), 6u);
}

}  // namespace
}  // namespace socnav
