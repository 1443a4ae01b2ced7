#pragma once
// The RRL reward (protocol.md, "Rewards"), one term per config entry. A pure function of what
// happened in a step, so each term is testable by hand.
#include <limits>
#include <string>

#include "core/config.h"
#include "envs/config.h"

namespace socnav {

struct RewardConfig {
  // "rrl": every term below; "rl_baseline": the paper's RL baseline, the same reward without
  // the orientation and pedestrian-avoidance terms (their weights are ignored).
  std::string preset = "rrl";
  double goal = 20.0;            // terminal
  double ped_collision = -20.0;  // terminal
  double wall_contact = -10.0;   // replaces the dense terms of that step
  double waypoint_reached = 0.8;
  double waypoint_radius_m = 0.1;  // a waypoint counts as reached within this distance
  int waypoint_lookahead = 3;      // ... if it is one of the next this many
  double waypoint_distance = 0.3;  // * (d_prev - d_now) / (v_max dt)
  // "difference": 0.3 (|a_prev| - |a_now|) / (w_max dt) (the paper's difference);
  // "absolute": -0.3 |a_now| / pi (the paper code's penalty).
  std::string orientation_mode = "difference";
  double orientation = 0.3;
  double ped_avoidance = 1.0;  // * -(r - d) / (r - ped_collision_radius) when d <= r
  double ped_avoidance_radius_m = 1.0;
  // Whose distance the avoidance term measures: "visible", the nearest pedestrian the robot
  // sees (the paper's code and the protocol), or "all", the nearest one whether seen or not
  // (the paper's text says only "too close to pedestrians"). With "visible" a robot can shed
  // the penalty by turning a pedestrian out of its 90-degree field of view.
  std::string ped_avoidance_from = "visible";
  double timestep = -0.001;
  // Not in the protocol (0: off): a penalty for being on a collision course with a visible
  // pedestrian, -ped_ttc * (1 - ttc / ped_ttc_horizon_s) while the least time to collision
  // (envs/social_metrics.h, at both agents' current velocities) is under the horizon. Where
  // the distance term above acts only within 1 m, this one acts on what is coming.
  double ped_ttc = 0.0;
  double ped_ttc_horizon_s = 2.0;
  template <class V>
  void Visit(V& v) {
    v.Field("preset", preset, OneOf{{"rrl", "rl_baseline"}});
    v.Field("goal", goal);
    v.Field("ped_collision", ped_collision);
    v.Field("wall_contact", wall_contact);
    v.Field("waypoint_reached", waypoint_reached);
    v.Field("waypoint_radius_m", waypoint_radius_m, Range{0.0, 10.0});
    v.Field("waypoint_lookahead", waypoint_lookahead, Range{1, 100});
    v.Field("waypoint_distance", waypoint_distance);
    v.Field("orientation_mode", orientation_mode, OneOf{{"difference", "absolute"}});
    v.Field("orientation", orientation);
    v.Field("ped_avoidance", ped_avoidance);
    v.Field("ped_avoidance_radius_m", ped_avoidance_radius_m, Range{0.0, 10.0});
    v.Field("ped_avoidance_from", ped_avoidance_from, OneOf{{"visible", "all"}});
    v.Field("timestep", timestep);
    v.Field("ped_ttc", ped_ttc, Range{0.0, 100.0});
    v.Field("ped_ttc_horizon_s", ped_ttc_horizon_s, Range{0.1, 10.0});
  }
};

// What happened in one step, measured by the env.
struct RewardInputs {
  bool reached_goal = false;
  bool ped_collision = false;
  bool wall_contact = false;
  bool waypoint_reached = false;  // a waypoint among the lookahead was reached (and dropped)
  // Distance and |bearing| to the next waypoint from the previous and the current pose, both
  // measured to the waypoint that is next after this step's bookkeeping.
  double waypoint_dist_prev_m = 0, waypoint_dist_now_m = 0;
  double waypoint_bearing_prev = 0, waypoint_bearing_now = 0;
  // Centre distances of the nearest visible pedestrian and of the nearest one at all.
  double nearest_visible_ped_m = std::numeric_limits<double>::infinity();
  double nearest_ped_m = std::numeric_limits<double>::infinity();
  // The least time to collision with a visible pedestrian (the horizon of social_metrics.h
  // when none is on a collision course).
  double visible_ttc_s = std::numeric_limits<double>::infinity();
};

struct RewardTerms {
  double goal = 0, ped_collision = 0, wall_contact = 0, waypoint_reached = 0;
  double waypoint_distance = 0, orientation = 0, ped_avoidance = 0, timestep = 0, ped_ttc = 0;
  double total = 0;
};

// `ped_collision_radius_m` is the episode's collision distance (0.3 m), the zero of the
// avoidance ramp's normaliser.
RewardTerms ComputeReward(const RewardConfig& config, const RobotConfig& robot,
                          double ped_collision_radius_m, const RewardInputs& in);

}  // namespace socnav
