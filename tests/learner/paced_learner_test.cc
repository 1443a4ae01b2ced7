// The learner side of training (learner/paced_learner.h): updates paced against collection.
#include "learner/paced_learner.h"

#include <gtest/gtest.h>

#include <vector>

#include "learner/train_config.h"

namespace socnav {
namespace {

struct Rig {
  explicit Rig(bool synchronous)
      : cfg(ResolveTrainConfig(
            LoadConfig<TrainConfig>(
                "", {"learner.encoder=vector", "learner.hidden=[16]", "learner.batch_size=8",
                     "train.warmup_steps=40", "train.updates_per_step=0.5",
                     "train.policy_sync_updates=3", "replay.capacity=1000", "env.threads=1",
                     std::string("train.synchronous=") + (synchronous ? "true" : "false")}),
            "")),
        spec(4, 26),
        learner(cfg.learner, spec),
        policy(learner.MakePolicy()),
        replay(cfg.replay, spec, kEnvs),
        maps(size_t(kEnvs) * spec.map_bytes(), 0),
        vec(size_t(kEnvs) * spec.vector_size, 0.5f),
        actions(2 * kEnvs, 0.1f),
        rewards(kEnvs, 1.0f),
        flags(kEnvs, 0) {
    replay.Start(Obs());
  }
  ObsView Obs() { return {maps.data(), maps.data(), vec.data()}; }
  void Add() {
    replay.Add(actions.data(), rewards.data(), flags.data(), flags.data(), Obs(), Obs(), nullptr);
  }
  static constexpr int kEnvs = 4;
  TrainConfig cfg;
  ObsSpec spec;
  SacLearner learner;
  std::unique_ptr<SacPolicy> policy;
  ReplayBuffer replay;
  TrainLocks locks;
  std::vector<uint8_t> maps;
  std::vector<float> vec, actions, rewards;
  std::vector<uint8_t> flags;
};

// Synchronous: no learning until the replay holds the warm-up, then exactly updates_per_step
// updates per transition collected since, run by the collecting call itself.
TEST(PacedLearner, SynchronousKeepsTheRatioFromTheWarmUpOn) {
  Rig rig(true);
  PacedLearner paced(rig.cfg, Rig::kEnvs, rig.learner, rig.replay, *rig.policy, rig.locks, 0);
  int64_t steps = 0, learned = 0;
  for (int t = 0; t < 30; ++t) {
    rig.Add();
    steps += Rig::kEnvs;
    ASSERT_TRUE(paced.Collected(Rig::kEnvs, steps, nullptr));
    if (rig.replay.size() < 40) {
      EXPECT_FALSE(paced.learning()) << t;
      EXPECT_EQ(paced.updates(), 0) << t;
    } else {
      learned += Rig::kEnvs;
      EXPECT_TRUE(paced.learning());
      EXPECT_EQ(paced.learn_steps(), learned);
      EXPECT_EQ(paced.updates(), int64_t(0.5 * double(learned))) << t;
    }
  }
  EXPECT_EQ(rig.learner.updates(), paced.updates());
  double alpha = 0;
  const LossSums losses = paced.TakeLosses(&alpha);
  EXPECT_GT(alpha, 0.0);
  EXPECT_EQ(losses.n, paced.updates());
  // The steady rates count from the batch step at which learning started.
  EXPECT_EQ(paced.steady_env_steps(steps), learned - Rig::kEnvs);
}

// With the learner thread: Finish waits until every update allowed so far is done, so the ratio
// holds at the end whatever the relative speeds.
TEST(PacedLearner, ThreadedFinishReachesTheAllowedUpdates) {
  Rig rig(false);
  PacedLearner paced(rig.cfg, Rig::kEnvs, rig.learner, rig.replay, *rig.policy, rig.locks, 0);
  int64_t steps = 0;
  for (int t = 0; t < 40; ++t) {
    {
      std::lock_guard<std::mutex> lk(rig.locks.replay);
      rig.Add();
    }
    steps += Rig::kEnvs;
    ASSERT_TRUE(paced.Collected(Rig::kEnvs, steps, nullptr));
  }
  paced.Finish(nullptr);
  EXPECT_EQ(paced.updates(), int64_t(0.5 * double(paced.learn_steps())));
  EXPECT_GT(paced.updates(), 0);
  paced.Stop();
  EXPECT_EQ(rig.learner.updates(), paced.updates());
}

}  // namespace
}  // namespace socnav
