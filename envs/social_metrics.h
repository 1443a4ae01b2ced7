#pragma once
// The social-navigation metrics of the evaluation guidelines (Francis et al. 2023, "Principles
// and guidelines for evaluating social robot navigation algorithms") beyond the protocol's
// SR/TS/PSV/CO/TO, which stay as they are. BatchEnv feeds one tally per episode, step by step;
// Finish turns it into the per-episode values that episodes.csv and summary.json carry.
//
//   spl                success * geodesic / max(path length, geodesic) (Anderson et al. 2018)
//   min_ped_dist_m     closest robot-pedestrian centre distance (-1 without pedestrians)
//   time_near_ped_s    time with a pedestrian within near_radius_m (0.5 m: the PSV radius)
//   min_ttc_s          least time to collision over the episode, robot and pedestrians held at
//                      their current velocities, capped at kTtcHorizonS (0 while touching)
//   path_irregularity  rotation beyond what facing the goal needed, per metre travelled:
//                      (sum |dyaw| - |bearing to goal at the start|)+ / path length (Guzzi et al.)
//   mean_speed_mps     path length / episode time
//   mean_accel_mps2, max_accel_mps2, mean_jerk_mps3
//                      of the robot's velocity vector by finite differences (from rest)
//   stalled_s          time the robot moved slower than kStallSpeedMps (failure to progress)
#include <cstdint>

namespace socnav {

inline constexpr double kTtcHorizonS = 10.0;
inline constexpr double kStallSpeedMps = 0.05;

// Least t >= 0 at which two discs at relative position (px, py) and relative velocity
// (vx, vy) come within `radius` of each other; 0 when already within; kTtcHorizonS when never
// within the horizon.
double TimeToCollision(double px, double py, double vx, double vy, double radius);

struct SocialMetrics {
  double spl = 0, min_ped_dist_m = -1, time_near_ped_s = 0, min_ttc_s = kTtcHorizonS;
  double path_irregularity = 0, mean_speed_mps = 0, mean_accel_mps2 = 0, max_accel_mps2 = 0;
  double mean_jerk_mps3 = 0, stalled_s = 0;
};

// Calls f(name, value) for each metric but min_ped_dist_m (which EpisodeRecord has already),
// in the order of the columns of episodes.csv; M is SocialMetrics or const SocialMetrics.
template <class M, class F>
void ForEachSocialMetric(M& m, F&& f) {
  f("spl", m.spl);
  f("time_near_ped_s", m.time_near_ped_s);
  f("min_ttc_s", m.min_ttc_s);
  f("path_irregularity", m.path_irregularity);
  f("mean_speed_mps", m.mean_speed_mps);
  f("mean_accel_mps2", m.mean_accel_mps2);
  f("max_accel_mps2", m.max_accel_mps2);
  f("mean_jerk_mps3", m.mean_jerk_mps3);
  f("stalled_s", m.stalled_s);
}

class SocialTally {
 public:
  // The episode's start pose and goal.
  void Start(double x, double y, double yaw, double goal_x, double goal_y, double dt_s);
  // One step: the robot's new pose, its centre distance to the nearest pedestrian (1e9: none),
  // whether one is within the near radius, and the step's least time to collision.
  void Step(double x, double y, double yaw, double nearest_ped_m, bool near_ped, double ttc_s);
  SocialMetrics Finish(bool success, double geodesic_m) const;

 private:
  double dt_ = 0.1, x_ = 0, y_ = 0, yaw_ = 0, vx_ = 0, vy_ = 0, ax_ = 0, ay_ = 0;
  double start_turn_ = 0, turn_ = 0, path_ = 0, min_ped_ = 1e9, min_ttc_ = kTtcHorizonS;
  double accel_sum_ = 0, accel_max_ = 0, jerk_sum_ = 0;
  int steps_ = 0, near_steps_ = 0, stalled_steps_ = 0;
};

}  // namespace socnav
