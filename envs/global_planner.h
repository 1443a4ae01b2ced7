#pragma once
// Global planners on a snapshot (protocol.md, "Global planners"): pure and synchronous, so the
// asynchronous replanner (engine/replanner.h), the benchmark and the renderer share them.
//
//   GlobalPlanner planner(GlobalPlannerKind::kPpp, params, world_config);  // one per thread
//   GlobalPlanRequest req;  fill map, robot pose, goal, visible pedestrians, remaining steps
//   GlobalPlanResult result;
//   planner.Plan(req, &result);  // result.found ? result.waypoints : keep the old ones
//
// The costmap (CostGrid: cost >= 1 per cell, kBlocked where a cell cannot be entered) starts
// from the map's inflated static costs and adds, per visible pedestrian:
//  * A*:  a lethal disc of radius lethal_radius_m at the pedestrian (a static obstacle).
//  * PPP: the lethal disc, plus a 2D Gaussian g rotated to the pedestrian's heading (from its
//         velocity), sigma_along = ppp.sigma_along_m * w and sigma_lateral = ppp.sigma_lateral_m
//         * w, centred ppp.shift_m ahead along the heading; w = 1 within ppp.weight_near_m of the
//         robot, falling linearly to ppp.weight_far at ppp.weight_far_m and beyond (closer
//         pedestrians inflate more). A pedestrian slower than ppp.standing_speed_mps has no
//         heading in the snapshot: its Gaussian is isotropic, sigma = ppp.standing_sigma_m * w,
//         centred on it (no shift). The Gaussians of all pedestrians add up, and a cell's cost
//         is 1 + ppp.cost_scale * max(0, g - ppp.cost_threshold). With the defaults (14, 0.5)
//         an axis move between two cells inside the g >= 0.5 region costs exactly the paper
//         code's edge weight 1 + 7 (g_a + g_b - 1); our A* multiplies a diagonal move by sqrt 2
//         where the code overwrote it, and the threshold keeps the far tails free as the code
//         did. The cost is monotone in g, so A* trades detour length against exposure.
// Gaussians are evaluated only inside their ppp.window_sigmas-sigma ellipse, on a per-planner
// cost buffer per map that is restored window by window after each plan (no full-map clear).
//
// Start: when the robot's cell is blocked (inside a pedestrian's lethal disc or the inflated
// wall band) the search starts from the nearest passable cell within start_escape_radius_m
// (nearest by centre distance, ties in row-major order); none there is a fallback.
// Goal: always the true goal (the episode's goal is the last waypoint). A pedestrian disc that
// covers the goal cell makes the plan fail (no path), as in the paper's code.
// Fallbacks (found == false, the caller keeps its old waypoints): no path, or the path is too
// long to drive in the remaining steps at full speed: length * (1 + length_slack) >=
// remaining_steps * max_speed * dt (the length is the grid path's, in metres).
#include <array>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "envs/astar.h"
#include "envs/config.h"
#include "envs/episode.h"

namespace socnav {

// The proactive planner's Gaussian costs (all lengths in metres).
struct PppConfig {
  double sigma_along_m = 1.0;    // times w, along the pedestrian's heading
  double sigma_lateral_m = 0.7;  // times w, across it
  double shift_m = 0.2;          // Gaussian centre ahead of the pedestrian along its heading
  double weight_near_m = 1.0;    // w = 1 up to this robot-pedestrian distance ...
  double weight_far_m = 2.5;     // ... falling linearly to weight_far at this one and beyond
  double weight_far = 0.5;
  double standing_speed_mps = 0.05;  // slower: no heading, an isotropic Gaussian
  double standing_sigma_m = 0.7;     // its sigma, times w
  double cost_scale = 14.0;          // cell cost 1 + cost_scale * max(0, g - cost_threshold)
  double cost_threshold = 0.5;
  double window_sigmas = 3.0;  // a Gaussian is written inside this many sigmas (an ellipse)
  template <class V>
  void Visit(V& v) {
    v.Field("sigma_along_m", sigma_along_m, Range{1e-3, 100.0});
    v.Field("sigma_lateral_m", sigma_lateral_m, Range{1e-3, 100.0});
    v.Field("shift_m", shift_m, Range{-10.0, 10.0});
    v.Field("weight_near_m", weight_near_m, Range{0.0, 100.0});
    v.Field("weight_far_m", weight_far_m, Range{0.0, 100.0});
    v.Field("weight_far", weight_far, Range{1e-3, 10.0});
    v.Field("standing_speed_mps", standing_speed_mps, Range{0.0, 10.0});
    v.Field("standing_sigma_m", standing_sigma_m, Range{1e-3, 100.0});
    v.Field("cost_scale", cost_scale, Range{0.0, 1e6});
    v.Field("cost_threshold", cost_threshold, Range{0.0, 100.0});
    v.Field("window_sigmas", window_sigmas, Range{0.5, 10.0});
  }
};

// Everything the planners read besides the world config (`global.*` keys; see replanner.h).
struct GlobalPlanParams {
  double lethal_radius_m = 0.4;        // A* and PPP: a disc at each visible pedestrian
  double trigger_distance_m = 0.5;     // replan when a visible pedestrian is this close ...
  int trigger_waypoints = 5;           // ... to any of the next this-many waypoints
  double length_slack = 0.03;          // the path must fit the remaining steps with this margin
  double start_escape_radius_m = 1.0;  // a blocked robot cell: nearest passable cell within this
  PppConfig ppp;
  template <class V>
  void Visit(V& v) {
    v.Field("lethal_radius_m", lethal_radius_m, Range{0.0, 10.0});
    v.Field("trigger_distance_m", trigger_distance_m, Range{0.0, 100.0});
    v.Field("trigger_waypoints", trigger_waypoints, Range{1, 1000});
    v.Field("length_slack", length_slack, Range{0.0, 10.0});
    v.Field("start_escape_radius_m", start_escape_radius_m, Range{0.0, 100.0});
    v.Field("ppp", ppp);
  }
};

// The `global` section of the world config: what the robot knows of the map (read by the
// BatchEnv), the replanner's own keys (engine/replanner.h), then the planners' (lethal_radius_m,
// trigger_distance_m, trigger_waypoints, length_slack, start_escape_radius_m and the ppp.*
// sub-section), all at the same level.
struct GlobalPlannerConfig : GlobalPlanParams {
  std::string planner = "none";    // none | astar | ppp
  std::string mode = "train";      // train | eval: set by the command, not configured
  int latency_steps = 2;           // eval mode: steps between a request and its plan's use
  int threads = 1;                 // planner worker threads
  int queue_capacity = 256;        // bounded request queue; full: train refuses, eval waits
  int fallback_backoff_steps = 5;  // after a fallback, no new request for this many steps
                                   // (0: retry every step while triggered, as the paper's code)
  // full: the planners see the true map from the first step (the protocol). observed: each env
  // keeps a belief of the map from its own rays (envs/map_belief.h), the first waypoints and
  // every replan are planned on it, and a path crossing a newly seen wall triggers a replan.
  std::string map_knowledge = "full";
  // Observed: an unknown cell costs 1 + this (seen free: 1): a mild preference for what has
  // been seen that keeps A*'s distance heuristic close, so a plan expands few cells.
  double unknown_cost = 0.25;
  // Observed: what the robot knows before its first ray. none: nothing. blurred: the map at a
  // coarse resolution, as an old floor plan gives it: each unseen cell costs prior_cost more
  // times the share of non-free cells in its prior_block_m square, so plans keep off where walls
  // probably are, but a door narrower than a block stays passable.
  std::string observed_prior = "none";
  double prior_block_m = 0.5;
  double prior_cost = 20.0;
  bool observed() const { return map_knowledge == "observed"; }
  template <class V>
  void Visit(V& v) {
    v.Field("planner", planner, OneOf{{"none", "astar", "ppp"}});
    v.Refused("mode",
              "is set by the command (train: train, or eval with train.synchronous; "
              "eval: eval); remove it");
    v.Field("latency_steps", latency_steps, Range{0, 10000});
    v.Field("threads", threads, Range{1, 256});
    v.Field("queue_capacity", queue_capacity, Range{1, 1 << 20});
    v.Field("fallback_backoff_steps", fallback_backoff_steps, Range{0, 1000000});
    v.Field("map_knowledge", map_knowledge, OneOf{{"full", "observed"}});
    v.Field("unknown_cost", unknown_cost, Range{0.0, 1e6});
    v.Field("observed_prior", observed_prior, OneOf{{"none", "blurred"}});
    v.Field("prior_block_m", prior_block_m, Range{0.01, 100.0});
    v.Field("prior_cost", prior_cost, Range{0.0, 1e6});
    GlobalPlanParams::Visit(v);
  }
};

enum class GlobalPlannerKind { kNone, kAStar, kPpp };
// "none", "astar" or "ppp"; ConfigError otherwise.
GlobalPlannerKind ParseGlobalPlannerKind(const std::string& name);
const char* GlobalPlannerName(GlobalPlannerKind kind);

// One pedestrian as the robot saw it.
struct PedSnapshot {
  float x, y, vx, vy;
};

// Fixed capacity so a request is a plain value (no allocation when queued or copied).
inline constexpr int kMaxPlanPeds = 64;

struct GlobalPlanRequest {
  const PlanningMap* map = nullptr;
  double robot_x = 0, robot_y = 0, robot_yaw = 0;
  Waypoint goal{0, 0};
  int remaining_steps = 0;  // steps left in the episode
  uint64_t version = 0;     // opaque to the planner; copied into the result
  // The static costs to plan on, the map's size (global.map_knowledge observed: the env's
  // belief, snapshot at the request); null: the map's own (map->cost).
  const CostGrid* base_cost = nullptr;
  int num_peds = 0;  // visible pedestrians, peds[0 .. num_peds)
  std::array<PedSnapshot, kMaxPlanPeds> peds;
  // Appends a pedestrian; false (ignored) when full.
  bool AddPed(float x, float y, float vx, float vy) {
    if (num_peds >= kMaxPlanPeds) return false;
    peds[size_t(num_peds++)] = PedSnapshot{x, y, vx, vy};
    return true;
  }
};

enum class PlanFallback : uint8_t {
  kNone = 0,      // found: use the waypoints
  kNoPath,        // no path to the goal (or the goal cell is blocked)
  kStartBlocked,  // no passable cell within start_escape_radius_m of the robot
  kTooLong,       // the path cannot be driven in the remaining steps
  kNoPlanner,     // the "none" planner
};
const char* PlanFallbackName(PlanFallback f);

struct GlobalPlanResult {
  bool found = false;
  PlanFallback fallback = PlanFallback::kNone;
  std::vector<Waypoint> waypoints;  // every waypoint_spacing_m, the true goal last
  double path_length_m = 0;
  int64_t expansions = 0;
  double ms = 0;         // wall time of Plan (costmap, search, waypoints)
  uint64_t version = 0;  // the request's
};

// w(d): 1 within weight_near_m of the robot, linear to weight_far at weight_far_m and beyond.
double PppWeight(const PppConfig& c, double robot_ped_dist_m);

// The Gaussian of one pedestrian at world point (x, y), for a robot at distance d from it.
double PppGaussian(const PppConfig& c, const PedSnapshot& ped, double robot_ped_dist_m, double x,
                   double y);

// True when any pedestrian lies within trigger_distance_m of one of the first
// trigger_waypoints waypoints.
bool ReplanTriggered(const GlobalPlanParams& p, const Waypoint* waypoints, int num_waypoints,
                     const PedSnapshot* peds, int num_peds);

class GlobalPlanner {
 public:
  // World values used: planner.connectivity and waypoint_spacing_m, robot.max_speed_mps, dt_s.
  // ConfigError for inconsistent parameters (weight_far_m < weight_near_m).
  GlobalPlanner(GlobalPlannerKind kind, const GlobalPlanParams& params, const SocnavConfig& world);

  // Plans for `req` into `out` (buffers reused: no allocation once warm on that map; a
  // per_episode map is copied into one shared buffer).
  void Plan(const GlobalPlanRequest& req, GlobalPlanResult* out);

  // The costmap Plan searches, left applied for inspection (tests, rendering) until
  // RestoreCostmap() or the next Plan. Valid while req.map lives.
  const CostGrid& BuildCostmap(const GlobalPlanRequest& req);
  void RestoreCostmap();

  // Allocates and touches every buffer a plan on `map` needs (its cost copy, the Gaussian and
  // search buffers), so the first real plan does not page-fault inside a running loop.
  void Warm(const PlanningMap& map);

  GlobalPlannerKind kind() const { return kind_; }
  const GlobalPlanParams& params() const { return params_; }

 private:
  struct MapBuffers {
    const PlanningMap* map = nullptr;
    CostGrid cost;                // the base costs plus the current pedestrians' (restored after)
    bool holds_map_costs = true;  // false after a plan on a request's base_cost
  };
  struct Window {
    int x0, y0, x1, y1;  // inclusive cell bounds
  };
  MapBuffers& BuffersFor(const PlanningMap* map);
  int32_t EscapeCell(const CostGrid& cost, const OccupancyGrid& grid, double x, double y) const;

  GlobalPlannerKind kind_;
  GlobalPlanParams params_;
  double spacing_m_, max_speed_mps_, dt_s_;
  AStarPlanner astar_;
  std::vector<std::unique_ptr<MapBuffers>> buffers_;  // one per map seen, kept warm
  MapBuffers episode_buffers_;                        // for every per_episode map
  std::vector<float> g_;  // accumulated Gaussians (largest map seen), 0 outside the windows
  MapBuffers* applied_ = nullptr;  // the buffers whose windows are written
  std::array<Window, kMaxPlanPeds> windows_;
  int num_windows_ = 0;
  GridPath path_;
};

}  // namespace socnav
