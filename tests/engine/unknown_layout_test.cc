// global.map_knowledge observed (issue 31): the robot plans on what its rays have shown it.
#include <gtest/gtest.h>

#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "../test_util.h"
#include "engine/policies.h"
#include "engine/replanner.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

// A ROS map (0.1 m cells, 16 x 12 m) of corridors 1.2 m wide: a U (B up the left side, C along
// the top, D down the right side) and a spur A from B's foot toward D that ends 1 m short of it,
// in a wall the robot cannot see from B's foot (A is 11 m long; the sensor reaches 5 m).
fs::path WriteDeadEnd(const fs::path& dir) {
  const int w = 160, h = 120;
  auto in = [](double x, double y, double x0, double x1, double y0, double y1) {
    return x >= x0 && x < x1 && y >= y0 && y < y1;
  };
  std::string pixels(size_t(w) * h, char(0));
  for (int row = 0; row < h; ++row)
    for (int col = 0; col < w; ++col) {
      const double x = (col + 0.5) * 0.1, y = (h - 1 - row + 0.5) * 0.1;  // row 0 is the top
      const bool free = in(x, y, 1.0, 12.8, 1.4, 2.6) || in(x, y, 1.0, 2.2, 1.4, 10.6) ||
                        in(x, y, 1.0, 15.0, 9.4, 10.6) || in(x, y, 13.8, 15.0, 1.4, 10.6);
      if (free) pixels[size_t(row) * w + col] = char(254);
    }
  FILE* f = std::fopen((dir / "deadend.pgm").c_str(), "wb");
  std::fprintf(f, "P5\n%d %d\n255\n", w, h);
  std::fwrite(pixels.data(), 1, pixels.size(), f);
  std::fclose(f);
  f = std::fopen((dir / "deadend.yaml").c_str(), "w");
  std::fprintf(f,
               "image: deadend.pgm\nresolution: 0.1\norigin: [0.0, 0.0, 0.0]\nnegate: 0\n"
               "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  std::fclose(f);
  return dir / "deadend.yaml";
}

WorldConfig DeadEndWorld(const std::string& knowledge, const std::string& prior) {
  WorldConfig c;
  c.env.threads = 1;
  c.crowd.peds_min = c.crowd.peds_max = 0;
  c.episode.min_path_m = 26;  // only the far ends of the U are this far apart ...
  c.episode.max_path_m = 31;
  c.episode.max_steps = 3000;
  c.global.map_knowledge = knowledge;
  c.global.observed_prior = prior;
  c.global.prior_cost = 100;  // a wall in the prior is worth a long detour
  c.global.planner = "astar";
  c.global.mode = "eval";
  return c;
}

struct DeadEndRun {
  EpisodeRecord record;
  double deepest_x = 0;  // the furthest the robot went along the spur A (x < 13 m)
};

DeadEndRun RunDeadEnd(const std::string& map, const std::string& knowledge,
                      const std::string& prior = "none") {
  const WorldConfig world = DeadEndWorld(knowledge, prior);
  BatchEnv env(world, 1, {map});
  env.set_auto_reset(false);
  Replanner replanner(world.global, env);
  // ... and of those, the episode that starts at B's foot and ends at D's.
  EpisodeKey key;
  for (key.index = 0; key.index < 500; ++key.index) {
    env.ResetEnv(0, key);
    if (env.robot(0).x < 2.2 && env.robot(0).y < 2.6 && env.goal(0).x > 13.8 && env.goal(0).y < 2.6)
      break;
  }
  EXPECT_LT(key.index, 500u) << "no episode from B's foot to D's";
  replanner.Update(env);
  DeadEndRun run;
  for (int t = 0; t < world.episode.max_steps && !env.done()[0]; ++t) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, t);
    env.Step();
    if (env.finished().empty()) {
      const RobotState& r = env.robot(0);
      if (r.y < 2.6 && r.x < 13.0) run.deepest_x = std::max(run.deepest_x, r.x);
    } else {
      run.record = env.finished()[0];
    }
    replanner.Update(env);
  }
  replanner.Drain();
  return run;
}

TEST(UnknownLayout, ObservedDiscoversTheDeadEndAndReplansWhereFullNeverEntersIt) {
  const fs::path dir = testing::TempDir("deadend");
  const std::string map = WriteDeadEnd(dir).string();

  const DeadEndRun full = RunDeadEnd(map, "full");
  EXPECT_TRUE(full.record.success);
  EXPECT_EQ(full.record.discovery_replans, 0);
  EXPECT_LT(full.deepest_x, 3.0) << "with the map known, the robot turns up B at once";

  const DeadEndRun observed = RunDeadEnd(map, "observed");
  EXPECT_TRUE(observed.record.success) << "steps " << observed.record.steps;
  EXPECT_GE(observed.record.discovery_replans, 1);
  EXPECT_GT(observed.deepest_x, 6.0) << "not knowing the layout, it first heads down the spur";
  // Not knowing costs path: the detour into the spur and back.
  EXPECT_GT(observed.record.path_length_m, full.record.path_length_m + 5.0);
  fs::remove_all(dir);
}

TEST(UnknownLayout, ABlurredPriorShowsTheDeadEndsWallBeforeAnyRaySeesIt) {
  const fs::path dir = testing::TempDir("deadend-prior");
  const std::string map = WriteDeadEnd(dir).string();
  const DeadEndRun prior = RunDeadEnd(map, "observed", "blurred");
  EXPECT_TRUE(prior.record.success) << "steps " << prior.record.steps;
  EXPECT_LT(prior.deepest_x, 3.0) << "the coarse floor plan shows the spur's end wall";
  // It still discovers the walls' exact places (replanning around their bands), but it drives
  // about the path it would with the map known, not the detour into the spur.
  const DeadEndRun full = RunDeadEnd(map, "full");
  EXPECT_LT(prior.record.path_length_m, full.record.path_length_m + 2.0);
  fs::remove_all(dir);
}

// Poses and records of a few observed episodes: the same whatever the thread count.
std::vector<double> ObservedTrace(const std::vector<std::string>& maps, int threads, int* discovery,
                                  int64_t* known) {
  WorldConfig world;
  world.env.threads = threads;
  world.env.seed = 5;
  world.crowd.peds_min = world.crowd.peds_max = 3;
  world.crowd.mode = "mixed";
  world.episode.max_steps = 300;
  world.global.map_knowledge = "observed";
  world.global.planner = "ppp";
  world.global.mode = "eval";
  world.global.threads = threads;
  BatchEnv env(world, 6, maps);
  Replanner replanner(world.global, env);
  env.Reset();
  replanner.Update(env);
  std::vector<double> trace;
  *discovery = 0;
  *known = 0;
  for (int t = 0; t < 300; ++t) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, t);
    env.Step();
    for (const EpisodeRecord& r : env.finished()) {
      *discovery += r.discovery_replans;
      trace.push_back(r.steps);
      trace.push_back(r.success);
      trace.push_back(r.path_length_m);
    }
    replanner.Update(env);
    for (int e = 0; e < env.num_envs(); ++e) {
      trace.push_back(env.robot(e).x);
      trace.push_back(env.robot(e).y);
    }
  }
  for (int e = 0; e < env.num_envs(); ++e) *known += env.belief(e)->KnownCells();
  replanner.Drain();
  return trace;
}

TEST(UnknownLayout, DeterministicOnEveryKindOfMapWhateverTheThreadCount) {
  const fs::path dir = testing::TempDir("unknown_maps");
  std::vector<std::vector<std::string>> kinds = {
      {"proc:11:16", "proc:12:18"},                // generated plans
      {testing::WriteRosRoom(dir, 0.05).string()}  // a ROS map_server map
  };
  const fs::path igibson = testing::IgibsonMapsDir();
  if (!igibson.empty()) kinds.push_back({(igibson / "Rs.png").string()});
  for (const auto& maps : kinds) {
    int d1, d2;
    int64_t k1, k2;
    const std::vector<double> one = ObservedTrace(maps, 1, &d1, &k1);
    const std::vector<double> two = ObservedTrace(maps, 2, &d2, &k2);
    EXPECT_EQ(one, two) << maps[0];
    EXPECT_EQ(d1, d2);
    EXPECT_EQ(k1, k2);
    EXPECT_GT(k1, 6 * 300) << maps[0] << ": the robots saw little of their maps";
  }
  fs::remove_all(dir);
}

TEST(UnknownLayout, RosUnknownCellsStayUnknown) {
  const fs::path dir = testing::TempDir("unknown_ros");
  // The room with an unexplored band (grey, 205) across its middle third.
  const fs::path yaml = testing::WriteRosRoom(dir, 0.1);
  {
    FILE* f = std::fopen((dir / "room.pgm").c_str(), "r+b");
    int w, h, maxv;
    ASSERT_EQ(std::fscanf(f, "P5\n%d %d\n%d", &w, &h, &maxv), 3);
    std::fgetc(f);
    const long data = std::ftell(f);
    for (int row = h / 3; row < h / 3 + 3; ++row) {
      std::fseek(f, data + long(row) * w + w / 4, SEEK_SET);
      const std::string grey(size_t(w / 4), char(205));
      std::fwrite(grey.data(), 1, grey.size(), f);
    }
    std::fclose(f);
  }
  WorldConfig world;
  world.env.threads = 1;
  world.crowd.peds_min = world.crowd.peds_max = 0;
  world.global.map_knowledge = "observed";
  BatchEnv env(world, 4, {yaml.string()});
  env.Reset();
  const OccupancyGrid& grid = env.map_of(0).grid;
  ASSERT_GT(grid.Count(Cell::kUnknown), 0);
  for (int t = 0; t < 200; ++t) {
    ActTrivial(TrivialPolicy::kRandom, env, 1, t);
    env.Step();
  }
  int opaque = 0;
  for (int e = 0; e < env.num_envs(); ++e)
    for (int i = 0; i < grid.size(); ++i) {
      if (grid.at(i) != Cell::kUnknown) continue;
      EXPECT_EQ(env.belief(e)->code(i), kBeliefUnknown);
      opaque += env.belief(e)->stopped_ray(i);
    }
  EXPECT_GT(opaque, 0) << "no ray ever stopped on the unexplored band";
  fs::remove_all(dir);
}

}  // namespace
}  // namespace socnav
