#pragma once
// A* on a grid with a per-cell cost. Buffers live in the planner and are reused between calls:
// once warm, a plan allocates nothing. No-path is a value (found == false), never an exception.
#include <cstdint>
#include <vector>

#include "envs/grid.h"

namespace socnav {

// Per-cell traversal cost multiplier: the cost of a move is its length (1 or sqrt 2, in cells)
// times the mean of the two cells' costs. kBlocked (infinity) or any cost < 1... is not allowed:
// costs are >= 1 so the octile heuristic stays admissible.
struct CostGrid {
  int width = 0, height = 0;
  std::vector<float> cost;  // >= 1, or +inf for blocked
  static CostGrid FromMask(int width, int height, const std::vector<uint8_t>& free_mask);
  bool Passable(int cx, int cy) const;
};

enum class Connectivity { kFour, kEight };

struct GridPath {
  bool found = false;
  double cost = 0;                 // accumulated cost in cells (== length when all costs are 1)
  double length_cells = 0;         // geometric length along the cell path
  std::vector<int32_t> cells;      // cell indices, start first, goal last
  int64_t expansions = 0;
};

class AStarPlanner {
 public:
  explicit AStarPlanner(Connectivity connectivity = Connectivity::kEight)
      : connectivity_(connectivity) {}
  // Plans from cell `start` to cell `goal` (indices). `out` is overwritten; its buffers reused.
  void Plan(const CostGrid& grid, int32_t start, int32_t goal, GridPath* out);
  Connectivity connectivity() const { return connectivity_; }

 private:
  Connectivity connectivity_;
  // Reused search state; a generation counter avoids clearing between calls.
  std::vector<float> g_;
  std::vector<int32_t> parent_;
  std::vector<uint32_t> seen_gen_;
  std::vector<uint8_t> closed_;  // set when seen_gen_ matches and expanded
  struct HeapEntry { float f; int32_t cell; };
  std::vector<HeapEntry> heap_;
  uint32_t generation_ = 0;
};

// Waypoints every `spacing_m` of arc length along a cell path (world coordinates of cell
// centres), excluding the start, the last waypoint always exactly `goal`.
struct Waypoint { double x, y; };
std::vector<Waypoint> PathWaypoints(const OccupancyGrid& grid, const GridPath& path,
                                    double spacing_m, Waypoint goal);

}  // namespace socnav
