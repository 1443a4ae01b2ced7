// Unlimited scenes (gen:<kind>:*): a layout per episode, built ahead by LayoutPrefetcher.
#include "envs/layout_prefetch.h"

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <set>
#include <stdexcept>

#include "core/error.h"
#include "envs/batch_env.h"
#include "envs/generators.h"
#include "envs/map_loaders.h"

namespace socnav {
namespace {

const std::vector<std::string> kMaps = {"gen:caves:*", "proc:11:16", "gen:warehouse:*"};

WorldConfig Config(int threads = 1) {
  WorldConfig c;
  c.env.seed = 5;
  c.env.threads = threads;
  c.crowd.peds_min = 2;
  c.crowd.peds_max = 4;
  c.crowd.mode = "mixed";
  c.episode.max_steps = 30;  // many resets
  return c;
}

// Steer toward the next waypoint (the observation's bearing).
void Policy(BatchEnv& env) {
  for (int e = 0; e < env.num_envs(); ++e) {
    const float bearing = env.vector_obs()[size_t(e) * env.vector_size() + kObsWaypointOffset + 1];
    env.actions()[2 * e] = 0.8f * std::cos(bearing * float(M_PI));
    env.actions()[2 * e + 1] = std::clamp(3.f * bearing, -1.f, 1.f);
  }
}

// Per kept env: the scene, outcome and length of every finished episode, and its rewards.
struct RunTrace {
  std::vector<std::string> scenes;
  std::vector<int> steps;
  std::vector<float> rewards;
  int64_t prefetched = 0, built_at_reset = 0;
};

RunTrace RunBatch(const WorldConfig& c, int num_envs, int steps, int keep) {
  BatchEnv env(c, num_envs, kMaps);
  env.Reset();
  RunTrace run;
  for (int t = 0; t < steps; ++t) {
    Policy(env);
    env.Step();
    for (int e = 0; e < keep; ++e) run.rewards.push_back(env.rewards()[e]);
    for (const EpisodeRecord& r : env.finished()) {
      if (r.env >= keep) continue;
      run.scenes.push_back(r.scene);
      run.steps.push_back(r.steps);
    }
  }
  run.prefetched = env.layouts_prefetched();
  run.built_at_reset = env.layouts_built_at_reset();
  return run;
}

TEST(UnlimitedScenes, EveryEpisodeThatDrawsOneGetsANewLayoutOfItsOwnSpec) {
  BatchEnv env(Config(), 6, kMaps);
  EXPECT_TRUE(env.scene_is_unlimited(0));
  EXPECT_FALSE(env.scene_is_unlimited(1));
  EXPECT_THROW(env.map(0), ConfigError);
  env.Reset();
  std::set<std::string> layouts;
  int generated = 0, fixed = 0;
  for (int t = 0; t < 300; ++t) {
    Policy(env);
    env.Step();
    for (const EpisodeRecord& r : env.finished()) {
      if (r.scene == "proc:11:16") {
        ++fixed;
        continue;
      }
      ++generated;
      layouts.insert(r.scene);
      const GeneratorSpec g = ParseGeneratorSpec(r.scene);
      EXPECT_TRUE(g.kind == "caves" || g.kind == "warehouse") << r.scene;
      EXPECT_GE(g.seed, kUnlimitedFirstSeed) << r.scene;
    }
    if (t % 50 != 0) continue;
    // The slot's map is the layout its record names, as LoadMap builds it.
    for (int e = 0; e < env.num_envs(); ++e) {
      if (env.record(e).scene == "proc:11:16") continue;
      const OccupancyGrid g = LoadMap(env.record(e).scene, "");
      ASSERT_EQ(env.map_of(e).grid.cells(), g.cells()) << env.record(e).scene;
    }
  }
  EXPECT_GT(fixed, 5);
  EXPECT_GT(generated, 20);
  EXPECT_EQ(int(layouts.size()), generated);  // never the same layout twice
  // Auto reset builds them ahead; only the first episodes' are built at reset.
  EXPECT_GT(env.layouts_prefetched(), 0);
}

TEST(UnlimitedScenes, DeterministicForAnyThreadCountAndBatchSize) {
  const RunTrace a = RunBatch(Config(1), 4, 200, 3);
  const RunTrace b = RunBatch(Config(2), 7, 200, 3);
  ASSERT_GT(a.scenes.size(), 10u);
  EXPECT_EQ(a.scenes, b.scenes);
  EXPECT_EQ(a.steps, b.steps);
  EXPECT_EQ(a.rewards, b.rewards);
}

TEST(UnlimitedScenes, AnEpisodeKeyGivesTheSameLayoutPrefetchedOrNot) {
  // Evaluation hands out keys itself (no auto reset, nothing prefetched): the same key gives the
  // same layout and the same first observation as the training schedule's.
  BatchEnv train(Config(), 2, kMaps);
  train.Reset();
  BatchEnv eval(Config(), 2, kMaps);
  eval.set_auto_reset(false);
  for (int round = 0; round < 20; ++round) {
    for (int e = 0; e < 2; ++e) {
      const EpisodeKey key = train.ScheduledKey(e);
      train.ResetEnv(e, key);
      eval.ResetEnv(e, key);
      ASSERT_EQ(train.record(e).scene, eval.record(e).scene);
      for (int k = 0; k < train.vector_size(); ++k)
        ASSERT_EQ(train.vector_obs()[size_t(e) * train.vector_size() + k],
                  eval.vector_obs()[size_t(e) * eval.vector_size() + k]);
    }
  }
  EXPECT_GT(train.layouts_prefetched(), 0);
  EXPECT_EQ(eval.layouts_prefetched(), 0);
  EXPECT_GT(eval.layouts_built_at_reset(), 0);
}

TEST(LayoutPrefetcher, TakesWhatWasRequestedAndBuildsTheRestOnTheSpot) {
  std::atomic<int> builds{0};
  LayoutPrefetcher p(3, [&](const std::string& spec) {
    ++builds;
    if (spec == "bad") throw InputError(spec, "cannot build");
    return SceneWorld{spec, nullptr, nullptr, nullptr};
  });
  p.Request(0, "a");
  EXPECT_EQ(p.Take(0, "a").name, "a");
  EXPECT_EQ(p.prefetched(), 1);
  // A request for another spec is not used for this one.
  p.Request(1, "b");
  EXPECT_EQ(p.Take(1, "c").name, "c");
  EXPECT_EQ(p.built_on_take(), 1);
  // A later request replaces an earlier one.
  p.Request(2, "d");
  p.Request(2, "e");
  EXPECT_EQ(p.Take(2, "e").name, "e");
  // A build's error reaches the taker.
  p.Request(0, "bad");
  EXPECT_THROW(p.Take(0, "bad"), InputError);
  EXPECT_THROW(p.Take(1, "bad"), InputError);
  EXPECT_GE(builds.load(), 5);
}

}  // namespace
}  // namespace socnav
