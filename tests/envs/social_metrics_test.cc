// The guidelines' metrics on a hand-computed trajectory (envs/social_metrics.h).
#include "envs/social_metrics.h"

#include <gtest/gtest.h>

#include <cmath>

namespace socnav {
namespace {

TEST(TimeToCollision, HandComputedCases) {
  // Head-on at 1 m/s from 5 m, radius 1: contact after 4 s.
  EXPECT_NEAR(TimeToCollision(5, 0, -1, 0, 1), 4.0, 1e-12);
  // Diagonal: p = (3, 4), v = (-0.6, -0.8) closes 1 m/s along the line, radius 2: 3 s.
  EXPECT_NEAR(TimeToCollision(3, 4, -0.6, -0.8, 2), 3.0, 1e-12);
  EXPECT_EQ(TimeToCollision(0.5, 0, 1, 0, 1), 0.0);           // touching already
  EXPECT_EQ(TimeToCollision(5, 0, 1, 0, 1), kTtcHorizonS);    // moving apart
  EXPECT_EQ(TimeToCollision(5, 2, -1, 0, 1), kTtcHorizonS);   // passes 2 m wide
  EXPECT_EQ(TimeToCollision(50, 0, -1, 0, 1), kTtcHorizonS);  // beyond the horizon
  EXPECT_EQ(TimeToCollision(5, 0, 0, 0, 1), kTtcHorizonS);    // standing still
}

// Four steps of 0.1 s from (0, 0) facing the goal at (3, 0): two steps ahead at 1 m/s, a stop
// while turning 0.5 rad, then a step sideways while turning back.
SocialTally FourSteps() {
  SocialTally t;
  t.Start(0, 0, 0, 3, 0, 0.1);
  t.Step(0.1, 0, 0, 2.0, false, 10);
  t.Step(0.2, 0, 0, 0.4, true, 3);
  t.Step(0.2, 0, 0.5, 0.45, true, 1.5);
  t.Step(0.2, 0.1, 0, 1.0, false, 10);
  return t;
}

TEST(SocialTally, HandComputedTrajectory) {
  const SocialMetrics m = FourSteps().Finish(/*success=*/true, /*geodesic_m=*/0.25);
  EXPECT_NEAR(m.spl, 0.25 / 0.3, 1e-12);  // path 0.3 m
  EXPECT_NEAR(m.min_ped_dist_m, 0.4, 1e-12);
  EXPECT_NEAR(m.time_near_ped_s, 0.2, 1e-12);
  EXPECT_NEAR(m.min_ttc_s, 1.5, 1e-12);
  // 1 rad of turning, none needed to face the goal, over 0.3 m.
  EXPECT_NEAR(m.path_irregularity, 1.0 / 0.3, 1e-9);
  EXPECT_NEAR(m.mean_speed_mps, 0.75, 1e-12);
  // Velocities (1,0), (1,0), (0,0), (0,1) from rest: |a| = 10, 0, 10, 10 m/s^2.
  EXPECT_NEAR(m.mean_accel_mps2, 7.5, 1e-9);
  EXPECT_NEAR(m.max_accel_mps2, 10.0, 1e-9);
  // Jerks |da|/dt: 100, 100, sqrt(200)/0.1.
  EXPECT_NEAR(m.mean_jerk_mps3, (200.0 + std::sqrt(200.0) / 0.1) / 3.0, 1e-6);
  EXPECT_NEAR(m.stalled_s, 0.1, 1e-12);  // the step that turned on the spot
}

TEST(SocialTally, SplIsZeroOnFailureAndOneOnTheShortestPath) {
  EXPECT_EQ(FourSteps().Finish(false, 0.25).spl, 0.0);
  // A path shorter than the geodesic (the goal radius cuts it) counts as the shortest.
  EXPECT_EQ(FourSteps().Finish(true, 0.5).spl, 1.0);
}

TEST(SocialTally, TurningToFaceTheGoalIsNotIrregular) {
  SocialTally t;
  t.Start(0, 0, M_PI / 2, 3, 0, 0.1);  // facing +y, goal along +x
  t.Step(0, 0, 0, 1e9, false, kTtcHorizonS);
  t.Step(0.1, 0, 0, 1e9, false, kTtcHorizonS);
  const SocialMetrics m = t.Finish(false, 3);
  EXPECT_NEAR(m.path_irregularity, 0.0, 1e-12);
  EXPECT_EQ(m.min_ped_dist_m, -1.0);  // no pedestrian was ever near
  EXPECT_EQ(m.min_ttc_s, kTtcHorizonS);
}

}  // namespace
}  // namespace socnav
