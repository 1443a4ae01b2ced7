#include "envs/batch_env.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>

namespace socnav {
namespace {

WorldConfig SmallConfig(uint64_t seed = 7) {
  WorldConfig c;
  c.env.seed = seed;
  c.env.threads = 1;
  c.crowd.peds_min = 3;
  c.crowd.peds_max = 5;
  c.crowd.mode = "mixed";
  c.episode.max_steps = 60;  // short episodes so resets happen inside the test
  return c;
}

const std::vector<std::string> kMaps = {"proc:11:16", "proc:12:18"};

// A deterministic policy of the observation: steer toward the next waypoint.
void Policy(BatchEnv& env) {
  for (int e = 0; e < env.num_envs(); ++e) {
    const float* obs = env.vector_obs() + e * kVectorObsSize;
    const float bearing = obs[kObsWaypointOffset + 1];
    env.actions()[2 * e] = 0.8f * std::cos(bearing * float(M_PI));
    env.actions()[2 * e + 1] = std::clamp(3.f * bearing, -1.f, 1.f);
  }
}

// A digest of everything env `e` outputs over `steps` steps.
struct Trace {
  std::vector<float> rewards, obs;
  std::vector<uint8_t> maps, flags;
  bool operator==(const Trace&) const = default;
};

std::vector<Trace> RunBatch(WorldConfig config, int num_envs, int steps, int keep_envs) {
  BatchEnv env(config, num_envs, kMaps);
  env.Reset();
  std::vector<Trace> traces(keep_envs);
  const int cells = env.map_cells() * env.map_cells();
  for (int t = 0; t < steps; ++t) {
    Policy(env);
    env.Step();
    for (int e = 0; e < keep_envs; ++e) {
      Trace& tr = traces[e];
      tr.rewards.push_back(env.rewards()[e]);
      tr.flags.push_back(env.terminated()[e] | env.truncated()[e] << 1 | env.info()[e] << 2);
      tr.obs.insert(tr.obs.end(), env.vector_obs() + e * kVectorObsSize,
                    env.vector_obs() + (e + 1) * kVectorObsSize);
      // Sample the maps sparsely to keep the trace small but sensitive.
      for (int k = 0; k < cells; k += 37) {
        tr.maps.push_back(env.local_maps()[e * cells + k]);
        tr.maps.push_back(env.ped_maps()[e * cells + k]);
      }
    }
  }
  return traces;
}

TEST(BatchEnv, SameSeedSameStreamsForOneAndTwoThreads) {
  WorldConfig one = SmallConfig(), two = SmallConfig();
  two.env.threads = 2;
  EXPECT_TRUE(RunBatch(one, 4, 150, 4) == RunBatch(two, 4, 150, 4));
}

TEST(BatchEnv, SlotStreamsDoNotDependOnBatchSize) {
  const auto alone = RunBatch(SmallConfig(), 1, 150, 1);
  const auto in_batch = RunBatch(SmallConfig(), 16, 150, 1);
  EXPECT_TRUE(alone[0] == in_batch[0]);
}

TEST(BatchEnv, OtherSeedOtherStreams) {
  EXPECT_FALSE(RunBatch(SmallConfig(7), 2, 50, 2) == RunBatch(SmallConfig(8), 2, 50, 2));
}

TEST(BatchEnv, AutoResetKeepsFinalObservationAndOneOutcome) {
  WorldConfig c = SmallConfig();
  BatchEnv env(c, 3, kMaps);
  env.Reset();
  int ended = 0;
  for (int t = 0; t < 200; ++t) {
    Policy(env);
    // Remember what each env would see if it were not reset.
    env.Step();
    for (int e = 0; e < env.num_envs(); ++e) {
      if (!(env.terminated()[e] || env.truncated()[e])) continue;
      ++ended;
      // The new episode's first observation differs from the final one of the old.
      const float* fin = env.final_vector_obs() + e * kVectorObsSize;
      const float* now = env.vector_obs() + e * kVectorObsSize;
      EXPECT_NE(std::memcmp(fin, now, sizeof(float) * kVectorObsSize), 0);
      for (int k = 0; k < kVectorObsSize; ++k) EXPECT_TRUE(fin[k] >= -1 && fin[k] <= 1);
      EXPECT_EQ(env.record(e).steps, 0);  // the new episode has not stepped yet
    }
    for (const EpisodeRecord& r : env.finished()) {
      EXPECT_EQ(int(r.success) + int(r.ped_collision) + int(r.timeout), 1);
      EXPECT_LE(r.steps, c.episode.max_steps);
      EXPECT_GE(r.num_peds, 3);
      EXPECT_LE(r.num_peds, 5);
      if (r.timeout) {
        EXPECT_EQ(r.steps, c.episode.max_steps);
      }
    }
  }
  EXPECT_GT(ended, 3);
}

// reward.ped_avoidance_from changes the reward only: the same episodes, never less penalty
// with "all" (the nearest of all pedestrians is at most as far as the nearest visible one),
// and more somewhere (a pedestrian within 1 m but out of view).
TEST(BatchEnv, AvoidanceFromAllPedestriansChangesOnlyTheReward) {
  WorldConfig visible = SmallConfig(11);
  visible.crowd.peds_min = visible.crowd.peds_max = 5;
  WorldConfig all = visible;
  all.reward.ped_avoidance_from = "all";
  const std::vector<Trace> a = RunBatch(visible, 8, 300, 8), b = RunBatch(all, 8, 300, 8);
  int more_penalty = 0;
  for (int e = 0; e < 8; ++e) {
    EXPECT_EQ(a[e].obs, b[e].obs);
    EXPECT_EQ(a[e].flags, b[e].flags);
    for (size_t t = 0; t < a[e].rewards.size(); ++t) {
      EXPECT_LE(b[e].rewards[t], a[e].rewards[t] + 1e-5f) << e << " " << t;
      more_penalty += b[e].rewards[t] < a[e].rewards[t] - 1e-4f;
    }
  }
  EXPECT_GT(more_penalty, 0);
}

// Robots turning on the spot, with and without the memory: the pedestrian each saw keeps a
// memory slot for N steps at the distance it was last seen, its flag fading with its age; then
// the slot reads "none". Appended (the default), the protocol's 26 floats are untouched; in the
// pedestrian slots (memory.in_slots), everything else is.
void CheckPedestrianMemory(bool in_slots) {
  WorldConfig plain = SmallConfig(3);
  plain.crowd.peds_min = plain.crowd.peds_max = 1;
  plain.episode.max_steps = 500;
  WorldConfig memory = plain;
  const int n = 6;
  memory.sensor.memory.steps = n;
  memory.sensor.memory.in_slots = in_slots;
  const int num_envs = 32;
  BatchEnv a(plain, num_envs, kMaps), b(memory, num_envs, kMaps);
  ASSERT_EQ(a.vector_size(), kVectorObsSize);
  ASSERT_EQ(b.vector_size(), in_slots ? kVectorObsSize : kVectorObsSize + kObsPeds * kObsPedFields);
  // The memory slots start here; the floats before them are the run without memory's.
  const int memory_at = in_slots ? kObsPedOffset : kVectorObsSize;
  a.Reset();
  b.Reset();
  std::vector<int> age(num_envs, n + 1);      // steps since the pedestrian was visible
  std::vector<float> seen_at(num_envs, 0.f);  // its distance slot then
  int remembered = 0, forgotten = 0;
  for (int t = 0; t < 300; ++t) {
    for (int e = 0; e < num_envs; ++e) {
      const float* va = a.vector_obs() + e * a.vector_size();
      const float* vb = b.vector_obs() + e * b.vector_size();
      for (int k = 0; k < memory_at; ++k) ASSERT_EQ(va[k], vb[k]) << t << " " << e << " " << k;
      const float* pa = va + kObsPedOffset;
      const float* pb = vb + memory_at;
      if (pa[3] > 0) {  // visible: the same slot
        for (int k = 0; k < kObsPedFields; ++k) EXPECT_FLOAT_EQ(pa[k], pb[k]) << t << " " << e;
        age[e] = 0;
        seen_at[e] = pa[0];
      } else if (age[e] < n) {  // remembered
        ++age[e];
        EXPECT_FLOAT_EQ(pb[3], 1.f - 2.f * float(age[e]) / float(n + 1)) << t << " " << e;
        EXPECT_NEAR(pb[0], seen_at[e], 1e-5) << t << " " << e;
        ++remembered;
      } else {  // forgotten, or never seen
        if (age[e] == n) ++forgotten;
        age[e] = n + 1;
        EXPECT_EQ(pb[3], -1.f) << t << " " << e;
        EXPECT_EQ(pb[0], 1.f) << t << " " << e;
      }
      for (int j = 1; j < kObsPeds; ++j) EXPECT_EQ(pb[kObsPedFields * j + 3], -1.f);
      a.actions()[2 * e] = b.actions()[2 * e] = 0.f;
      a.actions()[2 * e + 1] = b.actions()[2 * e + 1] = 1.f;
    }
    a.Step();
    b.Step();
    for (int e = 0; e < num_envs; ++e) {
      if (a.terminated()[e] || a.truncated()[e]) {
        age[e] = n + 1;  // a new episode starts with an empty memory
        // The final observation, too, is the run without memory's before the memory slots.
        const float* fb = b.final_vector_obs() + e * b.vector_size();
        const float* fa = a.final_vector_obs() + e * a.vector_size();
        for (int k = 0; k < memory_at; ++k) ASSERT_EQ(fa[k], fb[k]);
      }
    }
    EXPECT_EQ(std::vector<float>(a.rewards(), a.rewards() + num_envs),
              std::vector<float>(b.rewards(), b.rewards() + num_envs));
  }
  EXPECT_GT(remembered, 20);
  EXPECT_GT(forgotten, 2);
}

TEST(BatchEnv, PedestrianMemoryAppendsSlotsForWhatLeftTheView) { CheckPedestrianMemory(false); }
TEST(BatchEnv, PedestrianMemoryInTheSlotsKeepsWhatLeftTheView) { CheckPedestrianMemory(true); }

TEST(BatchEnv, TimeLimitTruncatesAndTerminalTerminates) {
  WorldConfig c = SmallConfig();
  c.crowd.peds_min = c.crowd.peds_max = 0;
  BatchEnv env(c, 2, kMaps);
  env.Reset();
  for (int t = 0; t < c.episode.max_steps; ++t) {
    env.actions()[0] = env.actions()[1] = 0;  // stand still: only the time limit can end it
    env.actions()[2] = env.actions()[3] = 0;
    env.Step();
    const bool last = t == c.episode.max_steps - 1;
    EXPECT_EQ(bool(env.truncated()[0]), last) << t;
    EXPECT_FALSE(env.terminated()[0]);
  }
}

TEST(BatchEnv, NanActionsAreClampedAndCounted) {
  WorldConfig c = SmallConfig();
  BatchEnv env(c, 1, kMaps);
  env.Reset();
  env.actions()[0] = std::nanf("");
  env.actions()[1] = 5.f;
  env.Step();
  EXPECT_TRUE(env.info()[0] & kInfoActionClamped);
  EXPECT_TRUE(std::isfinite(env.rewards()[0]));
  EXPECT_EQ(env.record(0).clamped_actions, 1);
  EXPECT_TRUE(std::isfinite(env.robot(0).x));
}

TEST(BatchEnv, FiveContactsTriggerRandomActions) {
  WorldConfig c = SmallConfig();
  c.crowd.peds_min = c.crowd.peds_max = 0;
  c.episode.max_steps = 2000;
  BatchEnv env(c, 1, kMaps);
  env.Reset();
  // Drive forward until the first wall contact (the plan is bounded by walls).
  int t = 0;
  while (!(env.info()[0] & kInfoWallContact) && t < 1500) {
    env.actions()[0] = 1;
    env.actions()[1] = 0;
    env.Step();
    ++t;
    ASSERT_FALSE(env.terminated()[0]) << "reached the goal by accident";
  }
  ASSERT_TRUE(env.info()[0] & kInfoWallContact);
  // Keep pushing into the wall: contacts 2..5 are plain blocked moves; after the fifth the env
  // replaces the action with a random one.
  int contacts = 1;
  bool random_seen = false;
  for (int k = 0; k < 20 && !random_seen; ++k) {
    env.actions()[0] = 1;
    env.actions()[1] = 0;
    env.Step();
    random_seen = env.info()[0] & kInfoRandomAction;
    if (!random_seen) {
      ASSERT_TRUE(env.info()[0] & kInfoWallContact);
      ++contacts;
    }
  }
  EXPECT_TRUE(random_seen);
  EXPECT_EQ(contacts, c.robot.stuck_contacts);
}

TEST(BatchEnv, BadConfigIsRefused) {
  WorldConfig c = SmallConfig();
  c.crowd.peds_min = 6;
  c.crowd.peds_max = 2;
  EXPECT_THROW(BatchEnv(c, 1, kMaps), ConfigError);
  EXPECT_THROW(BatchEnv(SmallConfig(), 0, kMaps), ConfigError);
}

}  // namespace
}  // namespace socnav
