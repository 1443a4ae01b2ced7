#include "learner/curriculum.h"

#include <gtest/gtest.h>

#include "envs/batch_env.h"

namespace socnav {
namespace {

std::vector<EpisodeRecord> Episodes(int successes, int failures) {
  std::vector<EpisodeRecord> out(size_t(successes + failures));
  for (int i = 0; i < successes; ++i) out[size_t(i)].success = true;
  return out;
}

TEST(CurriculumTest, SuccessesRaiseAndFailuresLowerTheCrowdWithinItsRange) {
  CurriculumConfig c;
  c.enabled = true;
  c.start_peds = 2;
  Curriculum k(c, 1, 5);
  EXPECT_EQ(k.peds_max(), 2);
  k.Observe(Episodes(9, 0));
  EXPECT_EQ(k.peds_max(), 2);  // 2.9
  k.Observe(Episodes(2, 0));
  EXPECT_EQ(k.peds_max(), 3);  // 3.1
  k.Observe(Episodes(0, 1));
  EXPECT_EQ(k.peds_max(), 2);  // 2.8
  k.Observe(Episodes(100, 0));
  EXPECT_EQ(k.peds_max(), 5);  // clamped to crowd.peds_max
  EXPECT_DOUBLE_EQ(k.level(), 5);
  k.Observe(Episodes(0, 100));
  EXPECT_EQ(k.peds_max(), 1);  // clamped to crowd.peds_min
  // At 75 % success the level stays put (0.1 up per success, 0.3 down per failure).
  k.set_level(3.5);
  for (int i = 0; i < 10; ++i) k.Observe(Episodes(3, 1));
  EXPECT_NEAR(k.level(), 3.5, 1e-9);
  // A start outside the range is clamped.
  c.start_peds = 9;
  EXPECT_EQ(Curriculum(c, 1, 5).peds_max(), 5);
}

TEST(CurriculumTest, TheEnvDrawsNoMorePedestriansThanItsCurrentMaximum) {
  WorldConfig w;
  w.env.scenes = "proc:1";
  w.env.threads = 1;
  w.crowd.peds_min = 0;
  w.crowd.peds_max = 6;
  BatchEnv env(w, 16);
  env.set_peds_max(2);
  EXPECT_EQ(env.peds_max(), 2);
  int most = 0;
  for (int round = 0; round < 5; ++round) {
    env.Reset();
    for (int e = 0; e < env.num_envs(); ++e) most = std::max(most, env.record(e).num_peds);
  }
  EXPECT_EQ(most, 2);
  env.set_peds_max(100);
  EXPECT_EQ(env.peds_max(), 6);  // the capacity
  for (int round = 0; round < 5; ++round) {
    env.Reset();
    for (int e = 0; e < env.num_envs(); ++e) most = std::max(most, env.record(e).num_peds);
  }
  EXPECT_GT(most, 2);
}

}  // namespace
}  // namespace socnav
