#include "envs/rewards.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace socnav {
namespace {

constexpr double kCollision = 0.3;

RewardTerms Reward(const RewardInputs& in, RewardConfig c = {}) {
  return ComputeReward(c, RobotConfig{}, kCollision, in);
}

TEST(Rewards, GoalReplacesDenseTerms) {
  RewardInputs in;
  in.reached_goal = true;
  in.waypoint_dist_prev_m = 1.0;  // would give a dense term otherwise
  in.nearest_visible_ped_m = 0.5;
  const RewardTerms t = Reward(in);
  EXPECT_DOUBLE_EQ(t.total, 20.0);
  EXPECT_DOUBLE_EQ(t.waypoint_distance, 0.0);
}

TEST(Rewards, CollisionAndWall) {
  RewardInputs in;
  in.ped_collision = true;
  EXPECT_DOUBLE_EQ(Reward(in).total, -20.0);
  in = {};
  in.wall_contact = true;
  in.waypoint_dist_prev_m = 2.0;
  EXPECT_DOUBLE_EQ(Reward(in).total, -10.0);
}

TEST(Rewards, WaypointDistanceFullSpeedIsPointThree) {
  RewardInputs in;
  // Moving 0.05 m (v_max * dt) straight at the waypoint.
  in.waypoint_dist_prev_m = 2.0;
  in.waypoint_dist_now_m = 1.95;
  const RewardTerms t = Reward(in);
  EXPECT_NEAR(t.waypoint_distance, 0.3, 1e-12);
  EXPECT_NEAR(t.total, 0.3 - 0.001, 1e-12);
  // Moving away gives the negative.
  std::swap(in.waypoint_dist_prev_m, in.waypoint_dist_now_m);
  EXPECT_NEAR(Reward(in).waypoint_distance, -0.3, 1e-12);
}

// A robot configured not to move (or not to turn) still gets finite rewards: a NaN here would
// poison every critic update that samples the transition.
TEST(Rewards, ARobotThatCannotMoveGetsFiniteRewards) {
  RewardInputs in;
  in.waypoint_dist_prev_m = in.waypoint_dist_now_m = 2.0;
  in.waypoint_bearing_prev = in.waypoint_bearing_now = 0.5;
  RobotConfig still;
  still.max_speed_mps = 0;
  still.max_turn_rps = 0;
  const RewardTerms t = ComputeReward(RewardConfig{}, still, kCollision, in);
  EXPECT_TRUE(std::isfinite(t.total));
  EXPECT_DOUBLE_EQ(t.waypoint_distance, 0.0);
  EXPECT_DOUBLE_EQ(t.orientation, 0.0);
  EXPECT_DOUBLE_EQ(t.total, RewardConfig{}.timestep);
}

TEST(Rewards, OrientationDifferenceAndAbsolute) {
  RewardInputs in;
  // Turning pi/20 (w_max * dt) toward the waypoint.
  in.waypoint_bearing_prev = -0.5;
  in.waypoint_bearing_now = -0.5 + M_PI / 20;
  EXPECT_NEAR(Reward(in).orientation, 0.3, 1e-12);
  RewardConfig abs;
  abs.orientation_mode = "absolute";
  EXPECT_NEAR(Reward(in, abs).orientation, -0.3 * std::abs(in.waypoint_bearing_now) / M_PI, 1e-12);
}

TEST(Rewards, PedestrianAvoidanceRamp) {
  RewardInputs in;
  in.nearest_visible_ped_m = 1.0;
  EXPECT_NEAR(Reward(in).ped_avoidance, 0.0, 1e-12);
  in.nearest_visible_ped_m = 0.65;
  EXPECT_NEAR(Reward(in).ped_avoidance, -0.5, 1e-12);
  in.nearest_visible_ped_m = 0.3;
  EXPECT_NEAR(Reward(in).ped_avoidance, -1.0, 1e-12);
  in.nearest_visible_ped_m = 1.2;
  EXPECT_EQ(Reward(in).ped_avoidance, 0.0);
}

TEST(Rewards, TimeToCollisionTermIsOffByDefaultAndRampsUnderTheHorizon) {
  RewardInputs in;
  in.visible_ttc_s = 0.5;
  EXPECT_EQ(Reward(in).ped_ttc, 0.0);  // the protocol's reward has no such term
  RewardConfig c;
  c.ped_ttc = 2.0;
  c.ped_ttc_horizon_s = 2.0;
  EXPECT_NEAR(Reward(in, c).ped_ttc, -1.5, 1e-12);  // -2 (1 - 0.5 / 2)
  EXPECT_NEAR(Reward(in, c).total, -1.5 + c.timestep, 1e-12);
  in.visible_ttc_s = 2.5;
  EXPECT_EQ(Reward(in, c).ped_ttc, 0.0);
  c.preset = "rl_baseline";  // the baseline has no avoidance terms
  in.visible_ttc_s = 0.5;
  EXPECT_EQ(Reward(in, c).ped_ttc, 0.0);
}

TEST(Rewards, AvoidanceCountsUnseenPedestriansOnlyWhenAskedTo) {
  RewardInputs in;
  in.nearest_visible_ped_m = std::numeric_limits<double>::infinity();  // turned out of view
  in.nearest_ped_m = 0.65;
  EXPECT_EQ(Reward(in).ped_avoidance, 0.0);
  RewardConfig all;
  all.ped_avoidance_from = "all";
  EXPECT_NEAR(Reward(in, all).ped_avoidance, -0.5, 1e-12);
  // A nearer unseen pedestrian wins over a farther visible one.
  in.nearest_visible_ped_m = 0.9;
  EXPECT_NEAR(Reward(in).ped_avoidance, -0.1 / 0.7, 1e-12);
  EXPECT_NEAR(Reward(in, all).ped_avoidance, -0.5, 1e-12);
}

TEST(Rewards, WaypointReachedBonus) {
  RewardInputs in;
  in.waypoint_reached = true;
  EXPECT_NEAR(Reward(in).total, 0.8 - 0.001, 1e-12);
}

TEST(Rewards, RlBaselineDropsOrientationAndAvoidance) {
  RewardInputs in;
  in.waypoint_bearing_prev = 1.0;
  in.waypoint_bearing_now = 0.9;
  in.nearest_visible_ped_m = 0.5;
  in.waypoint_dist_prev_m = 1.0;
  in.waypoint_dist_now_m = 0.99;
  RewardConfig base;
  base.preset = "rl_baseline";
  const RewardTerms full = Reward(in), b = Reward(in, base);
  EXPECT_NE(full.orientation, 0.0);
  EXPECT_NE(full.ped_avoidance, 0.0);
  EXPECT_EQ(b.orientation, 0.0);
  EXPECT_EQ(b.ped_avoidance, 0.0);
  EXPECT_DOUBLE_EQ(b.waypoint_distance, full.waypoint_distance);
  EXPECT_NEAR(b.total, b.waypoint_distance - 0.001, 1e-12);
}

}  // namespace
}  // namespace socnav
