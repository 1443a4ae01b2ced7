#include "envs/episode.h"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"

namespace socnav {

PlanningMap BuildPlanningMap(OccupancyGrid grid, double inflation_radius_m) {
  PlanningMap map;
  map.inflation_radius_m = inflation_radius_m;
  const int w = grid.width(), h = grid.height();
  map.inflated_free = InflatedFreeMask(grid, inflation_radius_m);
  for (int32_t i = 0; i < int32_t(map.inflated_free.size()); ++i)
    if (map.inflated_free[size_t(i)]) map.free_cells.push_back(i);
  map.components = ConnectedComponents(w, h, map.inflated_free, /*eight_connected=*/false);

  // Bucket the free cells by component (counting sort keeps them row-major inside a bucket).
  const int count = map.components.count();
  map.component_offsets.assign(size_t(count) + 1, 0);
  for (int32_t c : map.free_cells) ++map.component_offsets[size_t(map.components.labels[c]) + 1];
  for (int c = 0; c < count; ++c) map.component_offsets[c + 1] += map.component_offsets[c];
  map.component_cells.resize(map.free_cells.size());
  std::vector<int32_t> fill(map.component_offsets.begin(), map.component_offsets.end() - 1);
  for (int32_t c : map.free_cells)
    map.component_cells[size_t(fill[map.components.labels[c]]++)] = c;

  map.cost = CostGrid::FromMask(w, h, map.inflated_free);
  map.grid = std::move(grid);
  return map;
}

EpisodeSpec SampleEpisode(const PlanningMap& map, const EpisodeConfig& episode,
                          const PlannerConfig& planner_config, uint64_t seed,
                          uint64_t episode_index, AStarPlanner* planner) {
  const OccupancyGrid& grid = map.grid;
  if (episode.min_path_m > episode.max_path_m) {
    std::ostringstream msg;
    msg << "episode.min_path_m (" << episode.min_path_m << ") is greater than episode.max_path_m ("
        << episode.max_path_m << ")";
    throw ConfigError(msg.str());
  }
  if (map.free_cells.empty()) {
    std::ostringstream msg;
    msg << "no free cell after a " << map.inflation_radius_m
        << " m inflation: cannot sample an episode";
    throw InputError(grid.name, msg.str());
  }
  const int w = grid.width();
  const double res = grid.resolution();
  const double max_cells = episode.max_path_m / res;
  const bool eight = planner->connectivity() == Connectivity::kEight;
  Rng rng(seed, episode_index, kEpisodeSampleStream);
  GridPath path;
  for (int tries = 1; tries <= episode.max_sample_tries; ++tries) {
    const int32_t start = map.free_cells[rng.Below(map.free_cells.size())];
    const int32_t label = map.components.labels[size_t(start)];
    const int32_t first = map.component_offsets[size_t(label)];
    const int32_t size = map.component_offsets[size_t(label) + 1] - first;
    const int32_t goal = map.component_cells[size_t(first) + rng.Below(uint64_t(size))];
    if (goal == start && episode.min_path_m > 0) continue;

    // Cheap rejections: the geodesic is at least the octile (or Manhattan) distance, which is at
    // least the straight line.
    const int dx = std::abs(goal % w - start % w), dy = std::abs(goal / w - start / w);
    const double lo = std::min(dx, dy), hi = std::max(dx, dy);
    const double lower_bound_cells = eight ? hi + (std::sqrt(2.0) - 1.0) * lo : double(dx + dy);
    if (lower_bound_cells > max_cells + 1e-9) continue;

    planner->Plan(map.cost, start, goal, &path);
    if (!path.found) continue;  // cannot happen within one component; kept for safety
    const double length_m = path.length_cells * res;
    if (length_m < episode.min_path_m || length_m > episode.max_path_m) continue;

    EpisodeSpec spec;
    spec.start_cell = start;
    spec.goal_cell = goal;
    spec.start_x = grid.CellCenterX(start % w);
    spec.start_y = grid.CellCenterY(start / w);
    spec.start_yaw = rng.Uniform(-M_PI, M_PI);
    spec.goal_x = grid.CellCenterX(goal % w);
    spec.goal_y = grid.CellCenterY(goal / w);
    spec.path_length_m = length_m;
    PathWaypoints(grid, path, planner_config.waypoint_spacing_m, Waypoint{spec.goal_x, spec.goal_y},
                  &spec.waypoints);
    spec.tries = tries;
    return spec;
  }
  std::ostringstream msg;
  msg << "no episode with a geodesic path of " << episode.min_path_m << "-" << episode.max_path_m
      << " m found in " << episode.max_sample_tries << " tries (" << map.free_cells.size()
      << " inflated-free cells, largest component " << map.components.largest_size() << ")";
  throw InputError(grid.name, msg.str());
}

}  // namespace socnav
