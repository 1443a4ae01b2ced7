// The collection side of training (learner/collector.h): who acts in each slot, and how.
#include "learner/collector.h"

#include <gtest/gtest.h>

#include <cmath>
#include <mutex>
#include <vector>

#include "engine/policies.h"
#include "envs/observation.h"
#include "learner/train_config.h"

namespace socnav {
namespace {

TrainConfig CollectConfig() {
  TrainConfig c = ResolveTrainConfig(
      LoadConfig<TrainConfig>(
          "", {"learner.encoder=vector", "learner.hidden=[16]", "train.warmup_steps=100",
               "train.collect.mean_action_fraction=0.25", "train.collect.straight_fraction=0.25",
               "train.collect.demos=teachers", "episode.max_steps=60", "env.threads=1"}),
      "");
  return c;
}

TEST(Collector, SlotRolesWarmUpThenPolicyTeachersAndMeanActions) {
  const TrainConfig cfg = CollectConfig();
  const int n = 8;
  BatchEnv env(cfg, n);
  env.Reset();
  SacLearner learner(cfg.learner, ObsSpecOf(env));
  auto policy = learner.MakePolicy();
  std::mutex policy_mu;
  Collector collector(cfg, n);
  ASSERT_EQ(collector.mean_rows(), 2);
  ASSERT_EQ(collector.straight_rows(), 2);
  collector.BeginEpisodes(env);

  // Warm-up: uniform actions in [-1, 1], keyed by the step count, no demonstrations.
  collector.ChooseActions(env, 0, *policy, policy_mu);
  const std::vector<float> warm(env.actions(), env.actions() + 2 * n);
  for (float a : warm) EXPECT_TRUE(a >= -1.0f && a <= 1.0f);
  for (int e = 0; e < n; ++e) EXPECT_EQ(collector.demos()[e], 0);
  collector.ChooseActions(env, 0, *policy, policy_mu);
  EXPECT_EQ(std::vector<float>(env.actions(), env.actions() + 2 * n), warm);
  collector.ChooseActions(env, 1, *policy, policy_mu);
  EXPECT_NE(std::vector<float>(env.actions(), env.actions() + 2 * n), warm);

  // After it: slots 4-5 follow `straight` (demonstrations with learner.bc.demos teachers),
  // 6-7 act with the policy's mean, 0-3 sample it.
  collector.ChooseActions(env, 100, *policy, policy_mu);
  std::vector<float> mean(2 * size_t(n));
  policy->Act(CurrentObs(env), n, /*deterministic=*/true, mean.data());
  for (int e = 0; e < n; ++e) {
    const float* a = env.actions() + 2 * e;
    if (e >= 4 && e < 6) {
      float s[2];
      StraightAction(env.vector_obs() + size_t(e) * env.vector_size(), s);
      EXPECT_EQ(a[0], s[0]) << e;
      EXPECT_EQ(a[1], s[1]) << e;
      EXPECT_EQ(collector.demos()[e], 1) << e;
    } else if (e >= 6) {
      EXPECT_NEAR(a[0], mean[2 * e], 1e-6) << e;
      EXPECT_NEAR(a[1], mean[2 * e + 1], 1e-6) << e;
      EXPECT_EQ(collector.demos()[e], 0) << e;
    } else {
      EXPECT_EQ(collector.demos()[e], 0) << e;
    }
  }
  // The sampled slots draw: not all of them sit on the mean.
  bool drew = false;
  for (int e = 0; e < 4; ++e) drew |= std::abs(env.actions()[2 * e] - mean[2 * e]) > 1e-4;
  EXPECT_TRUE(drew);
  // No teacher takes over (train.teacher.stall_steps 0): the env's rewards are stored as they are.
  env.Step();
  EXPECT_EQ(collector.StoredRewards(env), env.rewards());
}

}  // namespace
}  // namespace socnav
