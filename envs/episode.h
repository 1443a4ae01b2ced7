#pragma once
// Episode sampling: start and goal uniform on inflated-free cells of one connected component,
// geodesic path length in [min_path_m, max_path_m], heading uniform in [-pi, pi).
// Deterministic in (seed, episode index).
#include <cstdint>
#include <optional>
#include <vector>

#include "envs/astar.h"
#include "envs/config.h"
#include "envs/grid.h"
#include "envs/grid_ops.h"

namespace socnav {

// Per-map data computed once and shared read-only by every env on that map.
struct PlanningMap {
  OccupancyGrid grid;
  std::vector<uint8_t> inflated_free;  // 1 where start/goal/waypoints may lie
  std::vector<int32_t> free_cells;     // indices of inflated-free cells (row-major order)
  Components components;               // over inflated_free, 4-connected
  // The cells of component c are component_cells[component_offsets[c] .. component_offsets[c+1]),
  // row-major; lets the sampler draw a goal uniformly within the start's component in O(1).
  std::vector<int32_t> component_offsets;
  std::vector<int32_t> component_cells;
  CostGrid cost;  // 1 on inflated-free cells, inf elsewhere
  double inflation_radius_m = 0;
  // An env slot's own layout (an unlimited scene's), replaced at the next reset: a global
  // planner keeps no buffers for it (engine/replanner.h holds it alive while it plans).
  bool per_episode = false;
};
PlanningMap BuildPlanningMap(OccupancyGrid grid, double inflation_radius_m);

struct EpisodeSpec {
  double start_x, start_y, start_yaw;  // start cell centre, heading in [-pi, pi)
  double goal_x, goal_y;               // goal cell centre
  double path_length_m;                // geodesic (A*) length between the two centres
  std::vector<Waypoint> waypoints;     // every waypoint_spacing_m, the goal last
  int32_t start_cell, goal_cell;       // indices into the map's grid
  int tries;                           // samples drawn before one was accepted
};

// Random stream purposes under (seed, episode index); other users of the same key pick others.
inline constexpr uint64_t kEpisodeSampleStream = 0x5a3d;

// Draws the start uniformly over inflated-free cells, then the goal uniformly over the start's
// 4-connected component, and accepts the pair when the A* path (with `planner`'s connectivity)
// is within [episode.min_path_m, episode.max_path_m]; pairs whose straight-line or octile
// distance already exceeds the maximum are rejected before planning.
// Throws InputError naming the map when no episode is found in episode.max_sample_tries (e.g. a
// map too small for the requested lengths), ConfigError when min_path_m > max_path_m.
// `planner` is caller-owned so its buffers are reused.
EpisodeSpec SampleEpisode(const PlanningMap& map, const EpisodeConfig& episode,
                          const PlannerConfig& planner_config, uint64_t seed,
                          uint64_t episode_index, AStarPlanner* planner);

}  // namespace socnav
