// The training config: the thread budget, automatic scenes, bad keys, every preset.
#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "engine/hdf5.h"
#include "engine/local_policy.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/sac_planner.h"
#include "learner/tb_writer.h"
#include "learner/train.h"
#include "tests/learner/train_fixture.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

TEST(TrainConfigTest, OneThreadBudgetSharedByNeed) {
  // Collection and the learner each get the whole budget: each sleeps while it waits.
  for (bool synchronous : {false, true}) {
    TrainConfig c = LoadConfig<TrainConfig>("", {"train.threads=4"});
    c.train.synchronous = synchronous;
    const TrainConfig r = ResolveTrainConfig(c, "");
    EXPECT_EQ(r.learner.torch_threads, 4);
    EXPECT_EQ(r.env.threads, 4);
  }
  // Explicit values win, but not past the budget.
  TrainConfig c = LoadConfig<TrainConfig>("", {"train.threads=4", "env.threads=3"});
  TrainConfig r = ResolveTrainConfig(c, "");
  EXPECT_EQ(r.env.threads, 3);
  EXPECT_EQ(r.learner.torch_threads, 4);
  c = LoadConfig<TrainConfig>("", {"train.threads=2", "learner.torch_threads=1"});
  r = ResolveTrainConfig(c, "");
  EXPECT_EQ(r.env.threads, 2);
  EXPECT_EQ(r.learner.torch_threads, 1);
  c = LoadConfig<TrainConfig>("", {"train.threads=4", "env.threads=5"});
  try {
    ResolveTrainConfig(c, "");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("train.threads"), std::string::npos) << e.what();
  }
}

TEST(TrainConfigTest, AutoScenesPickTheMapsOrGeneratedPlans) {
  TrainConfig c = LoadConfig<TrainConfig>("", {"env.scenes=auto", "maps.dir=/no/such/dir"});
  const char* saved = std::getenv("SOCNAV_MAPS");
  const std::string keep = saved ? saved : "";
  ::unsetenv("SOCNAV_MAPS");
  EXPECT_EQ(ResolveTrainConfig(c, "").env.scenes, "proc");
  const fs::path maps = socnav::testing::IgibsonMapsDir();
  if (!maps.empty()) {
    c.maps.dir = maps.string();
    EXPECT_EQ(ResolveTrainConfig(c, "").env.scenes, "igibson");
  }
  if (saved) ::setenv("SOCNAV_MAPS", keep.c_str(), 1);
}

TEST(TrainConfigTest, BadKeyIsAClearError) {
  try {
    LoadConfig<TrainConfig>("", {"train.num_env=8"});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("num_envs"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadConfig<TrainConfig>("", {"train.updates_per_step=-1"}), ConfigError);
  EXPECT_THROW(LoadConfig<TrainConfig>("", {"checkpoint.replays=true"}), ConfigError);
}

TEST(TrainConfigTest, PresetsLoad) {
  for (const char* p :
       {"rrl", "rrl_astar", "rrl_ppp", "rl_baseline", "quick", "rrl_memory", "rrl_memory_tuned"}) {
    const fs::path path =
        fs::path(SOCNAV_SOURCE_DIR) / "configs" / "train" / (std::string(p) + ".yaml");
    SCOPED_TRACE(path.string());
    const TrainConfig c = ResolveTrainConfig(LoadConfig<TrainConfig>(path), path.string());
    EXPECT_EQ(c.train.name, p);
    EXPECT_EQ(c.global.mode, "train");
  }
  const fs::path dir = fs::path(SOCNAV_SOURCE_DIR) / "configs" / "train";
  EXPECT_EQ(LoadConfig<TrainConfig>(dir / "rrl_ppp.yaml").global.planner, "ppp");
  EXPECT_EQ(LoadConfig<TrainConfig>(dir / "rrl_astar.yaml").global.planner, "astar");
  EXPECT_EQ(LoadConfig<TrainConfig>(dir / "rl_baseline.yaml").reward.preset, "rl_baseline");
  // rrl_memory is rrl with the command-line options of the README's rrl-bc-memx runs.
  TrainConfig memory = LoadConfig<TrainConfig>(dir / "rrl_memory.yaml");
  TrainConfig rrl = LoadConfig<TrainConfig>(
      dir / "rrl.yaml",
      {"train.collect.mean_action_fraction=0.25", "train.collect.straight_fraction=0.5",
       "learner.actor_lr=1e-4", "learner.critic_lr=1e-4", "learner.alpha_lr=1e-4",
       "train.collect.teacher.stall_steps=50", "train.collect.teacher.mode=yield",
       "train.collect.takeover_penalty=-10", "learner.bc.weight=1", "train.collect.demos=teachers",
       "sensor.memory.steps=50", "train.budget_minutes=60"});
  EXPECT_EQ(ConfigToYaml(memory), ConfigToYaml(rrl));
  // rrl_memory_tuned is rrl_memory with the sweep's best values and a budget in env steps.
  TrainConfig tuned = LoadConfig<TrainConfig>(dir / "rrl_memory_tuned.yaml");
  memory = LoadConfig<TrainConfig>(
      dir / "rrl_memory.yaml",
      {"learner.actor_lr=6.6e-4", "learner.critic_lr=6.6e-4", "learner.alpha_lr=6.6e-4",
       "learner.batch_size=384", "train.updates_per_step=0.05", "train.budget_steps=1300000",
       "train.budget_minutes=0", "validation.interval_steps=250000"});
  EXPECT_EQ(ConfigToYaml(tuned), ConfigToYaml(memory));
}

// config.yaml says what a run changes from the protocol's values, and only that.
TEST(TrainConfigTest, ProtocolDifferencesListWhatARunChanges) {
  EXPECT_TRUE(ProtocolDifferences(ResolveTrainConfig(TrainConfig{}, "")).empty());
  const TrainConfig c = ResolveTrainConfig(
      LoadConfig<TrainConfig>("", {"reward.ped_avoidance_radius_m=0.6", "train.threads=1",
                                   "learner.hidden=[64, 64]", "env.seed=7"}),
      "x");
  const std::vector<std::string> diff = ProtocolDifferences(c);
  ASSERT_EQ(diff.size(), 2u) << ::testing::PrintToString(diff);
  EXPECT_EQ(diff[0], "learner.hidden: [64, 64] (protocol: [256, 256])");
  EXPECT_EQ(diff[1], "reward.ped_avoidance_radius_m: 0.6 (protocol: 1)");
  const std::string text = RunConfigYaml(c);
  EXPECT_EQ(text.rfind("# The resolved config of this run.", 0), 0u);
  EXPECT_NE(text.find("#   reward.ped_avoidance_radius_m: 0.6 (protocol: 1)\n"), std::string::npos);
  EXPECT_EQ(ConfigToYaml(ConfigFromYaml<TrainConfig>(YAML::Load(text))), ConfigToYaml(c));
}

}  // namespace
}  // namespace socnav
