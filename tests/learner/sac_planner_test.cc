// The sac: and sac-sample: local planners, acting from a training run's checkpoints.
#include "learner/sac_planner.h"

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
#include "learner/tb_writer.h"
#include "learner/train.h"
#include "tests/learner/train_fixture.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

TEST_F(TrainTest, SacLocalPolicyActsFromTheBestCheckpoint) {
  RegisterSacLocalPolicy();
  const TrainConfig cfg = SmallConfig();
  auto policy =
      MakeLocalPolicy("sac:" + (*dir_ / "checkpoints" / "best.ckpt").string(), cfg, DwaConfig{}, 0);
  BatchEnv env(cfg, 3);
  env.Reset();
  policy->Act(env, 0);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(env.actions()[i], -1.0f);
    EXPECT_LE(env.actions()[i], 1.0f);
  }
  EXPECT_THROW(MakeLocalPolicy("sac:/no/such.ckpt", cfg, DwaConfig{}, 0), InputError);
}

// The checkpoint records the sensor settings it was trained with; an env with others (the same
// sizes but another field of view, or the memory slots appended) is refused, naming them.
TEST_F(TrainTest, SacLocalPolicyRefusesAnotherObservation) {
  RegisterSacLocalPolicy();
  const std::string ckpt = "sac:" + (*dir_ / "checkpoints" / "best.ckpt").string();
  const auto refusal = [&](const std::string& key, const std::string& value) -> std::string {
    TrainConfig cfg = SmallConfig();
    if (key == "fov_deg") cfg.sensor.fov_deg = std::stod(value);
    if (key == "memory.steps") cfg.sensor.memory.steps = std::stoi(value);
    BatchEnv env(cfg, 2);
    env.Reset();
    try {
      MakeLocalPolicy(ckpt, cfg, DwaConfig{}, 0)->Act(env, 0);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(refusal("", ""), "");
  EXPECT_NE(refusal("fov_deg", "180").find("sensor.fov_deg is 90 in the checkpoint, 180 here"),
            std::string::npos)
      << refusal("fov_deg", "180");
  const std::string memory = refusal("memory.steps", "50");
  EXPECT_NE(memory.find("vector_size is 26 in the checkpoint, 38 here"), std::string::npos)
      << memory;
  EXPECT_NE(memory.find("sensor.memory.steps is 0 in the checkpoint, 50 here"), std::string::npos);
  // A checkpoint written before the settings were recorded is compared by its sizes only.
  BatchEnv env(SmallConfig(), 1);
  ObsSpec old = ObsSpecOf(env);
  EXPECT_EQ(ObservationMismatch(old, old), "");
  old.sensor.clear();
  EXPECT_EQ(ObservationMismatch(old, ObsSpecOf(env)), "");
  old.vector_size = 30;
  EXPECT_EQ(ObservationMismatch(old, ObsSpecOf(env)),
            "vector_size is 30 in the checkpoint, 26 here");
}

// sac-sample: draws actions (not the mean), reproducibly for one seed.
TEST_F(TrainTest, SacSamplePolicyDrawsActionsKeyedByTheSeed) {
  RegisterSacLocalPolicy();
  const TrainConfig cfg = SmallConfig();
  const std::string ckpt = (*dir_ / "checkpoints" / "best.ckpt").string();
  BatchEnv env(cfg, 8);
  env.Reset();
  const auto actions_of = [&](const std::string& spec, uint64_t seed) {
    MakeLocalPolicy(spec, cfg, DwaConfig{}, seed)->Act(env, 0);
    return std::vector<float>(env.actions(), env.actions() + 16);
  };
  const std::vector<float> mean = actions_of("sac:" + ckpt, 1);
  EXPECT_EQ(actions_of("sac:" + ckpt, 2), mean);  // the seed does not matter to the mean
  const std::vector<float> a = actions_of("sac-sample:" + ckpt, 1);
  EXPECT_NE(a, mean);
  EXPECT_EQ(actions_of("sac-sample:" + ckpt, 1), a);
  EXPECT_NE(actions_of("sac-sample:" + ckpt, 2), a);
  for (float x : a) {
    EXPECT_GE(x, -1.0f);
    EXPECT_LE(x, 1.0f);
  }
  EXPECT_THROW(MakeLocalPolicy("sac-sample:", cfg, DwaConfig{}, 0), UsageError);
}

}  // namespace
}  // namespace socnav
