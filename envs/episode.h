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
  CostGrid cost;                       // 1 on inflated-free cells, inf elsewhere
  double inflation_radius_m = 0;
};
PlanningMap BuildPlanningMap(OccupancyGrid grid, double inflation_radius_m);

struct EpisodeSpec {
  double start_x, start_y, start_yaw;
  double goal_x, goal_y;
  double path_length_m;
  std::vector<Waypoint> waypoints;  // every waypoint_spacing_m, the goal last
  int tries;                        // samples drawn before one was accepted
};

// Throws InputError when no episode is found in max_sample_tries (e.g. a map too small for the
// requested path lengths). `planner` is caller-owned so its buffers are reused.
EpisodeSpec SampleEpisode(const PlanningMap& map, const EpisodeConfig& episode,
                          const PlannerConfig& planner_config, uint64_t seed, uint64_t episode_index,
                          AStarPlanner* planner);

}  // namespace socnav
