// Exported policies (socnav export), old checkpoints under renamed keys, and evaluation taking
// its sensor settings from the policy.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <filesystem>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "engine/eval.h"
#include "learner/sac.h"
#include "learner/sac_planner.h"
#include "learner/train.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

// Written by the binary of commit 42d6c9b, before learner.bc and sensor.memory were sections:
// its header has sensor.ped_memory_steps 5 and learner bc_decay_updates 100 (vector encoder,
// hidden [8, 8]).
fs::path OldCheckpoint() {
  return fs::path(SOCNAV_SOURCE_DIR) / "tests" / "data" / "checkpoints" / "flat-keys-42d6c9b.ckpt";
}

std::vector<float> Actions(SacPolicy& policy, int n) {
  const ObsSpec& spec = policy.spec();
  std::vector<uint8_t> maps(size_t(n) * spec.map_bytes(), 0);
  std::vector<float> vec(size_t(n) * spec.vector_size);
  Rng rng(7, 0, 0);
  for (float& v : vec) v = float(2.0 * rng.Uniform() - 1.0);
  std::vector<float> actions(size_t(n) * 2);
  policy.Act({maps.data(), maps.data(), vec.data()}, n, /*deterministic=*/true, actions.data());
  return actions;
}

TEST(CheckpointKeys, AnOldHeaderIsReadUnderTheNewNames) {
  const auto policy = SacPolicy::FromCheckpoint(OldCheckpoint());
  EXPECT_EQ(policy->config().bc.decay_updates, 100);
  EXPECT_EQ(FlatSensor(policy->spec().sensor).at("memory.steps"), "5");
  EXPECT_EQ(FlatSensor(policy->spec().sensor).count("ped_memory_steps"), 0u);
  EXPECT_EQ(policy->config().rays.fov_deg, 90.0);  // from its config section's learner.rays
  // Resuming from it: the learner built from today's config accepts it.
  SacLearner learner(policy->config(), policy->spec());
  learner.Load(OldCheckpoint());
  EXPECT_GT(learner.counters().at("env_steps"), 0);
}

// Written by 0d546cb, whose learner.bc section still held `demos` (now train.collect.demos):
// the header's key is dropped on reading, and the learner resumes from it.
TEST(CheckpointKeys, AHeaderWithTheCollectorsDemosKeyStillLoads) {
  const fs::path old = OldCheckpoint().parent_path() / "bc-demos-0d546cb.ckpt";
  const auto policy = SacPolicy::FromCheckpoint(old);
  EXPECT_EQ(policy->config().bc.weight, 1.0);
  SacLearner learner(policy->config(), policy->spec());
  learner.Load(old);
  EXPECT_EQ(learner.counters().at("env_steps"), 1000);
}

TEST(CheckpointKeys, OldKeysInAConfigNameTheirNewPlace) {
  const auto refusal = [](const std::string& override_) -> std::string {
    YAML::Node root(YAML::NodeType::Map);
    ApplyOverride(root, override_);
    try {
      ConfigFromYaml<TrainConfig>(root);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_NE(refusal("learner.bc_weight=1").find("use 'learner.bc.weight'"), std::string::npos);
  EXPECT_NE(refusal("learner.bc_decay_updates=5").find("use 'learner.bc.decay_updates'"),
            std::string::npos);
  EXPECT_NE(refusal("train.bc_demos=teachers").find("use 'train.collect.demos'"),
            std::string::npos);
  EXPECT_NE(refusal("sensor.ped_memory_steps=50").find("use 'sensor.memory.steps'"),
            std::string::npos);
  EXPECT_EQ(refusal("sensor.memory.steps=50"), "");
}

// The rays encoder's sensor values are configured as sensor.* only; a checkpoint keeps them in
// its header, so a policy trained with a 180-degree view still reads its rays over 180 degrees.
TEST(CheckpointKeys, TheRaysSensorValuesTravelInTheHeader) {
  const TrainConfig c = ResolveTrainConfig(
      LoadConfig<TrainConfig>("", {"sensor.fov_deg=180", "sensor.range_m=4", "learner.hidden=[8]"}),
      "");
  SacLearner learner(c.learner, ObsSpec{});
  const fs::path path = testing::TempDir("rays_header") / "learner.ckpt";
  learner.Save(path);
  const auto policy = SacPolicy::FromCheckpoint(path);
  EXPECT_EQ(policy->config().rays.fov_deg, 180.0);
  EXPECT_EQ(policy->config().rays.range_m, 4.0);
  EXPECT_EQ(policy->config().rays.cell_m, c.sensor.map_resolution_m);
}

TEST(PolicyExport, ActsAsItsCheckpointInAFractionOfTheSize) {
  const fs::path dir = testing::TempDir("policy_export");
  const fs::path out = dir / "policy.ckpt";
  ExportPolicy(OldCheckpoint(), out);
  EXPECT_LT(fs::file_size(out), fs::file_size(OldCheckpoint()) / 2);
  const auto learner = SacPolicy::FromCheckpoint(OldCheckpoint());
  const auto exported = SacPolicy::FromCheckpoint(out);
  EXPECT_EQ(exported->spec(), learner->spec());
  EXPECT_EQ(ConfigToYaml(exported->config()), ConfigToYaml(learner->config()));
  EXPECT_EQ(Actions(*exported, 5), Actions(*learner, 5));
  // Acting only: training cannot resume from it, and says why.
  SacLearner resumed(learner->config(), learner->spec());
  try {
    resumed.Load(out);
    ADD_FAILURE() << "an exported policy was loaded as a learner";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("exported policy"), std::string::npos) << e.what();
  }
}

TEST(PolicyExport, EvaluationAppliesThePolicysSensorSettings) {
  RegisterSacLocalPolicy();
  const fs::path out = testing::TempDir("policy_sensor") / "policy.ckpt";
  ExportPolicy(OldCheckpoint(), out);
  const auto root_with = [&](const std::vector<std::string>& overrides) {
    YAML::Node root(YAML::NodeType::Map);
    ApplyOverride(root, "eval.local=sac:" + out.string());
    for (const auto& o : overrides) ApplyOverride(root, o);
    return root;
  };
  YAML::Node root = root_with({});
  ApplyLocalPolicySensor(root);
  EXPECT_EQ(root["sensor"]["memory"]["steps"].as<int>(), 5);
  EXPECT_EQ(root["sensor"]["fov_deg"].as<double>(), 90.0);
  // The same value written another way is no contradiction; another value is refused.
  YAML::Node same = root_with({"sensor.fov_deg=90.0", "sensor.memory.steps=5"});
  EXPECT_NO_THROW(ApplyLocalPolicySensor(same));
  YAML::Node other = root_with({"sensor.memory.steps=50"});
  try {
    ApplyLocalPolicySensor(other);
    ADD_FAILURE() << "a contradicting sensor override was accepted";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("sensor.memory.steps is 50 here but 5 in the policy"),
              std::string::npos)
        << e.what();
  }
  // A classical planner records nothing: the tree stays as it is.
  YAML::Node dwa(YAML::NodeType::Map);
  ApplyOverride(dwa, "eval.local=dwa");
  ApplyLocalPolicySensor(dwa);
  EXPECT_FALSE(dwa["sensor"].IsDefined());
}

}  // namespace
}  // namespace socnav
