#include "envs/generators.h"

#include <gtest/gtest.h>

#include <fstream>
#include <map>

#include "core/error.h"
#include "envs/batch_env.h"
#include "envs/episode.h"
#include "envs/grid_ops.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

std::string Spec(const std::string& kind, int seed) {
  return "gen:" + kind + ":" + std::to_string(seed);
}

TEST(Generators, EverySampleIsOneConnectedComponentAfterInflation) {
  for (const std::string& kind : GeneratorKinds()) {
    for (int seed = 0; seed < 12; ++seed) {
      const OccupancyGrid g = LoadMap(Spec(kind, seed), "");
      const Components c = ConnectedComponents(g.width(), g.height(), InflatedFreeMask(g, 0.25));
      ASSERT_EQ(c.count(), 1) << Spec(kind, seed);
      // A layout, not an empty box nor a solid block: 10-95 % of the cells are free.
      const double free = double(g.Count(Cell::kFree)) / g.size();
      EXPECT_GT(free, 0.1) << Spec(kind, seed);
      EXPECT_LT(free, 0.95) << Spec(kind, seed);
      // Bordered by walls.
      for (int x = 0; x < g.width(); ++x) {
        ASSERT_NE(g.at(x, 0), Cell::kFree) << Spec(kind, seed);
        ASSERT_NE(g.at(x, g.height() - 1), Cell::kFree) << Spec(kind, seed);
      }
    }
  }
}

TEST(Generators, EpisodesSampleWithAPathBetweenStartAndGoal) {
  EpisodeConfig episode;
  PlannerConfig planner;
  AStarPlanner astar(Connectivity::kEight);
  for (const std::string& kind : GeneratorKinds()) {
    for (int seed = 0; seed < 4; ++seed) {
      const PlanningMap map = BuildPlanningMap(LoadMap(Spec(kind, seed), ""), 0.25);
      for (uint64_t e = 0; e < 5; ++e) {
        const EpisodeSpec s = SampleEpisode(map, episode, planner, 1, e, &astar);
        EXPECT_GE(s.path_length_m, episode.min_path_m) << Spec(kind, seed);
        EXPECT_LE(s.path_length_m, episode.max_path_m) << Spec(kind, seed);
        EXPECT_FALSE(s.waypoints.empty());
      }
    }
  }
}

TEST(Generators, DeterministicForASeedAndDifferentAcrossSeedsAndKinds) {
  std::map<std::vector<Cell>, std::string> seen;
  for (const std::string& kind : GeneratorKinds()) {
    for (int seed = 0; seed < 3; ++seed) {
      const OccupancyGrid a = LoadMap(Spec(kind, seed), ""), b = LoadMap(Spec(kind, seed), "");
      EXPECT_EQ(a.cells(), b.cells()) << Spec(kind, seed);
      EXPECT_EQ(a.name, Spec(kind, seed));
      auto [it, fresh] = seen.emplace(a.cells(), Spec(kind, seed));
      EXPECT_TRUE(fresh) << Spec(kind, seed) << " equals " << it->second;
    }
  }
  const OccupancyGrid big = LoadMap("gen:halls:1:30", "");
  EXPECT_EQ(big.width(), 300);
  EXPECT_EQ(big.name, "gen:halls:1:30");
}

TEST(Generators, BadSpecsGiveClearErrors) {
  auto error = [](const std::string& spec) -> std::string {
    try {
      LoadMap(spec, "");
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("gen:mazes:1").find("unknown generator 'mazes'"), std::string::npos);
  EXPECT_NE(error("gen:caves:x").find("is not an integer"), std::string::npos);
  EXPECT_NE(error("gen:caves").find("expected gen:<kind>:<seed>"), std::string::npos);
  EXPECT_NE(error("gen:caves:1:500").find("outside [8, 100] m"), std::string::npos);
  EXPECT_NE(error("gen:caves:1:big").find("is not a number"), std::string::npos);
}

TEST(Generators, RangesExpandToOneSpecPerSeed) {
  EXPECT_EQ(ExpandGeneratorRange("gen:caves:3..5"),
            (std::vector<std::string>{"gen:caves:3", "gen:caves:4", "gen:caves:5"}));
  EXPECT_EQ(ExpandGeneratorRange("gen:halls:0..1:30"),
            (std::vector<std::string>{"gen:halls:0:30", "gen:halls:1:30"}));
  EXPECT_EQ(ExpandGeneratorRange("Rs"), (std::vector<std::string>{"Rs"}));
  EXPECT_THROW(ExpandGeneratorRange("gen:caves:5..3"), InputError);
  EXPECT_THROW(ExpandGeneratorRange("gen:caves:0..200000"), InputError);
  EXPECT_THROW(ExpandGeneratorRange("gen:mazes:0..3"), InputError);
}

TEST(Generators, UnlimitedEntriesNameAFreshSeedPerEpisodeKey) {
  EXPECT_TRUE(IsUnlimitedGeneratorSpec("gen:caves:*"));
  EXPECT_TRUE(IsUnlimitedGeneratorSpec("gen:offices:*:30"));
  EXPECT_FALSE(IsUnlimitedGeneratorSpec("gen:caves:3"));
  EXPECT_FALSE(IsUnlimitedGeneratorSpec("proc:*"));
  // A function of the key, above every named seed, the size kept.
  const std::string a = UnlimitedLayoutSpec("gen:caves:*", 7, 3);
  EXPECT_EQ(a, UnlimitedLayoutSpec("gen:caves:*", 7, 3));
  EXPECT_NE(a, UnlimitedLayoutSpec("gen:caves:*", 7, 4));
  EXPECT_NE(a, UnlimitedLayoutSpec("gen:caves:*", 8, 3));
  EXPECT_GE(ParseGeneratorSpec(a).seed, kUnlimitedFirstSeed);
  const GeneratorSpec sized = ParseGeneratorSpec(UnlimitedLayoutSpec("gen:offices:*:30", 1, 2));
  EXPECT_EQ(sized.kind, "offices");
  EXPECT_EQ(sized.size_m, 30.0);
  EXPECT_EQ(GeneratorSpecName(sized), UnlimitedLayoutSpec("gen:offices:*:30", 1, 2));
  // In a split it stays one entry; a bad kind or size is refused there, and LoadMap says what
  // the entry is for.
  EXPECT_EQ(ExpandGeneratorRange("gen:caves:*"), (std::vector<std::string>{"gen:caves:*"}));
  EXPECT_THROW(ExpandGeneratorRange("gen:mazes:*"), InputError);
  EXPECT_THROW(ExpandGeneratorRange("gen:caves:*:500"), InputError);
  try {
    LoadMap("gen:caves:*", "");
    FAIL() << "loaded an unlimited entry";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("new layout every episode"), std::string::npos);
  }
}

std::filesystem::path WriteSet(const std::string& yaml) {
  const auto path = testing::TempDir("gen_scenes") / "set.yaml";
  std::ofstream(path) << yaml;
  return path;
}

TEST(Generators, SceneSetGroupsCarryTheirWeights) {
  const SceneSet s = LoadSceneSet(
      WriteSet("name: mix\nsplits:\n  train: [proc:1, {scenes: gen:caves:0..3, weight: 2}, "
               "{scenes: [gen:halls:0, gen:warehouse:0]}]\n  val: [gen:offices:9]\n"));
  EXPECT_EQ(s.train,
            (std::vector<std::string>{"proc:1", "gen:caves:0", "gen:caves:1", "gen:caves:2",
                                      "gen:caves:3", "gen:halls:0", "gen:warehouse:0"}));
  EXPECT_EQ(s.train_weights, (std::vector<double>{1, 0.5, 0.5, 0.5, 0.5, 0.5, 0.5}));
  EXPECT_EQ(s.val_weights, (std::vector<double>{1}));
  auto error = [](const std::string& yaml) -> std::string {
    try {
      LoadSceneSet(WriteSet(yaml));
    } catch (const InputError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(error("name: x\nsplits: {train: [{scenes: proc:1, weight: -1}]}").find("positive"),
            std::string::npos);
  EXPECT_NE(error("name: x\nsplits: {train: [{maps: proc:1}]}").find("unknown key 'maps'"),
            std::string::npos);
  EXPECT_NE(error("name: x\nsplits: {train: [{weight: 2}]}").find("needs 'scenes'"),
            std::string::npos);
}

TEST(Generators, TheScheduleDrawsScenesInProportionToTheirWeights) {
  WorldConfig c;
  c.env.scenes = WriteSet(
                     "name: w\nsplits:\n  train: [{scenes: proc:1, weight: 1}, "
                     "{scenes: gen:halls:0, weight: 9}]\n")
                     .string();
  c.env.threads = 1;
  BatchEnv env(c, 50);
  int halls = 0, total = 0;
  for (int round = 0; round < 10; ++round) {
    env.Reset();
    for (int e = 0; e < env.num_envs(); ++e, ++total) halls += env.record(e).scene == "gen:halls:0";
  }
  // 90 % expected; 500 draws put 85-95 % far outside chance for a uniform draw (50 %).
  EXPECT_GT(double(halls) / total, 0.85);
  EXPECT_LT(double(halls) / total, 0.95);
}

}  // namespace
}  // namespace socnav
