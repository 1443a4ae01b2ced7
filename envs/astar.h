#pragma once
// A* on a grid with a per-cell cost. Buffers live in the planner and are reused between calls:
// once warm (after a first plan on a grid of that size), a plan allocates nothing. No-path is a
// value (found == false), never an exception.
//
// Moves: 8-connected (octile heuristic) by default, 4-connected (Manhattan heuristic) as an
// option. A move costs its length (1 or sqrt 2, in cells) times the mean of the two cells' costs.
// Corner rule: a diagonal move is forbidden when BOTH orthogonal cells beside it are blocked (the
// path never squeezes between two blocked cells touching at a corner); one blocked side is allowed,
// since the planning map is already inflated.
#include <cstdint>
#include <string>
#include <vector>

#include "envs/grid.h"

namespace socnav {

// Per-cell traversal cost multiplier, row-major like OccupancyGrid (index = cy * width + cx).
// Costs are >= 1 so the heuristics (distance times the minimum cost 1) stay admissible and
// consistent; +inf (kBlocked) marks a cell that cannot be entered.
struct CostGrid {
  static constexpr float kBlocked = __builtin_inff();
  int width = 0, height = 0;
  std::vector<float> cost;  // >= 1, or kBlocked
  // Cost 1 where free_mask != 0, kBlocked elsewhere.
  static CostGrid FromMask(int width, int height, const std::vector<uint8_t>& free_mask);
  bool Passable(int cx, int cy) const {
    return cx >= 0 && cy >= 0 && cx < width && cy < height && cost[cy * width + cx] < kBlocked;
  }
  bool Passable(int32_t index) const {
    return index >= 0 && index < width * height && cost[index] < kBlocked;
  }
};

enum class Connectivity { kFour, kEight };
// "4" or "8" (PlannerConfig::connectivity); anything else is kEight.
Connectivity ParseConnectivity(const std::string& text);

struct GridPath {
  bool found = false;
  double cost = 0;             // accumulated cost in cells (== length when all costs are 1)
  double length_cells = 0;     // geometric length along the cell path
  std::vector<int32_t> cells;  // cell indices, start first, goal last
  int64_t expansions = 0;      // cells taken off the open list
};

class AStarPlanner {
 public:
  explicit AStarPlanner(Connectivity connectivity = Connectivity::kEight)
      : connectivity_(connectivity) {}
  // Plans from cell `start` to cell `goal` (indices into `grid`). `out` is overwritten and its
  // buffers reused. A start or goal outside the grid or blocked gives found == false.
  void Plan(const CostGrid& grid, int32_t start, int32_t goal, GridPath* out);
  Connectivity connectivity() const { return connectivity_; }

  // For tests: the search buffers' addresses, unchanged across warm plans.
  const void* buffer_identity() const { return nodes_.data(); }
  const void* heap_identity() const { return heap_.data(); }

 private:
  // Grows the buffers for a grid of `cells` cells (only allocation point).
  void Reserve(int32_t cells);

  Connectivity connectivity_;
  // Per-cell search state, valid only when gen == generation_ (no clearing between calls).
  struct Node {
    float g;
    int32_t parent;
    uint32_t gen;
    int32_t heap_pos;  // index in heap_, or -1 once closed
  };
  std::vector<Node> nodes_;
  // Indexed binary min-heap on (f, h): decrease-key keeps it at most one entry per cell.
  struct HeapEntry {
    float f, h;
    int32_t cell;
  };
  std::vector<HeapEntry> heap_;
  int32_t heap_size_ = 0;
  uint32_t generation_ = 0;
};

// Waypoints every `spacing_m` of arc length along a cell path (the polyline through the cells'
// centres, its last vertex replaced by `goal`), excluding the start; the last waypoint is always
// exactly `goal`, never preceded by a copy of it. Empty when the path was not found.
struct Waypoint {
  double x, y;
};
std::vector<Waypoint> PathWaypoints(const OccupancyGrid& grid, const GridPath& path,
                                    double spacing_m, Waypoint goal);
// Same, into a caller-owned vector (cleared first; its capacity is reused).
void PathWaypoints(const OccupancyGrid& grid, const GridPath& path, double spacing_m, Waypoint goal,
                   std::vector<Waypoint>* out);

}  // namespace socnav
