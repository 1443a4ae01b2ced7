#include "learner/rays.h"

#include <algorithm>
#include <cmath>
#include <cstring>

#include "core/error.h"
#include "envs/sensor.h"

namespace socnav {

RayFeatures::RayFeatures(const RaysConfig& config, int map_cells)
    : count_(config.count), cells_(map_cells) {
  if (map_cells < 2) throw ConfigError("learner.encoder=rays needs ego maps (map_cells >= 2)");
  const double fov = config.fov_deg * M_PI / 180.0;
  const double half = 0.5 * map_cells;
  // Rays stop at range or at the map's edge, whichever is nearer.
  const double max_cells = std::min(config.range_m / config.cell_m, half - 1e-6);
  ped_margin_ = float(1.2 / config.cell_m / max_cells);
  const double step = 0.25;  // samples per cell side: no cell along the ray is skipped
  begin_.push_back(0);
  for (int r = 0; r < count_; ++r) {
    const double a = count_ == 1 ? 0.0 : -0.5 * fov + fov * r / (count_ - 1);
    const double c = std::cos(a), s = std::sin(a);
    int last = -1;
    for (double t = 0; t <= max_cells; t += step) {
      // Column along ego +x (ahead), row along ego +y (left); the robot at the centre corner.
      const int col = int(std::floor(t * c + half)), row = int(std::floor(t * s + half));
      if (col < 0 || row < 0 || col >= map_cells || row >= map_cells) break;
      const int cell = row * map_cells + col;
      if (cell == last) continue;
      last = cell;
      cell_.push_back(cell);
      dist_.push_back(float(t / max_cells));
    }
    begin_.push_back(int32_t(cell_.size()));
  }
}

void RayFeatures::Compute(const uint8_t* local_maps, const uint8_t* ped_maps, int n,
                          float* out) const {
  const int64_t m = int64_t(cells_) * cells_;
  for (int i = 0; i < n; ++i) {
    const uint8_t* local = local_maps + i * m;
    const uint8_t* ped = ped_maps + i * m;
    float* f = out + int64_t(i) * size();
    // Most observations show no pedestrian: one scan of the map skips every ray walk.
    bool any_ped = false;
    for (int64_t c = 0; c < m && !any_ped; c += 8) {
      uint64_t w = 0;
      std::memcpy(&w, ped + c, size_t(std::min<int64_t>(8, m - c)));
      any_ped = w != 0;
    }
    for (int r = 0; r < count_; ++r) {
      float block = 1.f, wall = 0.f, person = 1.f;
      const int b = begin_[size_t(r)], e = begin_[size_t(r) + 1];
      for (int k = b; k < e; ++k) {
        const uint8_t code = local[cell_[size_t(k)]];
        if (code != kEgoFree) {
          block = dist_[size_t(k)];
          wall = code == kEgoOccupied ? 1.f : 0.f;
          break;
        }
      }
      // A pedestrian counts up to one disc (1.2 m) beyond where the ray is blocked: the disc
      // itself is where a ray stops, and nothing behind a wall matters to the planner.
      if (any_ped) {
        const float stop = block + ped_margin_;
        for (int k = b; k < e && dist_[size_t(k)] <= stop; ++k) {
          if (ped[cell_[size_t(k)]]) {
            person = dist_[size_t(k)];
            break;
          }
        }
      }
      f[kPerRay * r] = block;
      f[kPerRay * r + 1] = wall;
      f[kPerRay * r + 2] = person;
    }
  }
}

}  // namespace socnav
