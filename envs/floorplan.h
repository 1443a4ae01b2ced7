#pragma once
// Procedural indoor floor plans: rooms of varied sizes, corridors, doorways 0.8-1.5 m wide and
// furniture blocks, all free space 4-connected (also after the 0.25 m inflation), bordered by
// walls. Deterministic in the seed. Resolution 0.1 m, origin at the map centre like iGibson.
//
// How: the interior is split recursively (a BSP) into rectangular rooms, the first large splits
// as corridors with walls on both sides; every splitting wall gets one doorway (so the rooms form
// a connected tree), some walls a second one (loops), rooms along corridors often their own.
// Furniture keeps a clearance from walls (or stands flush against them), from other furniture
// and from doorways, so it cannot cut a room; the result is still verified and repaired: while
// the inflated free space is not one 4-connected component, the last furniture placed goes.
#include <cstdint>
#include <string>
#include <vector>

#include "envs/grid.h"

namespace socnav {

struct FloorPlanParams {
  uint64_t seed = 0;
  double size_m = 24.0;  // side of the square plan
  double resolution_m = 0.1;
  double wall_thickness_m = 0.2;
  double door_min_m = 0.8, door_max_m = 1.5;
  // The free space must stay connected after this inflation; keep it below door_min_m / 2 minus
  // a cell, or the narrowest doorways close (the repair only removes furniture).
  double check_inflation_m = 0.25;
  // Clearance furniture keeps from other furniture and from walls it does not stand against;
  // < 0: 2 * check_inflation_m + 0.3 m, which never disconnects a room (0 exercises the repair).
  double furniture_gap_m = -1;
};

// Limits of the `proc:` spec's size.
inline constexpr double kFloorPlanMinSizeM = 8.0;
inline constexpr double kFloorPlanMaxSizeM = 200.0;

// A cell rectangle [x0, x1) x [y0, y1).
struct CellRect {
  int x0 = 0, y0 = 0, x1 = 0, y1 = 0;
  int width() const { return x1 - x0; }
  int height() const { return y1 - y0; }
};

// A doorway: the opening cut through a wall. `along_x` when the wall runs along x (the opening
// spans x, the wall's thickness spans y). width_m = the opening's extent along the wall.
struct Door {
  CellRect cells;
  bool along_x = false;
  double width_m = 0;
};

struct FloorPlan {
  OccupancyGrid grid;
  std::vector<CellRect> rooms;    // free rectangles of the rooms (corridors included)
  std::vector<bool> is_corridor;  // per room
  std::vector<Door> doors;
  std::vector<CellRect> furniture;  // blocks that stayed
  int furniture_removed = 0;        // blocks removed by the connectivity repair
};

// The plan with its rooms, doors and furniture (for tests and pictures).
FloorPlan GenerateFloorPlanDetailed(const FloorPlanParams& params);

OccupancyGrid GenerateFloorPlan(const FloorPlanParams& params);

// Parses "proc:<seed>[:<size_m>]" (seed: decimal digits; size in [8, 200] m, default 24);
// InputError naming the spec otherwise.
FloorPlanParams ParseProcSpec(const std::string& spec);

}  // namespace socnav
