#include "engine/takeover.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <vector>

#include "core/error.h"
#include "engine/dwa.h"
#include "engine/policies.h"
#include "envs/robot.h"

namespace socnav {
namespace {

// The protocol's unicycle: v = 0.5 a0 m/s, omega = pi/2 a1 rad/s, dt 0.1 s.
void Move(RobotState& r, const float* a) {
  r.yaw = WrapAngle(r.yaw + M_PI / 2 * a[1] * 0.1);
  r.x += 0.5 * a[0] * 0.1 * std::cos(r.yaw);
  r.y += 0.5 * a[0] * 0.1 * std::sin(r.yaw);
}

TEST(DriveToPointTest, ReachesPointsAheadForwardsAndBehindBackwards) {
  for (double tx : {-2.0, -0.5, 0.5, 2.0})
    for (double ty : {-1.5, 0.0, 1.0}) {
      RobotState r;  // at the origin facing +x
      float a[2];
      DriveToPoint(r, tx, ty, a);
      // The first action leads with the end that faces the point.
      if (tx > 0) {
        EXPECT_GE(a[0], 0.0f) << tx << "," << ty;
      } else {
        EXPECT_LE(a[0], 0.0f) << tx << "," << ty;
      }
      int steps = 0;
      while (std::hypot(r.x - tx, r.y - ty) > 0.1 && steps < 300) {
        DriveToPoint(r, tx, ty, a);
        Move(r, a);
        ++steps;
      }
      EXPECT_LT(steps, 300) << "did not reach " << tx << "," << ty;
    }
}

TEST(TakeoverTest, ParsesModesAndRefusesOthers) {
  EXPECT_EQ(ParseTakeoverMode("straight", "k"), TakeoverMode::kStraight);
  EXPECT_EQ(ParseTakeoverMode("yield", "k"), TakeoverMode::kYield);
  EXPECT_EQ(ParseTakeoverMode("aside", "k"), TakeoverMode::kAside);
  EXPECT_THROW(ParseTakeoverMode("push", "train.takeover"), ConfigError);
}

TakeoverConfig YieldConfig() {
  TakeoverConfig c;
  c.stall_steps = 20;
  c.mode = "yield";
  return c;
}

// Moves slot 0 along +x for `metres` (the policy's doing) in 0.31 m hops, each one progress
// for the detector and a point of the trail; the pedestrian far.
void DriveForward(Takeover& t, RobotState& r, double metres) {
  for (int i = 0; i < int(std::lround(metres / 0.31)); ++i) {
    r.x += 0.31;
    t.Observe(0, r, 10.0, false, true);
    ASSERT_FALSE(t.driving(0));
  }
}

// Stands still until the detector fires.
void Stall(Takeover& t, const RobotState& r, double ped_m, int steps) {
  for (int i = 0; i < steps; ++i) t.Observe(0, r, ped_m, false, true);
}

TEST(TakeoverTest, YieldBacksAlongThePathWaitsThenHandsBack) {
  const TakeoverConfig c = YieldConfig();
  Takeover t(c, 1);
  RobotState r;
  t.Reset(0, r);
  DriveForward(t, r, 3.0);
  const double stall_x = r.x;
  Stall(t, r, 1.0, c.stall_steps - 1);
  EXPECT_FALSE(t.driving(0));
  EXPECT_TRUE(t.Observe(0, r, 1.0, false, true));  // true on the step it takes over
  ASSERT_TRUE(t.driving(0));
  EXPECT_FALSE(t.Observe(0, r, 1.0, false, true));
  EXPECT_EQ(t.yields(), 1);
  EXPECT_EQ(t.takeovers(), 0);
  // It backs out (facing the way it came) to 0.8 m behind, then waits while the pedestrian is
  // within 1.5 m, and hands back once it is not.
  float a[2];
  int steps = 0;
  for (; steps < 60; ++steps) {
    ASSERT_TRUE(t.Act(0, r, nullptr, a));
    if (a[0] == 0.0f && a[1] == 0.0f) break;  // waiting
    EXPECT_LE(a[0], 0.0f);
    Move(r, a);
    t.Observe(0, r, 1.0, false, true);
  }
  EXPECT_NEAR(stall_x - r.x, c.yield_back_m, 0.2);
  EXPECT_NEAR(r.y, 0.0, 1e-6);
  for (int i = 0; i < 5; ++i) {
    ASSERT_TRUE(t.Act(0, r, nullptr, a));
    EXPECT_EQ(a[0], 0.0f);
    t.Observe(0, r, 1.2, false, true);
  }
  t.Observe(0, r, 1.6, false, true);
  EXPECT_FALSE(t.driving(0));
  EXPECT_FALSE(t.Act(0, r, nullptr, a));
  // Back under the policy, a second stall yields again from where it now is.
  Stall(t, r, 1.0, c.stall_steps);
  EXPECT_TRUE(t.driving(0));
  EXPECT_EQ(t.yields(), 2);
}

// A free room 8 x 6 m (origin at 0, 0), or a corridor 1.2 m wide along y = 3 through it.
PlanningMap Room(bool corridor) {
  OccupancyGrid g(80, 60, 0.1, MapOrigin{0, 0, 0}, Cell::kOccupied);
  for (int y = 1; y < 59; ++y)
    for (int x = 1; x < 79; ++x)
      if (!corridor || std::abs((y + 0.5) * 0.1 - 3.0) < 0.6) g.set(x, y, Cell::kFree);
  return BuildPlanningMap(g, 0.25);
}

TEST(TakeoverTest, AsideStepsOutOfThePedestriansWayOrBacksWhereThereIsNoRoom) {
  for (const bool corridor : {false, true}) {
    const PlanningMap map = Room(corridor);
    TakeoverConfig c = YieldConfig();
    c.mode = "aside";
    Takeover t(c, 1);
    RobotState r;
    r.x = 1.0;
    r.y = 3.0;
    t.Reset(0, r);
    DriveForward(t, r, 3.1);  // to x = 4.1
    const double stall_x = r.x;
    // A pedestrian 1 m ahead that wants to walk on along -x, through the robot.
    YieldScene scene;
    scene.ped_x = r.x + 1.0;
    scene.ped_y = 3.0;
    scene.ped_dx = -1.0;
    scene.map = &map;
    const auto scene_of = [&scene] { return scene; };
    for (int i = 0; i < c.stall_steps; ++i) t.Observe(0, r, 1.0, false, true, scene_of);
    ASSERT_TRUE(t.driving(0));
    EXPECT_EQ(t.yields(), 1);
    float a[2];
    for (int steps = 0; steps < 80; ++steps) {
      ASSERT_TRUE(t.Act(0, r, nullptr, a));
      if (a[0] == 0.0f && a[1] == 0.0f) break;  // there: waiting
      Move(r, a);
      int cx, cy;
      ASSERT_TRUE(map.grid.WorldToCell(r.x, r.y, &cx, &cy));
      EXPECT_TRUE(map.inflated_free[size_t(map.grid.Index(cx, cy))]) << r.x << "," << r.y;
      t.Observe(0, r, 1.0, false, true, scene_of);
    }
    if (!corridor) {
      // Beside the way (1.1 m off it), about as far from where it stalled.
      EXPECT_GE(std::abs(r.y - 3.0), c.yield_aside_clear_m - 0.15) << r.x << "," << r.y;
      EXPECT_LT(std::hypot(r.x - stall_x, r.y - 3.0), 1.5);
    } else {
      // No point beside the way: it backs along its path, as `yield` does.
      EXPECT_NEAR(stall_x - r.x, c.yield_back_m, 0.2);
      EXPECT_NEAR(r.y, 3.0, 1e-6);
    }
  }
}

TEST(TakeoverTest, YieldHandsBackAfterItsStepLimit) {
  TakeoverConfig c = YieldConfig();
  c.yield_max_steps = 30;
  Takeover t(c, 1);
  RobotState r;
  t.Reset(0, r);
  DriveForward(t, r, 1.0);
  Stall(t, r, 0.8, c.stall_steps);
  ASSERT_TRUE(t.driving(0));
  // The pedestrian never leaves and the robot is held (a wall behind it): 30 steps, then back.
  for (int i = 0; i < c.yield_max_steps - 1; ++i) t.Observe(0, r, 0.8, false, true);
  EXPECT_TRUE(t.driving(0));
  t.Observe(0, r, 0.8, false, true);
  EXPECT_FALSE(t.driving(0));
}

TEST(TakeoverTest, StallsWithoutAPedestrianNearGoToStraightUntilTheEpisodeEnds) {
  for (const std::string mode : {"straight", "yield"}) {
    TakeoverConfig c = YieldConfig();
    c.mode = mode;
    Takeover t(c, 2);
    RobotState r;
    t.Reset(0, r);
    t.Reset(1, r);
    // Slot 1 is not eligible (a sampled slot, or warm-up): never taken.
    for (int i = 0; i < 3 * c.stall_steps; ++i) t.Observe(1, r, 0.5, false, false);
    EXPECT_FALSE(t.driving(1));
    // Slot 0 stalls with its nearest pedestrian 3 m off: `straight` in both modes (and with
    // one 0.5 m off in the straight mode).
    Stall(t, r, mode == "yield" ? 3.0 : 0.5, c.stall_steps);
    ASSERT_TRUE(t.driving(0));
    EXPECT_EQ(t.takeovers(), 1);
    EXPECT_EQ(t.yields(), 0);
    float obs[kVectorObsSize] = {};
    float a[2] = {9, 9}, s[2];
    ASSERT_TRUE(t.Act(0, r, obs, a));
    StraightAction(obs, s);
    EXPECT_EQ(a[0], s[0]);
    EXPECT_EQ(a[1], s[1]);
    for (int i = 0; i < 100; ++i) t.Observe(0, r, 3.0, false, true);
    EXPECT_TRUE(t.driving(0));  // to the end of the episode
    t.Observe(0, r, 3.0, /*ended=*/true, true);
    EXPECT_FALSE(t.driving(0));
  }
}

TEST(TakeoverTest, ProgressReAnchorsTheDetector) {
  const TakeoverConfig c = YieldConfig();
  Takeover t(c, 1);
  RobotState r;
  t.Reset(0, r);
  Stall(t, r, 1.0, c.stall_steps - 1);
  // 0.35 m of progress, then the count starts again.
  r.x += 0.35;
  t.Observe(0, r, 1.0, false, true);
  Stall(t, r, 1.0, c.stall_steps - 1);
  EXPECT_FALSE(t.driving(0));
  Stall(t, r, 1.0, 1);
  EXPECT_TRUE(t.driving(0));
}

// Drives `straight` for 30 steps, then stands still: a stall at step 80.
class DriveThenStop : public LocalPolicy {
 public:
  void Act(BatchEnv& env, int64_t step) override {
    for (int e = 0; e < env.num_envs(); ++e) {
      float* a = env.actions() + 2 * e;
      if (step < 30) {
        StraightAction(env.vector_obs() + size_t(e) * kVectorObsSize, a);
      } else {
        a[0] = a[1] = 0.0f;
      }
    }
  }
  std::string name() const override { return "drive-then-stop"; }
};

// The recovery planner on a BatchEnv: it leaves the inner planner alone until a stall, then
// backs the robots with a pedestrian near and only those.
TEST(YieldRecoveryTest, BacksOnlyRobotsStalledNearAPedestrian) {
  WorldConfig c;
  c.env.seed = 5;
  c.env.threads = 1;
  c.crowd.peds_min = c.crowd.peds_max = 8;
  c.crowd.mode = "coop";
  constexpr int kEnvs = 24;
  BatchEnv env(c, kEnvs, {"proc:11:16", "proc:12:18"});
  env.set_auto_reset(false);
  env.Reset();
  TakeoverConfig tc;
  tc.stall_steps = 50;
  tc.mode = "yield";
  tc.straight_fallback = false;
  auto policy = MakeYieldRecovery(std::make_unique<DriveThenStop>(), tc);
  EXPECT_EQ(policy->name(), "yield:drive-then-stop");
  DriveThenStop inner;
  std::vector<float> want(2 * kEnvs);
  std::vector<double> ped_at_100(kEnvs, 0.0);
  std::vector<bool> taken(kEnvs, false);
  int backed = 0, left_alone_far = 0;
  for (int t = 0; t < 120; ++t) {
    inner.Act(env, t);
    std::copy(env.actions(), env.actions() + 2 * kEnvs, want.begin());
    std::vector<double> ped(kEnvs);
    for (int e = 0; e < kEnvs; ++e) ped[size_t(e)] = env.NearestPedestrianDistance(e);
    if (t == 100) ped_at_100 = ped;
    policy->Act(env, t);
    for (int e = 0; e < kEnvs; ++e) {
      if (env.done()[e] || taken[size_t(e)]) continue;
      if (env.actions()[2 * e] == want[2 * size_t(e)] &&
          env.actions()[2 * e + 1] == want[2 * size_t(e) + 1])
        continue;
      // The first step the recovery drives: a stall (50 steps at least) with a pedestrian near.
      taken[size_t(e)] = true;
      ++backed;
      EXPECT_GE(t, tc.stall_steps) << "env " << e;
      EXPECT_LE(ped[size_t(e)], tc.yield_radius_m) << "env " << e << " step " << t;
    }
    env.Step();
  }
  // Robots standing since step 30 with no pedestrian near are left to the inner planner.
  for (int e = 0; e < kEnvs; ++e)
    left_alone_far += !env.done()[e] && !taken[size_t(e)] && ped_at_100[size_t(e)] > 2.0;
  EXPECT_GT(backed, 0);
  EXPECT_GT(left_alone_far, 0);
  // By name, around any planner.
  EXPECT_EQ(MakeLocalPolicy("yield:straight", c, DwaConfig{}, 0)->name(), "yield:straight");
  EXPECT_EQ(MakeLocalPolicy("aside:straight", c, DwaConfig{}, 0)->name(), "aside:straight");
  // The aside yield's scene is the nearest pedestrian's, on the env's own map.
  for (int e = 0; e < kEnvs; ++e) {
    const YieldScene scene = YieldSceneOf(env, e);
    const RobotState& r = env.robot(e);
    ASSERT_EQ(scene.map, &env.map_of(e));
    EXPECT_NEAR(std::hypot(r.x - scene.ped_x, r.y - scene.ped_y), env.NearestPedestrianDistance(e),
                1e-4);
  }
  EXPECT_THROW(MakeLocalPolicy("yield:nope", c, DwaConfig{}, 0), UsageError);
  std::printf("yield recovery: %d of %d robots backed, %d left alone\n", backed, kEnvs,
              left_alone_far);
}

}  // namespace
}  // namespace socnav
