#pragma once
// Unicycle kinematics and wall contact (protocol.md): v = max_speed * a0, omega = max_turn * a1;
// the heading turns first, then the position moves along the new heading. A move whose end point
// is not in a free cell of the (non-inflated) occupancy grid is blocked: the position stays, the
// heading still turns, and the consecutive-contact counter grows; a free move resets it.
#include "envs/config.h"
#include "envs/grid.h"

namespace socnav {

struct RobotState {
  double x = 0, y = 0, yaw = 0;  // yaw in (-pi, pi]
  double v = 0, omega = 0;       // last commanded velocities (after clamping and the stuck rule;
                                 // v is the command even when the move was blocked)
  int consecutive_contacts = 0;
  int total_contacts = 0;
};

struct RobotStepResult {
  bool blocked = false;         // the move hit a wall
  bool random_action = false;   // the stuck rule replaced the action
  bool action_clamped = false;  // the action had NaN or out-of-range entries
};

// Clamps an action to [-1, 1]^2; NaN becomes 0. Returns true when anything changed.
bool ClampAction(double* a0, double* a1);

// One step of dt_s. The action is clamped first (ClampAction). When the robot has had
// `stuck_contacts` consecutive blocked moves before this step, the action is replaced by
// (random0, random1), uniform draws in [-1, 1] supplied by the caller's stream, and the result
// says so; the counter keeps growing while random moves stay blocked.
RobotStepResult StepRobot(const OccupancyGrid& grid, const RobotConfig& config, double a0,
                          double a1, double random0, double random1, RobotState* state);

double WrapAngle(double a);  // into (-pi, pi]

}  // namespace socnav
