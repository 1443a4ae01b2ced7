#pragma once
// The world's configuration: plain structs with the protocol's values as defaults
// (../shared/docs/protocol.md). Every field is listed once in Visit (see core/config.h).
#include <string>

#include "core/config.h"

namespace socnav {

struct MapsConfig {
  std::string dir;  // iGibson maps folder; "" = $SOCNAV_MAPS or ../shared/maps/igibson
  double inflation_radius_m = 0.25;  // for planning and sampling
  template <class V>
  void Visit(V& v) {
    v.Field("dir", dir);
    v.Field("inflation_radius_m", inflation_radius_m, Range{0.0, 5.0});
  }
};

struct PlannerConfig {
  std::string connectivity = "8";  // "8": octile heuristic; "4": Manhattan moves
  double waypoint_spacing_m = 0.5;
  template <class V>
  void Visit(V& v) {
    v.Field("connectivity", connectivity, OneOf{{"4", "8"}});
    v.Field("waypoint_spacing_m", waypoint_spacing_m, Range{0.05, 10.0});
  }
};

struct EpisodeConfig {
  double min_path_m = 5.0;  // geodesic start-goal distance, sampled uniformly in range
  double max_path_m = 15.0;
  int max_steps = 500;
  double goal_radius_m = 0.3;       // success: the robot within this of the true goal
  double collision_radius_m = 0.3;  // failure: a pedestrian centre closer than this
  double psv_radius_m = 0.5;        // personal-space violation: a pedestrian within this
  int max_sample_tries = 10000;
  template <class V>
  void Visit(V& v) {
    v.Field("min_path_m", min_path_m, Range{0.0, 1000.0});
    v.Field("max_path_m", max_path_m, Range{0.0, 1000.0});
    v.Field("max_steps", max_steps, Range{1, 1e7});
    v.Field("goal_radius_m", goal_radius_m, Range{0.0, 10.0});
    v.Field("collision_radius_m", collision_radius_m, Range{0.0, 10.0});
    v.Field("psv_radius_m", psv_radius_m, Range{0.0, 10.0});
    v.Field("max_sample_tries", max_sample_tries, Range{1, 1e9});
  }
};

struct RobotConfig {
  double max_speed_mps = 0.5;                // v = max_speed * a0, a0 in [-1, 1]
  double max_turn_rps = 1.5707963267948966;  // omega = max_turn * a1
  double dt_s = 0.1;
  int stuck_contacts = 5;  // consecutive blocked moves before a random action
  template <class V>
  void Visit(V& v) {
    v.Field("max_speed_mps", max_speed_mps, Range{0.0, 10.0});
    v.Field("max_turn_rps", max_turn_rps, Range{0.0, 100.0});
    v.Field("dt_s", dt_s, Range{1e-4, 10.0});
    v.Field("stuck_contacts", stuck_contacts, Range{1, 1e6});
  }
};

// Everything a run reads. Later layers add sections here as they land.
struct SocnavConfig {
  MapsConfig maps;
  PlannerConfig planner;
  EpisodeConfig episode;
  RobotConfig robot;
  template <class V>
  void Visit(V& v) {
    v.Field("maps", maps);
    v.Field("planner", planner);
    v.Field("episode", episode);
    v.Field("robot", robot);
  }
};

}  // namespace socnav
