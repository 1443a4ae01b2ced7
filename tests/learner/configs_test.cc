// Every config in configs/ loads as what it is, and a key that moved names its new place.
#include <gtest/gtest.h>

#include <filesystem>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "engine/eval.h"
#include "envs/scenes.h"
#include "learner/train.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
const fs::path kConfigs = fs::path(SOCNAV_SOURCE_DIR) / "configs";

TEST(Configs, EveryPresetLoadsAndResolves) {
  int train = 0, eval = 0, scenes = 0;
  for (const auto& e : fs::directory_iterator(kConfigs / "train")) {
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(ResolveTrainConfig(LoadConfig<TrainConfig>(e.path()), e.path().string()));
    ++train;
  }
  for (const auto& e : fs::directory_iterator(kConfigs / "eval")) {
    SCOPED_TRACE(e.path().string());
    EXPECT_NO_THROW(ResolveEvalConfig(LoadConfig<EvalRunConfig>(e.path())));
    ++eval;
  }
  for (const auto& e : fs::directory_iterator(kConfigs / "scenes")) {
    SCOPED_TRACE(e.path().string());
    const SceneSet set = LoadSceneSet(e.path());
    // A held-out set (unseen.yaml) has a test split alone; a training set has all three.
    EXPECT_FALSE(set.test.empty());
    if (e.path().stem() != "unseen") EXPECT_FALSE(set.train.empty());
    ++scenes;
  }
  EXPECT_GE(train, 6);
  EXPECT_GE(eval, 4);
  EXPECT_GE(scenes, 2);
}

// The held-out layouts are in no training or validation split, and the general preset validates
// on no test layout.
TEST(Configs, HeldOutLayoutsStayOutOfTrainingAndValidation) {
  const SceneSet unseen = LoadSceneSet(kConfigs / "scenes" / "unseen.yaml");
  EXPECT_TRUE(unseen.train.empty());
  EXPECT_TRUE(unseen.val.empty());
  const std::set<std::string> held(unseen.test.begin(), unseen.test.end());
  EXPECT_EQ(held.size(), 11u);
  for (const auto& e : fs::directory_iterator(kConfigs / "scenes")) {
    const SceneSet set = LoadSceneSet(e.path());
    for (const auto* split : {&set.train, &set.val})
      for (const auto& m : *split) {
        EXPECT_EQ(held.count(m), 0u) << m << " in " << e.path();
        EXPECT_NE(m.rfind("gen:halls", 0), 0u) << m << " in " << e.path();
      }
  }
  const SceneSet general = LoadSceneSet(kConfigs / "scenes" / "general.yaml");
  const SceneSet igibson = LoadSceneSet(kConfigs / "scenes" / "igibson.yaml");
  const std::set<std::string> test(igibson.test.begin(), igibson.test.end());
  const std::set<std::string> train(general.train.begin(), general.train.end());
  EXPECT_EQ(general.test, igibson.test);
  for (const auto& m : general.val) {
    EXPECT_EQ(test.count(m), 0u) << m;
    EXPECT_EQ(train.count(m), 0u) << m;
  }
  EXPECT_EQ(general.train.size(), 407u);
}

TEST(Configs, AMovedKeyNamesItsNewPlace) {
  for (const auto& [old_key, new_key] :
       {std::pair{"train.takeover_steps=50", "train.collect.teacher.stall_steps"},
        std::pair{"train.takeover=yield", "train.collect.teacher.mode"},
        std::pair{"train.yield_back_m=1", "train.collect.teacher.yield_back_m"},
        std::pair{"train.teacher.mode=yield", "train.collect.teacher"},
        std::pair{"train.epsilon_random=0.1", "train.collect.epsilon_random"},
        std::pair{"train.straight_fraction=0.1", "train.collect.straight_fraction"},
        std::pair{"train.takeover_penalty=-1", "train.collect.takeover_penalty"},
        std::pair{"learner.bc.demos=teachers", "train.collect.demos"}}) {
    try {
      LoadConfig<TrainConfig>("", {old_key});
      ADD_FAILURE() << old_key << " was accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(new_key), std::string::npos) << e.what();
    }
  }
  EXPECT_EQ(
      LoadConfig<TrainConfig>("", {"train.collect.teacher.mode=aside"}).train.collect.teacher.mode,
      "aside");
  EXPECT_THROW(LoadConfig<TrainConfig>("", {"train.collect.teacher.mode=push"}), ConfigError);
}

// A value is configured once: the rays encoder follows the sensor, the replay's "near" follows
// the reward's radius; the old second keys are refused naming the one to use.
TEST(Configs, DerivedValuesFollowTheirSource) {
  const TrainConfig c =
      ResolveTrainConfig(LoadConfig<TrainConfig>("", {"sensor.fov_deg=180", "sensor.range_m=4",
                                                      "sensor.map_resolution_m=0.05",
                                                      "reward.ped_avoidance_radius_m=1.5"}),
                         "");
  EXPECT_EQ(c.learner.rays.fov_deg, 180.0);
  EXPECT_EQ(c.learner.rays.range_m, 4.0);
  EXPECT_EQ(c.learner.rays.cell_m, 0.05);
  EXPECT_EQ(c.replay.near_ped_m, 1.5);
  for (const auto& [bad, key] :
       {std::pair{"learner.rays.fov_deg=120", "sensor.fov_deg"},
        std::pair{"learner.rays.range_m=4", "sensor.range_m"},
        std::pair{"learner.rays.cell_m=0.1", "sensor.map_resolution_m"},
        std::pair{"replay.near_ped_m=2", "reward.ped_avoidance_radius_m"}}) {
    try {
      LoadConfig<TrainConfig>("", {bad});
      ADD_FAILURE() << bad << " accepted";
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find(key), std::string::npos) << e.what();
    }
  }
}

}  // namespace
}  // namespace socnav
