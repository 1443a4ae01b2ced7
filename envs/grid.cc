#include "envs/grid.h"

#include <algorithm>
#include <cmath>

namespace socnav {

OccupancyGrid::OccupancyGrid(int width, int height, double resolution_m, MapOrigin origin,
                             Cell fill)
    : width_(width),
      height_(height),
      resolution_m_(resolution_m),
      origin_(origin),
      cells_(size_t(width) * height, fill) {}

bool OccupancyGrid::WorldToCell(double x, double y, int* cx, int* cy) const {
  const double fx = std::floor((x - origin_.x) / resolution_m_);
  const double fy = std::floor((y - origin_.y) / resolution_m_);
  if (!(fx >= 0 && fy >= 0 && fx < width_ && fy < height_)) return false;  // also rejects NaN
  *cx = int(fx);
  *cy = int(fy);
  return true;
}

bool OccupancyGrid::IsFreeAt(double x, double y) const {
  int cx, cy;
  return WorldToCell(x, y, &cx, &cy) && at(cx, cy) == Cell::kFree;
}

int OccupancyGrid::Count(Cell c) const { return int(std::count(cells_.begin(), cells_.end(), c)); }

}  // namespace socnav
