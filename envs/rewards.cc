#include "envs/rewards.h"

#include <cmath>

namespace socnav {

RewardTerms ComputeReward(const RewardConfig& c, const RobotConfig& robot,
                          double ped_collision_radius_m, const RewardInputs& in) {
  RewardTerms t;
  // Terminal events and wall contact replace the dense terms of the step.
  if (in.reached_goal) {
    t.goal = c.goal;
  } else if (in.ped_collision) {
    t.ped_collision = c.ped_collision;
  } else if (in.wall_contact) {
    t.wall_contact = c.wall_contact;
  } else {
    const bool baseline = c.preset == "rl_baseline";
    if (in.waypoint_reached) t.waypoint_reached = c.waypoint_reached;
    // Normalised by the most one step can do; a robot that cannot move (or turn) gets 0, not
    // the NaN of 0 / 0.
    const double max_move = robot.max_speed_mps * robot.dt_s;
    const double max_turn = robot.max_turn_rps * robot.dt_s;
    if (max_move > 0)
      t.waypoint_distance =
          c.waypoint_distance * (in.waypoint_dist_prev_m - in.waypoint_dist_now_m) / max_move;
    if (!baseline) {
      if (c.orientation_mode == "difference") {
        if (max_turn > 0)
          t.orientation = c.orientation *
                          (std::abs(in.waypoint_bearing_prev) - std::abs(in.waypoint_bearing_now)) /
                          max_turn;
      } else {
        t.orientation = -c.orientation * std::abs(in.waypoint_bearing_now) / M_PI;
      }
      const double r = c.ped_avoidance_radius_m;
      const double d = c.ped_avoidance_from == "all" ? in.nearest_ped_m : in.nearest_visible_ped_m;
      if (d <= r && r > ped_collision_radius_m)
        t.ped_avoidance = -c.ped_avoidance * (r - d) / (r - ped_collision_radius_m);
      if (c.ped_ttc > 0 && in.visible_ttc_s < c.ped_ttc_horizon_s)
        t.ped_ttc = -c.ped_ttc * (1.0 - in.visible_ttc_s / c.ped_ttc_horizon_s);
    }
    t.timestep = c.timestep;
  }
  t.total = t.goal + t.ped_collision + t.wall_contact + t.waypoint_reached + t.waypoint_distance +
            t.orientation + t.ped_avoidance + t.timestep + t.ped_ttc;
  return t;
}

}  // namespace socnav
