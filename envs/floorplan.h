#pragma once
// Procedural indoor floor plans: rooms of varied sizes, corridors, doorways 0.8-1.5 m wide and
// furniture blocks, all free space 4-connected (also after the 0.25 m inflation), bordered by
// walls. Deterministic in the seed. Resolution 0.1 m, origin at the map centre like iGibson.
#include <cstdint>

#include "envs/grid.h"

namespace socnav {

struct FloorPlanParams {
  uint64_t seed = 0;
  double size_m = 24.0;        // side of the square plan
  double resolution_m = 0.1;
  double wall_thickness_m = 0.2;
  double door_min_m = 0.8, door_max_m = 1.5;
};

OccupancyGrid GenerateFloorPlan(const FloorPlanParams& params);

}  // namespace socnav
