#include "envs/map_belief.h"

#include <algorithm>
#include <cmath>

#include "envs/grid_ops.h"

namespace socnav {

void MapBelief::Reset(const PlanningMap& map, double unknown_cost) {
  Reset(map.grid, map.inflation_radius_m, unknown_cost);
}

void MapBelief::Reset(const OccupancyGrid& grid, double inflation_radius_m, double unknown_cost) {
  width_ = grid.width();
  height_ = grid.height();
  unknown_cost_ = float(1.0 + unknown_cost);
  seen_.assign(size_t(grid.size()), kBeliefUnknown);
  bits_.assign(size_t(grid.size()), 0);
  prior_.clear();
  newly_blocked_ = 0;
  // The inflation disc of the planning map (InflatedFreeMask's: centres within the radius).
  const double r2 = InflationRadiusSquaredCells(inflation_radius_m, grid.resolution());
  const int reach = int(std::floor(std::sqrt(r2)));
  disc_dx_.clear();
  disc_dy_.clear();
  for (int dy = -reach; dy <= reach; ++dy)
    for (int dx = -reach; dx <= reach; ++dx)
      if (double(dx * dx + dy * dy) <= r2) disc_dx_.push_back(dx), disc_dy_.push_back(dy);
}

void MapBelief::SetBlurredPrior(const OccupancyGrid& grid, double block_m, double cost) {
  const int b = std::max(1, int(std::lround(block_m / grid.resolution())));
  prior_.resize(size_t(grid.size()));  // every cell is written below
  for (int by = 0; by < height_; by += b)
    for (int bx = 0; bx < width_; bx += b) {
      const int x1 = std::min(bx + b, width_), y1 = std::min(by + b, height_);
      int walls = 0;
      for (int y = by; y < y1; ++y)
        for (int x = bx; x < x1; ++x) walls += grid.at(x, y) != Cell::kFree;
      const float c = unknown_cost_ + float(cost * walls / double((x1 - bx) * (y1 - by)));
      for (int y = by; y < y1; ++y)
        for (int x = bx; x < x1; ++x) prior_[size_t(y) * width_ + x] = c;
    }
}

void MapBelief::MarkStop(int32_t index, uint8_t bit) {
  uint8_t& bits = bits_[size_t(index)];
  if (bits & bit) return;
  bits |= bit;
  const int cx = index % width_, cy = index / width_;
  for (size_t k = 0; k < disc_dx_.size(); ++k) {
    const int nx = cx + disc_dx_[k], ny = cy + disc_dy_[k];
    if (nx < 0 || ny < 0 || nx >= width_ || ny >= height_) continue;
    uint8_t& b = bits_[size_t(ny) * width_ + nx];
    if (b & kBeliefBlocked) continue;
    b |= kBeliefBlocked;
    ++newly_blocked_;
  }
}

void MapBelief::Observe(const OccupancyGrid& grid, const RayStop* rays, int num_rays) {
  newly_blocked_ = 0;
  for (int r = 0; r < num_rays; ++r) {
    const int32_t cell = rays[r].world_cell;
    if (rays[r].kind != RayStopKind::kWorld || cell < 0) continue;
    MarkStop(cell, grid.at(cell) == Cell::kUnknown ? kBeliefOpaque : kBeliefOccupied);
  }
}

void MapBelief::FillCost(CostGrid* out) const {
  out->width = width_;
  out->height = height_;
  out->cost.resize(bits_.size());
  float* cost = out->cost.data();
  const float* prior = prior_.empty() ? nullptr : prior_.data();
  for (size_t i = 0; i < bits_.size(); ++i)
    cost[i] = (bits_[i] & kBeliefBlocked) ? CostGrid::kBlocked
              : seen_[i]                  ? 1.0f
              : prior                     ? prior[i]
                                          : unknown_cost_;
}

int64_t MapBelief::KnownCells() const {
  int64_t n = 0;
  for (size_t i = 0; i < bits_.size(); ++i) n += seen_[i] || (bits_[i] & kBeliefOccupied);
  return n;
}

bool PathBlocked(const MapBelief& belief, const OccupancyGrid& grid, double x, double y,
                 const Waypoint* waypoints, int count) {
  const double res = grid.resolution(), step = 0.25 * res;
  auto cell_of = [&](double px, double py) {
    int cx, cy;
    return grid.WorldToCell(px, py, &cx, &cy) ? grid.Index(cx, cy) : -1;
  };
  double px = x, py = y;
  for (int k = 0; k < count; ++k) {
    const double wx = waypoints[k].x, wy = waypoints[k].y;
    const int wc = cell_of(wx, wy);
    if (wc >= 0 && belief.blocked(wc)) return true;
    const double len = std::hypot(wx - px, wy - py);
    const int n = int(std::ceil(len / step));
    for (int i = 1; i < n; ++i) {
      const double t = double(i) / n;
      const int sc = cell_of(px + t * (wx - px), py + t * (wy - py));
      if (sc >= 0 && belief.stopped_ray(sc)) return true;
    }
    px = wx, py = wy;
  }
  return false;
}

}  // namespace socnav
