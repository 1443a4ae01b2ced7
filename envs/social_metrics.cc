#include "envs/social_metrics.h"

#include <algorithm>
#include <cmath>

#include "envs/robot.h"

namespace socnav {

double TimeToCollision(double px, double py, double vx, double vy, double radius) {
  const double c = px * px + py * py - radius * radius;
  if (c <= 0) return 0;
  // |p + v t| = radius: a t^2 + 2 b t + c = 0; approaching needs b < 0 and a real root.
  const double a = vx * vx + vy * vy, b = px * vx + py * vy;
  if (a <= 0 || b >= 0) return kTtcHorizonS;
  const double disc = b * b - a * c;
  if (disc < 0) return kTtcHorizonS;
  return std::min(kTtcHorizonS, (-b - std::sqrt(disc)) / a);
}

void SocialTally::Start(double x, double y, double yaw, double goal_x, double goal_y, double dt_s) {
  *this = SocialTally{};
  dt_ = dt_s;
  x_ = x;
  y_ = y;
  yaw_ = yaw;
  start_turn_ = std::abs(WrapAngle(std::atan2(goal_y - y, goal_x - x) - yaw));
}

void SocialTally::Step(double x, double y, double yaw, double nearest_ped_m, bool near_ped,
                       double ttc_s) {
  const double vx = (x - x_) / dt_, vy = (y - y_) / dt_;
  const double ax = (vx - vx_) / dt_, ay = (vy - vy_) / dt_;
  const double accel = std::hypot(ax, ay);
  const double moved = std::hypot(x - x_, y - y_);
  accel_sum_ += accel;
  accel_max_ = std::max(accel_max_, accel);
  // Jerk needs two accelerations: none on the first step.
  if (steps_ > 0) jerk_sum_ += std::hypot(ax - ax_, ay - ay_) / dt_;
  turn_ += std::abs(WrapAngle(yaw - yaw_));
  path_ += moved;
  if (moved < kStallSpeedMps * dt_) ++stalled_steps_;
  if (near_ped) ++near_steps_;
  min_ped_ = std::min(min_ped_, nearest_ped_m);
  min_ttc_ = std::min(min_ttc_, ttc_s);
  x_ = x, y_ = y, yaw_ = yaw, vx_ = vx, vy_ = vy, ax_ = ax, ay_ = ay;
  ++steps_;
}

SocialMetrics SocialTally::Finish(bool success, double geodesic_m) const {
  SocialMetrics m;
  if (success && geodesic_m > 0) m.spl = geodesic_m / std::max(path_, geodesic_m);
  m.min_ped_dist_m = min_ped_ < 1e8 ? min_ped_ : -1;
  m.time_near_ped_s = near_steps_ * dt_;
  m.min_ttc_s = min_ttc_;
  if (path_ > 1e-9) m.path_irregularity = std::max(0.0, turn_ - start_turn_) / path_;
  if (steps_ > 0) {
    m.mean_speed_mps = path_ / (steps_ * dt_);
    m.mean_accel_mps2 = accel_sum_ / steps_;
    m.max_accel_mps2 = accel_max_;
  }
  if (steps_ > 1) m.mean_jerk_mps3 = jerk_sum_ / (steps_ - 1);
  m.stalled_s = stalled_steps_ * dt_;
  return m;
}

}  // namespace socnav
