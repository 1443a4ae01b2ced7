#include "envs/robot.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

namespace socnav {
namespace {

// A 2 m x 2 m room at 0.1 m: free inside, a wall column at cx = 15 (x in [1.5, 1.6)).
OccupancyGrid Room() {
  OccupancyGrid g(20, 20, 0.1, MapOrigin{0, 0, 0}, Cell::kFree);
  for (int cy = 0; cy < 20; ++cy) g.set(15, cy, Cell::kOccupied);
  return g;
}

TEST(Robot, UnicycleTurnsFirstThenMoves) {
  const OccupancyGrid g = Room();
  RobotConfig c;
  RobotState s;
  s.x = 0.5;
  s.y = 0.5;
  s.yaw = 0;
  const RobotStepResult r = StepRobot(g, c, 1.0, 1.0, 0, 0, &s);
  EXPECT_FALSE(r.blocked);
  EXPECT_FALSE(r.random_action);
  EXPECT_FALSE(r.action_clamped);
  const double yaw = M_PI / 2 * 0.1;  // omega * dt
  EXPECT_NEAR(s.yaw, yaw, 1e-12);
  // The move follows the new heading, not the old one.
  EXPECT_NEAR(s.x, 0.5 + 0.05 * std::cos(yaw), 1e-12);
  EXPECT_NEAR(s.y, 0.5 + 0.05 * std::sin(yaw), 1e-12);
  EXPECT_NEAR(s.v, 0.5, 1e-12);
  EXPECT_NEAR(s.omega, M_PI / 2, 1e-12);
}

TEST(Robot, ReverseAndHalfSpeed) {
  const OccupancyGrid g = Room();
  RobotConfig c;
  RobotState s;
  s.x = 0.5;
  s.y = 0.5;
  s.yaw = M_PI / 2;
  StepRobot(g, c, -0.5, 0.0, 0, 0, &s);
  EXPECT_NEAR(s.x, 0.5, 1e-12);
  EXPECT_NEAR(s.y, 0.5 - 0.025, 1e-12);
  EXPECT_NEAR(s.yaw, M_PI / 2, 1e-12);
}

TEST(Robot, HeadingWrapsIntoMinusPiPi) {
  EXPECT_NEAR(WrapAngle(3 * M_PI / 2), -M_PI / 2, 1e-12);
  EXPECT_NEAR(WrapAngle(-3 * M_PI / 2), M_PI / 2, 1e-12);
  EXPECT_EQ(WrapAngle(-M_PI), M_PI);
  EXPECT_EQ(WrapAngle(M_PI), M_PI);
  const OccupancyGrid g = Room();
  RobotState s;
  s.x = s.y = 0.5;
  s.yaw = M_PI - 0.01;
  StepRobot(g, RobotConfig{}, 0, 1, 0, 0, &s);
  EXPECT_NEAR(s.yaw, -M_PI + (M_PI / 2 * 0.1 - 0.01), 1e-12);
  EXPECT_GT(s.yaw, -M_PI);
  EXPECT_LE(s.yaw, M_PI);
}

TEST(Robot, BlockedMoveKeepsPositionTurnsHeadingAndCounts) {
  const OccupancyGrid g = Room();
  RobotConfig c;
  RobotState s;
  s.x = 1.48;  // 2 cm from the wall at x = 1.5
  s.y = 1.0;
  s.yaw = 0;
  const RobotStepResult r = StepRobot(g, c, 1.0, 0.2, 0, 0, &s);
  EXPECT_TRUE(r.blocked);
  EXPECT_EQ(s.x, 1.48);
  EXPECT_EQ(s.y, 1.0);
  EXPECT_NEAR(s.yaw, M_PI / 2 * 0.2 * 0.1, 1e-12);
  EXPECT_EQ(s.consecutive_contacts, 1);
  EXPECT_EQ(s.total_contacts, 1);
  // A free move (backwards) resets the consecutive counter, not the total.
  const RobotStepResult back = StepRobot(g, c, -1.0, 0.0, 0, 0, &s);
  EXPECT_FALSE(back.blocked);
  EXPECT_EQ(s.consecutive_contacts, 0);
  EXPECT_EQ(s.total_contacts, 1);
}

TEST(Robot, LeavingTheGridIsBlocked) {
  const OccupancyGrid g = Room();
  RobotState s;
  s.x = 0.02;
  s.y = 1.0;
  s.yaw = M_PI;
  EXPECT_TRUE(StepRobot(g, RobotConfig{}, 1.0, 0.0, 0, 0, &s).blocked);
  EXPECT_EQ(s.x, 0.02);
}

TEST(Robot, RandomActionAfterFiveConsecutiveContacts) {
  const OccupancyGrid g = Room();
  RobotConfig c;
  ASSERT_EQ(c.stuck_contacts, 5);
  RobotState s;
  s.x = 1.48;
  s.y = 1.0;
  s.yaw = 0;
  // Five blocked pushes straight into the wall, each with the policy's own action.
  for (int i = 1; i <= 5; ++i) {
    const RobotStepResult r = StepRobot(g, c, 1.0, 0.0, -1.0, 0.0, &s);
    EXPECT_TRUE(r.blocked);
    EXPECT_FALSE(r.random_action) << i;
    EXPECT_EQ(s.consecutive_contacts, i);
  }
  // The sixth step applies the supplied random action (here: full reverse), flagged.
  const RobotStepResult r = StepRobot(g, c, 1.0, 0.0, -1.0, 0.5, &s);
  EXPECT_TRUE(r.random_action);
  EXPECT_FALSE(r.blocked);
  EXPECT_NEAR(s.v, -0.5, 1e-12);
  EXPECT_NEAR(s.omega, M_PI / 4, 1e-12);
  EXPECT_LT(s.x, 1.48);
  EXPECT_EQ(s.consecutive_contacts, 0);
  EXPECT_EQ(s.total_contacts, 5);
  // Back to the policy's action.
  EXPECT_FALSE(StepRobot(g, c, 0.0, 0.0, -1.0, 0.0, &s).random_action);
}

TEST(Robot, RandomActionRepeatsWhileStillBlocked) {
  const OccupancyGrid g = Room();
  RobotConfig c;
  RobotState s;
  s.x = 1.48;
  s.y = 1.0;
  s.consecutive_contacts = 5;
  // The random action also pushes into the wall: blocked, counter grows, rule stays on.
  RobotStepResult r = StepRobot(g, c, -1.0, 0.0, 1.0, 0.0, &s);
  EXPECT_TRUE(r.random_action);
  EXPECT_TRUE(r.blocked);
  EXPECT_EQ(s.consecutive_contacts, 6);
  r = StepRobot(g, c, -1.0, 0.0, 1.0, 0.0, &s);
  EXPECT_TRUE(r.random_action);
}

TEST(Robot, ClampActionHandlesNanAndRange) {
  double a0 = std::numeric_limits<double>::quiet_NaN(), a1 = 0.3;
  EXPECT_TRUE(ClampAction(&a0, &a1));
  EXPECT_EQ(a0, 0.0);
  EXPECT_EQ(a1, 0.3);
  a0 = 2.5;
  a1 = -7;
  EXPECT_TRUE(ClampAction(&a0, &a1));
  EXPECT_EQ(a0, 1.0);
  EXPECT_EQ(a1, -1.0);
  a0 = -1;
  a1 = 1;
  EXPECT_FALSE(ClampAction(&a0, &a1));
  a0 = std::numeric_limits<double>::infinity();
  a1 = -std::numeric_limits<double>::infinity();
  EXPECT_TRUE(ClampAction(&a0, &a1));
  EXPECT_EQ(a0, 1.0);
  EXPECT_EQ(a1, -1.0);
}

TEST(Robot, StepClampsActionsAndNanNeverMoves) {
  const OccupancyGrid g = Room();
  RobotState s;
  s.x = s.y = 0.5;
  const RobotStepResult r =
      StepRobot(g, RobotConfig{}, std::numeric_limits<double>::quiet_NaN(), 3.0, 0, 0, &s);
  EXPECT_TRUE(r.action_clamped);
  EXPECT_EQ(s.x, 0.5);
  EXPECT_EQ(s.y, 0.5);
  EXPECT_NEAR(s.yaw, M_PI / 2 * 0.1, 1e-12);
  EXPECT_TRUE(std::isfinite(s.yaw));
}

}  // namespace
}  // namespace socnav
