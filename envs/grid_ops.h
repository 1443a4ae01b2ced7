#pragma once
// Whole-grid operations: inflation, Euclidean distance transform, connected components.
// All are O(cells) or close; computed once per map, never in the step.
#include <cstdint>
#include <vector>

#include "envs/grid.h"

namespace socnav {

// Exact Euclidean distance (in cells) from each cell centre to the nearest cell centre for which
// `is_source` is true (Felzenszwalb-Huttenlocher, separable, O(cells)). Infinity when no source.
std::vector<float> DistanceTransformCells(int width, int height,
                                          const std::vector<uint8_t>& is_source);

// The same, squared and in double: exact integers, for threshold tests without a sqrt.
std::vector<double> SquaredDistanceTransformCells(int width, int height,
                                                  const std::vector<uint8_t>& is_source);

// 1 where some source cell centre lies within squared distance `limit_sq` (in cells) of the cell's
// centre: SquaredDistanceTransformCells(...) <= limit_sq, found by a window of the limit's width
// over the column distances, cheaper than the whole transform for the small radii of inflation.
std::vector<uint8_t> NearSource(int width, int height, const std::vector<uint8_t>& is_source,
                                double limit_sq);

// (radius_m / resolution_m)^2 with a small epsilon, so that 0.25 m at 0.1 m keeps the 21-cell
// disc (0.25 / 0.1 is 2.4999999999999996 in floating point). Compare squared distances <= it.
double InflationRadiusSquaredCells(double radius_m, double resolution_m);

// Distance in metres from each cell to the nearest occupied or unknown cell.
std::vector<float> ObstacleDistanceM(const OccupancyGrid& grid);

// A free-cell mask after inflation: a cell stays free when it is free and no occupied or unknown
// cell centre lies within `radius_m` of its centre (distance <= radius). Outside the grid counts
// as free, as in the benchmark's table. radius 0 gives the plain free mask.
std::vector<uint8_t> InflatedFreeMask(const OccupancyGrid& grid, double radius_m);

// Connected components of the cells where mask != 0. labels[i] = component id (0..n-1) or -1.
struct Components {
  std::vector<int32_t> labels;
  std::vector<int32_t> sizes;  // cells per component
  int count() const { return int(sizes.size()); }
  int largest() const;  // id of the largest component, -1 when none
  int largest_size() const;
};
Components ConnectedComponents(int width, int height, const std::vector<uint8_t>& mask,
                               bool eight_connected = false);

// Cells reachable from (cx, cy) over mask != 0 (4-connected): a 0/1 mask.
std::vector<uint8_t> Reachable(int width, int height, const std::vector<uint8_t>& mask, int cx,
                               int cy);

}  // namespace socnav
