#include "engine/replanner.h"

#include <gtest/gtest.h>

#include <memory>
#include <vector>

#include "engine/policies.h"

namespace socnav {
namespace {

const std::vector<std::string> kMaps = {"proc:11:16", "proc:12:18"};

WorldConfig World(uint64_t seed = 3, int max_steps = 500) {
  WorldConfig c;
  c.env.seed = seed;
  c.env.threads = 1;
  c.crowd.peds_min = c.crowd.peds_max = 5;
  c.crowd.mode = "mixed";
  c.episode.max_steps = max_steps;
  return c;
}

GlobalPlannerConfig Global(const std::string& planner, const std::string& mode, int threads) {
  GlobalPlannerConfig g;
  g.planner = planner;
  g.mode = mode;
  g.threads = threads;
  return g;
}

// The robots' poses and the waypoints over a run, and the counters at its end.
struct Trace {
  std::vector<double> poses;
  std::vector<double> waypoints;
  ReplanCounters counters;
};

Trace RunEnv(const WorldConfig& world, const GlobalPlannerConfig& global, int num_envs, int steps,
             const std::vector<std::string>& maps = kMaps) {
  BatchEnv env(world, num_envs, maps);
  Replanner replanner(global, env);
  env.Reset();
  replanner.Update(env);
  Trace t;
  for (int s = 0; s < steps; ++s) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, s);
    env.Step();
    replanner.Update(env);
    for (int e = 0; e < num_envs; ++e) {
      t.poses.push_back(env.robot(e).x);
      t.poses.push_back(env.robot(e).y);
      t.waypoints.push_back(env.num_waypoints(e));
      t.waypoints.push_back(env.waypoints(e)[0].x);
      t.waypoints.push_back(env.waypoints(e)[0].y);
    }
  }
  replanner.Drain();
  t.counters = replanner.counters();
  return t;
}

void ExpectCountersAddUp(const ReplanCounters& c) {
  EXPECT_EQ(c.in_flight, 0);  // after Drain
  EXPECT_EQ(c.completed, c.requests);
  EXPECT_EQ(c.requests, c.applied + c.fallbacks + c.stale + c.awaiting);
  EXPECT_EQ(c.dropped, c.stale + c.refused);
  EXPECT_EQ(c.fallbacks, c.fallback_no_path + c.fallback_too_long + c.fallback_start_blocked);
  EXPECT_LE(c.latency_p50_ms, c.latency_p95_ms);
  EXPECT_LE(c.latency_p95_ms, c.latency_p99_ms);
  if (c.completed > 0) {
    EXPECT_GT(c.latency_p50_ms, 0);
  }
}

TEST(Replanner, NoneIsANoOp) {
  const Trace none = RunEnv(World(), Global("none", "train", 1), 4, 80);
  EXPECT_EQ(none.counters.requests, 0);
  EXPECT_EQ(none.counters.completed, 0);
  // Same as never constructing one: the waypoints only advance.
  const WorldConfig w = World();
  BatchEnv env(w, 4, kMaps);
  env.Reset();
  std::vector<double> poses;
  for (int s = 0; s < 80; ++s) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, s);
    env.Step();
    for (int e = 0; e < 4; ++e) poses.push_back(env.robot(e).x), poses.push_back(env.robot(e).y);
  }
  EXPECT_EQ(none.poses, poses);
}

TEST(Replanner, TrainModeAppliesPlansAndCountersAddUp) {
  for (const char* planner : {"astar", "ppp"}) {
    const Trace t = RunEnv(World(), Global(planner, "train", 2), 16, 150);
    const ReplanCounters& c = t.counters;
    EXPECT_GT(c.requests, 0) << planner;
    EXPECT_GT(c.applied, 0) << planner;
    ExpectCountersAddUp(c);
  }
}

TEST(Replanner, FallbacksKeepTheOldWaypoints) {
  // Every path "too long": plans are computed but never change what the robots do.
  GlobalPlannerConfig g = Global("ppp", "train", 2);
  g.length_slack = 10;
  const Trace t = RunEnv(World(), g, 8, 120);
  const Trace none = RunEnv(World(), Global("none", "train", 1), 8, 120);
  EXPECT_GT(t.counters.fallbacks, 0);
  EXPECT_EQ(t.counters.applied, 0);
  EXPECT_EQ(t.counters.fallback_too_long, t.counters.fallbacks);
  EXPECT_EQ(t.poses, none.poses);
  EXPECT_EQ(t.waypoints, none.waypoints);
}

TEST(Replanner, EvalModeIsDeterministicAcrossThreadCounts) {
  const WorldConfig w = World(5);
  const Trace a = RunEnv(w, Global("ppp", "eval", 1), 12, 150);
  const Trace b = RunEnv(w, Global("ppp", "eval", 4), 12, 150);
  const Trace a2 = RunEnv(w, Global("ppp", "eval", 1), 12, 150);
  const Trace b2 = RunEnv(w, Global("ppp", "eval", 4), 12, 150);
  EXPECT_GT(a.counters.applied, 0);
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.waypoints, b.waypoints);
  EXPECT_EQ(a.poses, a2.poses);
  EXPECT_EQ(b.poses, b2.poses);
  for (const Trace* t : {&b, &a2, &b2}) {
    EXPECT_EQ(t->counters.requests, a.counters.requests);
    EXPECT_EQ(t->counters.applied, a.counters.applied);
    EXPECT_EQ(t->counters.fallbacks, a.counters.fallbacks);
    EXPECT_EQ(t->counters.stale, a.counters.stale);
  }
  ExpectCountersAddUp(a.counters);
  // And replanning changed what happened (against the fixed waypoints).
  const Trace none = RunEnv(w, Global("none", "eval", 1), 12, 150);
  EXPECT_NE(a.poses, none.poses);
}

TEST(Replanner, PlansOnLayoutsThatSlotsReplaceEveryEpisode) {
  // Unlimited scenes: short episodes, so slots move to new layouts while plans on their old
  // ones are queued or running (the replanner holds those maps).
  const std::vector<std::string> maps = {"gen:caves:*", "gen:offices:*", "proc:11:16"};
  const WorldConfig w = World(9, 150);
  const Trace train = RunEnv(w, Global("ppp", "train", 2), 16, 400, maps);
  EXPECT_GT(train.counters.applied, 0);
  EXPECT_GT(train.counters.stale, 0);
  ExpectCountersAddUp(train.counters);
  // Eval mode stays independent of the thread count.
  const Trace a = RunEnv(w, Global("ppp", "eval", 1), 12, 300, maps);
  const Trace b = RunEnv(w, Global("ppp", "eval", 3), 12, 300, maps);
  EXPECT_GT(a.counters.applied, 0);
  EXPECT_EQ(a.poses, b.poses);
  EXPECT_EQ(a.waypoints, b.waypoints);
  ExpectCountersAddUp(a.counters);
}

TEST(Replanner, EvalAppliesExactlyLatencyStepsAfterTheRequest) {
  GlobalPlannerConfig g = Global("ppp", "eval", 2);
  g.latency_steps = 3;
  const WorldConfig w = World(9);
  BatchEnv env(w, 1, kMaps);
  Replanner replanner(g, env);
  env.Reset();
  replanner.Update(env);
  int checked = 0;
  for (int s = 0; s < 600 && checked < 3; ++s) {
    const ReplanCounters before = replanner.counters();
    ActTrivial(TrivialPolicy::kStraight, env, 1, s);
    env.Step();
    replanner.Update(env);
    if (replanner.counters().requests == before.requests || !replanner.Outstanding(0)) continue;
    // A request at this step: nothing is taken for the next latency_steps - 1 steps ...
    const uint64_t serial = env.episode_serial(0);
    const ReplanCounters now = replanner.counters();
    const int64_t taken = now.applied + now.fallbacks;
    bool ended = false;
    for (int k = 1; k < g.latency_steps; ++k) {
      ActTrivial(TrivialPolicy::kStraight, env, 1, ++s);
      env.Step();
      replanner.Update(env);
      ended = ended || env.episode_serial(0) != serial;
      const ReplanCounters c = replanner.counters();
      if (!ended) {
        EXPECT_EQ(c.applied + c.fallbacks, taken);
      }
    }
    // ... and it is taken at exactly latency_steps.
    ActTrivial(TrivialPolicy::kStraight, env, 1, ++s);
    env.Step();
    replanner.Update(env);
    if (ended || env.episode_serial(0) != serial) continue;
    const ReplanCounters c = replanner.counters();
    EXPECT_EQ(c.applied + c.fallbacks, taken + 1);
    ++checked;
  }
  EXPECT_GT(checked, 0);
}

TEST(Replanner, StalePlansAreDroppedAfterAReset) {
  const WorldConfig w = World(4);
  BatchEnv env(w, 16, kMaps);
  Replanner replanner(Global("ppp", "train", 1), env);
  env.Reset();
  replanner.Update(env);
  int target = -1;
  for (int s = 0; s < 400 && target < 0; ++s) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, s);
    env.Step();
    replanner.Update(env);
    for (int e = 0; e < env.num_envs() && target < 0; ++e)
      if (replanner.Outstanding(e)) target = e;
  }
  ASSERT_GE(target, 0);
  // A new episode in that slot before the plan is taken: it must not land on the new episode.
  env.ResetEnv(target, env.ScheduledKey(target));
  std::vector<Waypoint> fresh(env.waypoints(target),
                              env.waypoints(target) + env.num_waypoints(target));
  const int64_t stale = replanner.counters().stale;
  replanner.Drain();
  replanner.Update(env);
  EXPECT_GT(replanner.counters().stale, stale);
  ASSERT_EQ(env.num_waypoints(target), int(fresh.size()));
  for (size_t k = 0; k < fresh.size(); ++k) {
    EXPECT_EQ(env.waypoints(target)[k].x, fresh[k].x);
    EXPECT_EQ(env.waypoints(target)[k].y, fresh[k].y);
  }
}

TEST(Replanner, FullQueueRefuses) {
  GlobalPlannerConfig g = Global("ppp", "train", 1);
  g.queue_capacity = 1;
  const WorldConfig w = World(6);
  BatchEnv env(w, 64, kMaps);
  Replanner replanner(g, env);
  env.Reset();
  replanner.Update(env);
  for (int s = 0; s < 300 && replanner.counters().refused == 0; ++s) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, s);
    env.Step();
    replanner.Update(env);
  }
  replanner.Drain();
  const ReplanCounters c = replanner.counters();
  EXPECT_GT(c.refused, 0);
  ExpectCountersAddUp(c);
}

TEST(Replanner, DestructorJoinsWithRequestsInFlight) {
  const WorldConfig w = World(8);
  for (int round = 0; round < 5; ++round) {
    BatchEnv env(w, 32, kMaps);
    auto replanner = std::make_unique<Replanner>(Global("ppp", "train", 3), env);
    env.Reset();
    replanner->Update(env);
    for (int s = 0; s < 200 && replanner->counters().in_flight == 0; ++s) {
      ActTrivial(TrivialPolicy::kStraight, env, 1, s);
      env.Step();
      replanner->Update(env);
    }
    // What the name says: the destructor runs while requests are still queued or planning.
    ASSERT_GT(replanner->counters().in_flight, 0) << "round " << round;
    replanner.reset();  // must join promptly, queued requests abandoned
  }
}

// The observation an action is chosen from names the waypoints its reward is computed on: right
// after a plan is applied, the vector observation's goal and waypoint slots are those of the
// env's new waypoints (before the fix they still showed the old ones for one step).
TEST(Replanner, AppliedPlansAreInTheNextObservation) {
  GlobalPlannerConfig g = Global("ppp", "eval", 1);
  g.latency_steps = 1;
  const WorldConfig w = World(9);
  BatchEnv env(w, 4, kMaps);
  Sensor sensor(w.sensor);
  Replanner replanner(g, env);
  env.Reset();
  replanner.Update(env);
  int boundaries = 0;
  for (int s = 0; s < 600 && boundaries < 5; ++s) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, s);
    env.Step();
    std::vector<float> observed(env.vector_obs(), env.vector_obs() + 4 * env.vector_size());
    const int64_t applied = replanner.counters().applied;
    replanner.Update(env);
    if (replanner.counters().applied == applied) continue;
    for (int e = 0; e < 4; ++e) {
      const RobotState& r = env.robot(e);
      float expect[kObsPrevActionOffset];
      sensor.EncodeWaypoints(RobotPose{r.x, r.y, r.yaw}, env.goal(e), env.waypoints(e),
                             env.num_waypoints(e), expect);
      const float* got = env.vector_obs() + size_t(e) * env.vector_size();
      bool changed = false;
      for (int k = 0; k < kObsPrevActionOffset; ++k) {
        EXPECT_EQ(got[k], expect[k]) << "env " << e << " float " << k << " at step " << s;
        changed |= got[k] != observed[size_t(e) * env.vector_size() + k];
      }
      // Only the goal and waypoint slots are rewritten.
      for (int k = kObsPrevActionOffset; k < env.vector_size(); ++k)
        EXPECT_EQ(got[k], observed[size_t(e) * env.vector_size() + k]);
      boundaries += changed;
    }
  }
  EXPECT_GE(boundaries, 5);
}

}  // namespace
}  // namespace socnav
