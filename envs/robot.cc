#include "envs/robot.h"

#include <algorithm>
#include <cmath>

namespace socnav {

double WrapAngle(double a) {
  a = std::remainder(a, 2.0 * M_PI);  // in [-pi, pi]
  return a <= -M_PI ? a + 2.0 * M_PI : a;
}

bool ClampAction(double* a0, double* a1) {
  bool changed = false;
  for (double* a : {a0, a1}) {
    double v = std::isnan(*a) ? 0.0 : std::clamp(*a, -1.0, 1.0);
    // NaN compares unequal to everything, so this also flags it.
    if (!(v == *a)) changed = true;
    *a = v;
  }
  return changed;
}

RobotStepResult StepRobot(const OccupancyGrid& grid, const RobotConfig& config, double a0,
                          double a1, double random0, double random1, RobotState* state) {
  RobotStepResult result;
  result.action_clamped = ClampAction(&a0, &a1);
  // Stuck rule: after stuck_contacts consecutive blocked moves, the supplied random action.
  if (state->consecutive_contacts >= config.stuck_contacts) {
    a0 = random0;
    a1 = random1;
    ClampAction(&a0, &a1);
    result.random_action = true;
  }
  state->v = config.max_speed_mps * a0;
  state->omega = config.max_turn_rps * a1;
  // Turn first, then move along the new heading.
  state->yaw = WrapAngle(state->yaw + state->omega * config.dt_s);
  const double nx = state->x + state->v * config.dt_s * std::cos(state->yaw);
  const double ny = state->y + state->v * config.dt_s * std::sin(state->yaw);
  if (grid.IsFreeAt(nx, ny)) {
    state->x = nx;
    state->y = ny;
    state->consecutive_contacts = 0;
  } else {
    result.blocked = true;
    ++state->consecutive_contacts;
    ++state->total_contacts;
  }
  return result;
}

}  // namespace socnav
