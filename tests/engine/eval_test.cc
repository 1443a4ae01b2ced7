#include "engine/eval.h"

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "core/error.h"
#include "core/files.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

// A small protocol: 2 generated maps, 2 counts, both modes, 2 episodes each (16 episodes),
// short episodes so a run takes well under a second.
EvalRunConfig SmallConfig() {
  EvalRunConfig c;
  c.eval.scenes = {"proc:4:16", "proc:5:16"};
  c.eval.peds = {2, 4};
  c.eval.modes = {"coop", "uncoop"};
  c.eval.episodes = 2;
  c.eval.local = "straight";
  c.eval.num_envs = 3;
  c.eval.threads = 1;
  c.episode.max_steps = 60;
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

std::string Read(const fs::path& p) { return ReadFile(p); }

TEST(EvalEpisodes, KeysDependOnSceneCountAndIndexOnly) {
  EvalRunConfig c = SmallConfig();
  const auto maps = ResolveEvalConfig(c).maps;
  const auto list = MakeEpisodeList(c, maps);
  ASSERT_EQ(list.size(), 16u);
  // Same (scene, peds, i) in both modes: the same key apart from the mode.
  for (const auto& a : list)
    for (const auto& b : list) {
      if (a.ordinal == b.ordinal) continue;
      const bool same_episode =
          a.scene == b.scene && a.num_peds == b.num_peds && a.key.index == b.key.index;
      if (same_episode) {
        EXPECT_NE(a.cooperative, b.cooperative);
      } else {
        EXPECT_NE(a.key.index, b.key.index) << a.ordinal << " " << b.ordinal;
      }
    }
  // Another local planner or global planner changes nothing in the list.
  EvalRunConfig d = c;
  d.eval.local = "random";
  d.global.planner = "none";
  d.global.latency_steps = 7;
  const auto list2 = MakeEpisodeList(d, maps);
  for (size_t i = 0; i < list.size(); ++i) {
    EXPECT_EQ(list[i].key.index, list2[i].key.index);
    EXPECT_EQ(list[i].key.seed, list2[i].key.seed);
  }
  // The index depends on the scene, the count and the episode number, each on its own.
  const uint64_t base = EvalEpisodeIndex("Rs", 3, 7);
  EXPECT_NE(base, EvalEpisodeIndex("Rs", 3, 8));
  EXPECT_NE(base, EvalEpisodeIndex("Rs", 4, 7));
  EXPECT_NE(base, EvalEpisodeIndex("Merom_1", 3, 7));
  EXPECT_LT(EvalEpisodeIndex("Beechwood_1", 10, 49), uint64_t(1) << 63);
}

TEST(EvalEpisodes, EveryPlannerAndModeFacesTheSameStart) {
  EvalRunConfig c = SmallConfig();
  const ResolvedEval r = ResolveEvalConfig(c);
  const auto list = MakeEpisodeList(r.config, r.maps);
  BatchEnv a(r.config, 1, r.maps), b(r.config, 2, r.maps);
  a.set_auto_reset(false);
  b.set_auto_reset(false);
  for (const auto& ep : list) {
    a.ResetEnv(0, ep.key);
    b.ResetEnv(1, ep.key);
    EXPECT_EQ(a.robot(0).x, b.robot(1).x);
    EXPECT_EQ(a.robot(0).y, b.robot(1).y);
    EXPECT_EQ(a.robot(0).yaw, b.robot(1).yaw);
    EXPECT_EQ(a.goal(0).x, b.goal(1).x);
    for (int k = 0; k < kVectorObsSize; ++k)
      EXPECT_EQ(a.vector_obs()[k], b.vector_obs()[kVectorObsSize + k]) << ep.ordinal;
    for (int i = 1; i <= ep.num_peds; ++i) {
      EXPECT_EQ(a.crowd().px[a.crowd().Slot(0, i)], b.crowd().px[b.crowd().Slot(1, i)]);
      EXPECT_EQ(a.crowd().py[a.crowd().Slot(0, i)], b.crowd().py[b.crowd().Slot(1, i)]);
    }
  }
  // Coop and uncoop versions of an episode start the robot at the same pose.
  for (const auto& ep : list) {
    if (!ep.cooperative) continue;
    EpisodeKey k = ep.key;
    a.ResetEnv(0, k);
    k.cooperative = false;
    b.ResetEnv(0, k);
    EXPECT_EQ(a.robot(0).x, b.robot(0).x);
    EXPECT_EQ(a.robot(0).yaw, b.robot(0).yaw);
    EXPECT_EQ(a.goal(0).y, b.goal(0).y);
  }
}

// Column `name` of episodes.csv, per row.
std::vector<std::string> CsvColumn(const std::string& csv, const std::string& name) {
  std::vector<std::vector<std::string>> rows;
  std::istringstream in(csv);
  std::string line;
  while (std::getline(in, line)) {
    std::vector<std::string> cells;
    std::string cur;
    for (char ch : line + ",") {
      if (ch == ',') {
        cells.push_back(cur);
        cur.clear();
      } else {
        cur += ch;
      }
    }
    rows.push_back(cells);
  }
  std::vector<std::string> out;
  size_t col = 0;
  while (col < rows[0].size() && rows[0][col] != name) ++col;
  for (size_t r = 1; r < rows.size(); ++r) out.push_back(rows[r].at(col));
  return out;
}

TEST(EvalRun, StraightAndRandomFaceIdenticalEpisodes) {
  const fs::path dir = testing::TempDir("eval_planners");
  EvalRunConfig c = SmallConfig();
  ASSERT_TRUE(RunEval(c, Quiet(dir / "straight")).complete);
  c.eval.local = "random";
  ASSERT_TRUE(RunEval(c, Quiet(dir / "random")).complete);
  const std::string s = Read(dir / "straight" / "episodes.csv"),
                    r = Read(dir / "random" / "episodes.csv");
  EXPECT_NE(s, r);
  for (const char* col :
       {"episode", "scene", "seed", "index", "peds", "coop", "geodesic_m", "mode"})
    EXPECT_EQ(CsvColumn(s, col), CsvColumn(r, col)) << col;
  EXPECT_NE(CsvColumn(s, "path_length_m"), CsvColumn(r, "path_length_m"));
}

TEST(EvalRun, OutcomesSumToOneHundredAndOutputsAreComplete) {
  const fs::path dir = testing::TempDir("eval_sum");
  const EvalResult res = RunEval(SmallConfig(), Quiet(dir));
  ASSERT_TRUE(res.complete);
  EXPECT_EQ(res.done, 16);
  for (const char* f : {"config.yaml", "episodes.csv", "summary.json", "table.md"})
    EXPECT_TRUE(fs::exists(dir / f)) << f;
  EXPECT_FALSE(fs::exists(dir / "episodes.partial.jsonl"));
  const auto s = nlohmann::json::parse(Read(dir / "summary.json"));
  std::vector<nlohmann::json> groups = {s["pooled"]};
  for (const char* g : {"by_mode", "by_peds", "by_scene"})
    for (const auto& [k, v] : s[g].items()) groups.push_back(v);
  for (const auto& [k, v] : s["by_scene"].items())
    for (const auto& [m, mv] : v["by_mode"].items()) groups.push_back(mv);
  for (const auto& g : groups) {
    EXPECT_EQ(g["success"].get<int>() + g["collision"].get<int>() + g["timeout"].get<int>(),
              g["episodes"].get<int>());
    EXPECT_NEAR(g["sr"].get<double>() + g["co"].get<double>() + g["to"].get<double>(), 100.0, 1e-3);
  }
  EXPECT_EQ(s["pooled"]["episodes"], 16);
  EXPECT_EQ(s["by_mode"]["coop"]["episodes"], 8);
  EXPECT_EQ(s["by_peds"]["4"]["episodes"], 8);
  EXPECT_EQ(s["by_scene"]["proc:5:16"]["by_mode"]["uncoop"]["episodes"], 4);
  // One CSV row per episode, in list order.
  const auto ord = CsvColumn(Read(dir / "episodes.csv"), "episode");
  ASSERT_EQ(ord.size(), 16u);
  for (size_t i = 0; i < ord.size(); ++i) EXPECT_EQ(ord[i], std::to_string(i));
  const std::string table = Read(dir / "table.md");
  EXPECT_NE(table.find("| planner | CoOp SR | UnCoOp SR | SR | TS | PSV | CO | TO |"),
            std::string::npos)
      << table;
  EXPECT_NE(table.find("| straight |"), std::string::npos);
  EXPECT_NE(table.find("| proc:4:16 |"), std::string::npos);
}

TEST(EvalSummary, CountsAndMeans) {
  EvalRunConfig c = SmallConfig();
  const auto list = MakeEpisodeList(c, c.eval.scenes);
  // 0: success in 100 steps, 1: success in 50, 2: collision, 3: timeout at 60.
  std::vector<EvalOutcome> o = {{0, true, false, false, 100, 10},
                                {1, true, false, false, 50, 0},
                                {2, false, true, false, 20, 20},
                                {3, false, false, true, 60, 0}};
  const auto s = Summarize(c, list, o);
  EXPECT_DOUBLE_EQ(s["pooled"]["sr"].get<double>(), 50.0);
  EXPECT_DOUBLE_EQ(s["pooled"]["co"].get<double>(), 25.0);
  EXPECT_DOUBLE_EQ(s["pooled"]["to"].get<double>(), 25.0);
  EXPECT_DOUBLE_EQ(s["pooled"]["ts"].get<double>(), 75.0);  // successful episodes only
  EXPECT_NEAR(s["pooled"]["psv"].get<double>(), 100.0 * 30 / 230, 1e-4);
  // Episodes 0, 1 are coop, 2, 3 uncoop (2 per mode), all on the first scene with 2 peds.
  EXPECT_DOUBLE_EQ(s["by_mode"]["coop"]["sr"].get<double>(), 100.0);
  EXPECT_TRUE(s["by_mode"]["uncoop"]["ts"].is_null());
  EXPECT_NE(FormatTable(s).find(
                "| straight | 100.00 | 0.00 | 50.00 | 75.00 | 13.04 | 25.00 | 25.00 | 4 |"),
            std::string::npos)
      << FormatTable(s);
}

TEST(EvalRun, ByteIdenticalTwiceAndIndependentOfEnvsAndThreads) {
  const fs::path dir = testing::TempDir("eval_det");
  EvalRunConfig c = SmallConfig();
  ASSERT_TRUE(RunEval(c, Quiet(dir / "a")).complete);
  ASSERT_TRUE(RunEval(c, Quiet(dir / "b")).complete);
  c.eval.num_envs = 1;
  ASSERT_TRUE(RunEval(c, Quiet(dir / "c")).complete);
  c.eval.num_envs = 7;
  c.eval.threads = 2;
  ASSERT_TRUE(RunEval(c, Quiet(dir / "d")).complete);
  for (const char* f : {"summary.json", "episodes.csv", "table.md"}) {
    const std::string a = Read(dir / "a" / f);
    EXPECT_EQ(a, Read(dir / "b" / f)) << f;
    EXPECT_EQ(a, Read(dir / "c" / f)) << f;
    EXPECT_EQ(a, Read(dir / "d" / f)) << f;
  }
}

// With global planners that fall back (a pedestrian in a doorway), on the true map and on the
// robot's belief: a slot's next episode is not held back by its last one's fallback backoff,
// so the records do not depend on how many slots share the work.
TEST(EvalRun, ReplanningIndependentOfEnvs) {
  const fs::path dir = testing::TempDir("eval_det_replan");
  for (const char* knowledge : {"full", "observed"}) {
    EvalRunConfig c = SmallConfig();
    c.eval.scenes = {"Rs", "proc:5:16"};
    c.maps.dir = testing::IgibsonMapsDir().string();
    if (c.maps.dir.empty()) c.eval.scenes = {"proc:4:16", "proc:5:16"};
    c.eval.peds = {8};
    c.eval.episodes = 12;
    c.episode.max_steps = 200;
    c.episode.max_path_m = 12;
    c.global.planner = "astar";
    c.global.map_knowledge = knowledge;
    c.global.fallback_backoff_steps = 50;
    c.eval.num_envs = 1;
    ASSERT_TRUE(RunEval(c, Quiet(dir / knowledge / "one")).complete);
    c.eval.num_envs = 16;
    ASSERT_TRUE(RunEval(c, Quiet(dir / knowledge / "many")).complete);
    const std::string one = Read(dir / knowledge / "one" / "episodes.csv");
    EXPECT_EQ(one, Read(dir / knowledge / "many" / "episodes.csv")) << knowledge;
  }
}

TEST(EvalRun, ResumeAfterInterruptionGivesTheSameFiles) {
  const fs::path dir = testing::TempDir("eval_resume");
  EvalRunConfig c = SmallConfig();
  ASSERT_TRUE(RunEval(c, Quiet(dir / "whole")).complete);

  EvalOptions o = Quiet(dir / "parts");
  o.stop_after = 5;
  EvalResult r = RunEval(c, o);
  EXPECT_FALSE(r.complete);
  EXPECT_GE(r.done, 5);
  EXPECT_TRUE(fs::exists(dir / "parts" / "episodes.partial.jsonl"));
  EXPECT_FALSE(fs::exists(dir / "parts" / "summary.json"));
  // A kill in the middle of a line leaves a torn last line: it is dropped and redone.
  {
    std::ofstream f(dir / "parts" / "episodes.partial.jsonl", std::ios::app);
    f << "{\"episode\": 9, \"csv\": \"tor";
  }
  // Resume with other env and thread counts (they do not change results).
  c.eval.num_envs = 2;
  o.stop_after = 4;
  r = RunEval(c, o);
  EXPECT_FALSE(r.complete);
  EXPECT_GE(r.resumed, 5);
  o.stop_after = -1;
  r = RunEval(c, o);
  ASSERT_TRUE(r.complete);
  EXPECT_GE(r.resumed, 9);
  EXPECT_FALSE(fs::exists(dir / "parts" / "episodes.partial.jsonl"));
  for (const char* f : {"summary.json", "episodes.csv", "table.md"})
    EXPECT_EQ(Read(dir / "whole" / f), Read(dir / "parts" / f)) << f;
}

TEST(EvalRun, RefusesAFinishedRunOrAnotherConfigUnlessForced) {
  const fs::path dir = testing::TempDir("eval_refuse");
  EvalRunConfig c = SmallConfig();
  ASSERT_TRUE(RunEval(c, Quiet(dir / "done")).complete);
  EXPECT_THROW(RunEval(c, Quiet(dir / "done")), UsageError);
  EvalOptions force = Quiet(dir / "done");
  force.force = true;
  EXPECT_TRUE(RunEval(c, force).complete);

  EvalOptions o = Quiet(dir / "part");
  o.stop_after = 3;
  EXPECT_FALSE(RunEval(c, o).complete);
  EvalRunConfig other = c;
  other.eval.episodes = 3;
  try {
    RunEval(other, o);
    FAIL() << "expected a refusal";
  } catch (const UsageError& e) {
    EXPECT_NE(std::string(e.what()).find("another config"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("episodes: 2"), std::string::npos) << e.what();
  }
}

TEST(EvalConfig, BadValuesAreConfigErrors) {
  EvalRunConfig c = SmallConfig();
  c.eval.modes = {"coop", "mixed"};
  EXPECT_THROW(ResolveEvalConfig(c), ConfigError);
  c = SmallConfig();
  c.eval.peds = {};
  EXPECT_THROW(ResolveEvalConfig(c), ConfigError);
  c = SmallConfig();
  c.eval.scenes = {"proc:4:16", "proc:4:16"};
  EXPECT_THROW(ResolveEvalConfig(c), ConfigError);
  // The resolved world follows eval; the global planner runs in eval mode.
  c = SmallConfig();
  c.global.mode = "train";
  const ResolvedEval r = ResolveEvalConfig(c);
  EXPECT_EQ(r.config.global.mode, "eval");
  EXPECT_EQ(r.config.crowd.peds_max, 4);
  EXPECT_EQ(r.config.crowd.peds_min, 2);
  // auto: igibson when its test maps are found, proc otherwise -- and the note says which.
  c.eval.scenes.clear();
  c.eval.scene_set = "auto";
  const ResolvedEval a = ResolveEvalConfig(c);
  EXPECT_EQ(a.maps.size(), 6u);
  EXPECT_NE(a.scene_note.find("auto"), std::string::npos);
  EXPECT_EQ(a.config.eval.scene_set, testing::IgibsonMapsDir().empty() ? "proc" : "igibson")
      << a.scene_note;
}

}  // namespace
}  // namespace socnav
