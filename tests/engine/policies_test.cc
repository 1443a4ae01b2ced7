// engine/policies.h and the one local-planner factory: every name it knows makes a planner that
// acts on a batch with finite actions in [-1, 1]; an unknown name is one UsageError.
#include "engine/policies.h"

#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "core/error.h"
#include "engine/dwa.h"
#include "engine/local_policy.h"

namespace socnav {
namespace {

WorldConfig World() {
  WorldConfig c;
  c.env.threads = 1;
  c.crowd.peds_min = c.crowd.peds_max = 3;
  return c;
}

TEST(Policies, EveryFactoryNameActs) {
  const WorldConfig c = World();
  for (const std::string spec : {"random", "straight", "dwa", "yield:straight", "aside:straight",
                                 "yield:dwa", "aside:random"}) {
    SCOPED_TRACE(spec);
    BatchEnv env(c, 3, {"proc:5:16"});
    env.Reset();
    auto policy = MakeLocalPolicy(spec, c, DwaConfig{}, 1);
    EXPECT_EQ(policy->name(), spec);
    for (int t = 0; t < 5; ++t) {
      policy->Act(env, t);
      for (int k = 0; k < 6; ++k) {
        ASSERT_TRUE(std::isfinite(env.actions()[k]));
        ASSERT_LE(std::abs(env.actions()[k]), 1.0f);
      }
      env.Step();
    }
  }
}

TEST(Policies, UnknownNamesAreOneUsageError) {
  const WorldConfig c = World();
  for (const std::string spec : {"nope", "yield:nope", "sac", "dwa:x"}) {
    EXPECT_THROW(MakeLocalPolicy(spec, c, DwaConfig{}, 1), UsageError) << spec;
  }
  EXPECT_THROW(ParseTrivialPolicy("nope"), Error);
}

// `straight` turns towards the next waypoint and drives on when it faces it.
TEST(Policies, StraightHeadsForTheNextWaypoint) {
  float obs[kVectorObsSize] = {};
  float action[2];
  obs[kObsWaypointOffset + 1] = 0.0f;  // dead ahead
  StraightAction(obs, action);
  EXPECT_GT(action[0], 0.5f);
  EXPECT_NEAR(action[1], 0.0f, 1e-6);
  obs[kObsWaypointOffset + 1] = 0.5f;  // 90 degrees to the left
  StraightAction(obs, action);
  EXPECT_GT(action[1], 0.0f);
  obs[kObsWaypointOffset + 1] = -0.5f;  // to the right
  StraightAction(obs, action);
  EXPECT_LT(action[1], 0.0f);
}

}  // namespace
}  // namespace socnav
