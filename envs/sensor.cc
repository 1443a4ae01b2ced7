#include "envs/sensor.h"

#include <algorithm>
#include <cassert>
#include <cmath>
#include <cstring>
#include <numbers>

namespace socnav {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr double kInf = std::numeric_limits<double>::infinity();
// A ray that stops at distance t stops in the cell containing t + kStopEps: just inside the
// blocking world cell, so that float rounding at shared cell boundaries never picks the cell
// before it (world and ego grids align exactly when the yaw is a multiple of 90 degrees).
constexpr double kStopEps = 1e-5;

// n(x; 0, scale) = clip(2 x / scale - 1, -1, 1).
float NormDist(double d, double scale) {
  return float(std::clamp(2.0 * d / scale - 1.0, -1.0, 1.0));
}

// A pedestrian slot from its ego position (ex, ey), centre distance, world velocity and the
// robot's cos / sin yaw.
void WritePedSlot(double ex, double ey, double dist, double vx, double vy, double c, double s,
                  double scale, float flag, float* f) {
  f[0] = NormDist(dist, scale);
  f[1] = float(std::atan2(ey, ex) / kPi);
  f[2] =
      vx * vx + vy * vy > 1e-8 ? float(std::atan2(-s * vx + c * vy, c * vx + s * vy) / kPi) : 0.0f;
  f[3] = flag;
}

// The first cell of a traversal from coordinate p (in cells) going in direction d: a start on a
// cell boundary belongs to the cell the ray enters.
int StartCell(double p, double d) { return d >= 0 ? int(std::floor(p)) : int(std::ceil(p)) - 1; }

// Distance (in cells) to the first boundary crossing along one axis, and between crossings.
void AxisSetup(double p, double d, int cell, double* t_max, double* t_delta) {
  if (d > 0) {
    *t_max = (cell + 1 - p) / d;
    *t_delta = 1.0 / d;
  } else if (d < 0) {
    *t_max = (cell - p) / d;
    *t_delta = -1.0 / d;
  } else {
    *t_max = kInf;
    *t_delta = kInf;
  }
}

// floor(x) for |x| < 2^20 cells without a library call (plain SSE2 has no rounding instruction).
inline int FastFloor(double x) { return int(x + 1048576.0) - 1048576; }
// Round to nearest (halves away from zero), inline (std::llround is a library call).
inline int64_t RoundToInt64(double x) { return int64_t(x + (x >= 0 ? 0.5 : -0.5)); }
// The cell a traversal along direction d occupies just after coordinate x (StartCell, fast).
inline int CellAfter(double x, double d) { return d >= 0 ? FastFloor(x) : -FastFloor(-x) - 1; }

// Exact traversal of the world grid from (gx, gy) (in cells) along the unit direction (dx, dy):
// the distance in metres at which the ray enters the first cell that is not free (outside the
// grid counts as occupied), or -1 when there is none before `limit_m`. With kMark, every free
// cell entered before that distance gets kWorldSeenFree in seen[] and *hit_cell is the index of
// the cell it stopped in (-1: the limit came first, or it stopped at the grid's edge).
//
// It visits the cells Amanatides-Woo visits, organised by the major axis: the ray crosses one
// major-axis slab (a column when |dx| >= |dy|) per iteration and meets at most two cells in it,
// the one it enters the slab in and the one it leaves it from. Both are checked with one
// predictable branch (no x-or-y choice per step), the minor coordinate steps in fixed point,
// and only a hit pays for computing its distance.
template <bool kMark>
double WorldHit(const OccupancyGrid& grid, double gx, double gy, double dx, double dy,
                double limit_m, uint8_t* seen = nullptr, int32_t* hit_cell = nullptr) {
  if constexpr (kMark) *hit_cell = -1;
  if (!std::isfinite(gx) || !std::isfinite(gy)) return 0;
  const double res = grid.resolution();
  const double limit = limit_m / res;  // in cells
  const bool x_major = std::abs(dx) >= std::abs(dy);
  const double p = x_major ? gx : gy, q = x_major ? gy : gx;
  const double dp = x_major ? dx : dy, dq = x_major ? dy : dx;
  const int np = x_major ? grid.width() : grid.height();
  const unsigned nq = unsigned(x_major ? grid.height() : grid.width());
  const int64_t stride_p = x_major ? 1 : grid.width(), stride_q = x_major ? grid.width() : 1;
  const int sp = dp > 0 ? 1 : -1;
  const Cell* cells = grid.cells().data();

  // Slabs whose entry lies before the limit: from the start slab to the one holding the point at
  // the limit (approached from the start), cut where the grid ends (that slab is a hit).
  const int first = CellAfter(p, dp);
  if (first < 0 || first >= np) return 0;
  const int last = CellAfter(p + dp * limit, -dp);
  const int count = (last - first) * sp + 1;
  const int in_grid = sp > 0 ? np - first : first + 1;
  const int steps = std::min(count, in_grid);

  // The minor coordinate where the ray leaves each slab, in 32.32 fixed point so that stepping
  // is one integer add and the cells are shifts (exact to 2^-32 cell over a ray).
  constexpr double kFix = 4294967296.0;
  const double q_per_p = dq / dp;
  int64_t q_fx = RoundToInt64((q + (double(first + (dp > 0)) - p) * q_per_p) * kFix);
  const int64_t step_fx = RoundToInt64(sp * q_per_p * kFix);
  // The last cell in a slab holds the exit point approached from before it, the next slab's
  // first cell the exit point approached from after it (they differ at an exact corner).
  const bool up = dq >= 0;
  const int64_t adj_out = dq > 0 ? 1 : 0, adj_next = up ? 0 : 1;
  int64_t base = int64_t(first) * stride_p;
  const int64_t step_p = sp * stride_p;
  int row = CellAfter(q, dq);  // minor cell where the ray enters the current slab
  for (int k = 0; k < steps; ++k, base += step_p, q_fx += step_fx) {
    const int row_out = int((q_fx - adj_out) >> 32);
    const int64_t in = base + int64_t(row) * stride_q, out = base + int64_t(row_out) * stride_q;
    if (unsigned(row) >= nq || unsigned(row_out) >= nq ||
        (uint8_t(cells[in]) | uint8_t(cells[out])) != 0) [[unlikely]] {
      if (unsigned(row) >= nq || cells[in] != Cell::kFree) {
        if constexpr (kMark)
          if (unsigned(row) < nq) *hit_cell = int32_t(in);
        return k == 0 ? 0.0 : (double(first + k * sp + (dp < 0)) - p) / dp * res;
      }
      // Entered the second cell on the minor boundary between the two.
      const double t = (double(up ? row_out : row) - q) / dq;
      if constexpr (kMark) {
        seen[in] = kWorldSeenFree;
        if (t < limit && unsigned(row_out) < nq) *hit_cell = int32_t(out);
      }
      return t < limit ? t * res : -1;
    }
    if constexpr (kMark) {
      // Plain stores (the same cell twice when the ray stays in one row of the slab); in the
      // slab holding the limit, the second cell may only be entered beyond it.
      seen[in] = kWorldSeenFree;
      if (k + 1 < count || (row_out != row && (double(up ? row_out : row) - q) / dq < limit))
        seen[out] = kWorldSeenFree;
    }
    row = int((q_fx - adj_next) >> 32);
  }
  // Either the limit came first or the ray left the grid, which counts as occupied.
  if (count <= in_grid) return -1;
  const double t = (double(first + steps * sp + (dp < 0)) - p) / dp;
  return t < limit ? t * res : -1;
}

// Distance along the unit ray (dx, dy) from the origin to the disc at (px, py) of squared
// radius r2, or +inf when it misses (0 when the origin is inside the disc).
double RayDisc(double px, double py, double r2, double dx, double dy) {
  const double q = px * px + py * py - r2;
  if (q <= 0) return 0;
  const double b = px * dx + py * dy;
  if (b <= 0) return kInf;
  const double disc = b * b - q;
  if (disc < 0) return kInf;
  return q / (b + std::sqrt(disc));  // = b - sqrt(disc), without cancellation
}

// A pedestrian near enough to be seen, in the ego frame, with the rays that may hit it.
struct Candidate {
  int id;
  double ex, ey, r2, dist;
  int ray_lo, ray_hi;
};

// The pedestrian map: every ego cell whose centre lies on a visible pedestrian's disc (the cell
// under its centre when the disc is smaller than a cell).
void DrawPedMap(const Candidate* cand, int num_cand, uint64_t visible, int n, double res,
                uint8_t* ped_map) {
  const double half = 0.5 * n;
  std::memset(ped_map, 0, size_t(n) * n);
  for (int k = 0; k < num_cand; ++k) {
    const Candidate& p = cand[k];
    if (!(visible >> p.id & 1)) continue;
    const double px = p.ex / res + half, py = p.ey / res + half;  // ego cells
    const double rad = std::sqrt(p.r2) / res, rad2 = rad * rad;
    const int col0 = std::max(0, int(std::floor(px - rad)));
    const int col1 = std::min(n - 1, int(std::floor(px + rad)));
    const int row0 = std::max(0, int(std::floor(py - rad)));
    const int row1 = std::min(n - 1, int(std::floor(py + rad)));
    for (int row = row0; row <= row1; ++row) {
      const double dy = row + 0.5 - py;
      for (int col = col0; col <= col1; ++col) {
        const double dx = col + 0.5 - px;
        if (dx * dx + dy * dy <= rad2) ped_map[row * n + col] = 1;
      }
    }
    const int ccol = int(std::floor(px)), crow = int(std::floor(py));
    if (ccol >= 0 && crow >= 0 && ccol < n && crow < n) ped_map[crow * n + ccol] = 1;
  }
}
}  // namespace

double CastRay(const OccupancyGrid& grid, double x, double y, double angle, double max_m) {
  return WorldHit<false>(grid, (x - grid.origin().x) / grid.resolution(),
                         (y - grid.origin().y) / grid.resolution(), std::cos(angle),
                         std::sin(angle), max_m);
}

int SensorConfig::DerivedNumRays() const {
  const double fov_rad = fov_deg * kPi / 180.0;
  return int(std::ceil(fov_rad * range_m / map_resolution_m)) + 1;
}

Sensor::Sensor(const SensorConfig& config) : config_(config) {
  n_ = config.map_cells;
  assert(n_ >= 2 && n_ * n_ <= 65536);  // ego cells are stored as uint16
  num_rays_ = std::min(config.ResolvedNumRays(), kMaxRays);
  range_m_ = config.range_m;
  const double fov = config.fov_deg * kPi / 180.0;
  first_angle_ = num_rays_ > 1 ? -0.5 * fov : 0.0;
  angle_step_ = num_rays_ > 1 ? fov / (num_rays_ - 1) : 0.0;
  const double res = config.map_resolution_m;
  const double half = 0.5 * n_;  // the ego origin, in cells from the corner
  const double range_cells = range_m_ / res;

  // Traverse each ray once through the ego grid (Amanatides-Woo from the origin), up to the
  // range or the map's edge, recording cells and exit distances.
  ray_cos_.resize(num_rays_);
  ray_sin_.resize(num_rays_);
  ray_begin_.assign(1, 0);
  for (int r = 0; r < num_rays_; ++r) {
    const double phi = first_angle_ + r * angle_step_;
    const double dx = std::cos(phi), dy = std::sin(phi);
    ray_cos_[r] = dx;
    ray_sin_[r] = dy;
    int col = StartCell(half, dx), row = StartCell(half, dy);
    double tx, ty, dtx, dty;
    AxisSetup(half, dx, col, &tx, &dtx);
    AxisSetup(half, dy, row, &ty, &dty);
    while (col >= 0 && row >= 0 && col < n_ && row < n_) {
      const double t_exit = std::min(tx, ty);
      ego_cell_.push_back(uint16_t(row * n_ + col));
      ego_exit_m_.push_back(float(std::min(t_exit, range_cells) * res));
      if (t_exit >= range_cells) break;
      if (tx < ty) {
        col += dx > 0 ? 1 : -1;
        tx += dtx;
      } else {
        row += dy > 0 ? 1 : -1;
        ty += dty;
      }
    }
    ray_begin_.push_back(int32_t(ego_cell_.size()));
  }
}

SensorResult Sensor::Sense(const OccupancyGrid& grid, const RobotPose& pose, const PedView& peds,
                           const Waypoint& goal, const Waypoint* waypoints, int num_waypoints,
                           const float* prev_action, const SensorOutput& out) const {
  SensorResult result;
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double res = config_.map_resolution_m;
  const int num_peds = std::min(peds.count, kMaxSensedPeds);

  // Pedestrians that can be hit, in the ego frame, each with the window of rays whose angle
  // lies within its angular half-width (one ray of margin; the exact test decides).
  Candidate cand[kMaxSensedPeds];
  int num_cand = 0;
  for (int i = 0; i < num_peds; ++i) {
    if (peds.active && !peds.active[i]) continue;
    const double rx = peds.x[i] - pose.x, ry = peds.y[i] - pose.y;
    const double ex = c * rx + s * ry, ey = -s * rx + c * ry;
    const double r = peds.radius[i];
    const double dist = std::hypot(ex, ey);
    if (dist - r >= range_m_) continue;
    Candidate& k = cand[num_cand++];
    k = {i, ex, ey, r * r, dist, 0, num_rays_ - 1};
    if (dist > r && angle_step_ > 0) {
      const double bearing = std::atan2(ey, ex);
      const double half_width = std::asin(r / dist);
      // A window crossing +-pi keeps all rays, rather than splitting it in two.
      if (bearing - half_width > -kPi && bearing + half_width < kPi) {
        k.ray_lo =
            std::max(0, int(std::ceil((bearing - half_width - first_angle_) / angle_step_)) - 1);
        k.ray_hi =
            std::min(num_rays_ - 1,
                     int(std::floor((bearing + half_width - first_angle_) / angle_step_)) + 1);
      }
    }
  }

  // Every ray: the nearest pedestrian along it, then the world traversal up to that distance,
  // then the ego cells up to where the ray stopped.
  uint8_t* local = out.local_map;
  if (local) std::memset(local, kEgoUnknown, size_t(n_) * n_);
  const double gx = (pose.x - grid.origin().x) / grid.resolution();
  const double gy = (pose.y - grid.origin().y) / grid.resolution();
  const uint16_t* cells = ego_cell_.data();
  uint16_t occupied[kMaxRays];  // ego cells where rays stopped on a wall
  int num_occupied = 0;
  const float* exits = ego_exit_m_.data();
  for (int r = 0; r < num_rays_; ++r) {
    double t_ped = range_m_;
    int ped = -1;
    for (int k = 0; k < num_cand; ++k) {
      if (r < cand[k].ray_lo || r > cand[k].ray_hi) continue;
      const double t = RayDisc(cand[k].ex, cand[k].ey, cand[k].r2, ray_cos_[r], ray_sin_[r]);
      if (t < t_ped) {
        t_ped = t;
        ped = k;
      }
    }
    double wdx, wdy;
    RayDirection(r, c, s, &wdx, &wdy);
    int32_t hit_cell = -1;
    const double t_wall =
        out.world_seen ? WorldHit<true>(grid, gx, gy, wdx, wdy, t_ped, out.world_seen, &hit_cell)
                       : WorldHit<false>(grid, gx, gy, wdx, wdy, t_ped);
    if (t_wall < 0 && ped >= 0) result.visible_mask |= uint64_t(1) << cand[ped].id;
    if (out.rays) {
      out.rays[r].world_cell = t_wall >= 0 ? hit_cell : -1;
      out.rays[r].dist_m = float(t_wall >= 0 ? t_wall : t_ped);
      out.rays[r].kind = t_wall >= 0 ? RayStopKind::kWorld
                         : ped >= 0  ? RayStopKind::kPedestrian
                                     : RayStopKind::kRange;
    }
    if (!local) continue;

    // Cells the ray crossed are free; the cell it stopped in on a wall is occupied. Occupied
    // cells are written after all rays, so that they win over another ray crossing them and
    // the free writes are plain stores. A ray stopped by a pedestrian saw the floor up to it.
    const int begin = ray_begin_[r], end = ray_begin_[r + 1];
    if (t_wall < 0 && ped < 0) {
      for (int j = begin; j < end; ++j) local[cells[j]] = kEgoFree;
      continue;
    }
    const float t_stop = float((t_wall >= 0 ? t_wall : t_ped) + kStopEps);
    int j = begin;
    for (; j < end && exits[j] <= t_stop; ++j) local[cells[j]] = kEgoFree;
    if (j < end) {
      if (t_wall >= 0) {
        occupied[num_occupied++] = cells[j];
      } else {
        local[cells[j]] = kEgoFree;
      }
    }
  }
  for (int k = 0; k < num_occupied; ++k) local[occupied[k]] = kEgoOccupied;

  // Visible pedestrians: distances, the nearest few.
  if (out.ped_dist_m)
    for (int i = 0; i < peds.count; ++i) out.ped_dist_m[i] = std::numeric_limits<float>::infinity();
  NearestPeds<const Candidate*> near;
  for (int k = 0; k < num_cand; ++k) {
    const Candidate& p = cand[k];
    if (!(result.visible_mask >> p.id & 1)) continue;
    ++result.num_visible;
    if (out.ped_dist_m) out.ped_dist_m[p.id] = float(p.dist);
    near.Offer(&p, p.dist);
  }
  for (int j = 0; j < near.count; ++j) result.nearest[j] = near.item[j]->id;
  if (near.count > 0) result.nearest_visible_dist_m = float(near.dist[0]);

  if (out.ped_map) DrawPedMap(cand, num_cand, result.visible_mask, n_, res, out.ped_map);

  if (!out.vector_obs) return result;
  float* v = out.vector_obs;
  EncodeWaypoints(pose, goal, waypoints, num_waypoints, v);
  // The previous action, clamped; NaN reads as 0.
  for (int k = 0; k < 2; ++k) {
    const float a = prev_action ? prev_action[k] : 0.0f;
    v[kObsPrevActionOffset + k] = std::isnan(a) ? 0.0f : std::clamp(a, -1.0f, 1.0f);
  }
  // The nearest visible pedestrians, then "none".
  for (int j = 0; j < kObsPeds; ++j) {
    float* f = v + kObsPedOffset + kObsPedFields * j;
    if (j >= near.count) {
      WriteNoPedestrian(f);
      continue;
    }
    const Candidate& p = *near.item[j];
    const bool moving = peds.vx && peds.vy;
    WritePedSlot(p.ex, p.ey, p.dist, moving ? peds.vx[p.id] : 0.0, moving ? peds.vy[p.id] : 0.0, c,
                 s, config_.ped_dist_scale_m, 1.0f, f);
  }
  return result;
}

void Sensor::EncodeWaypoints(const RobotPose& pose, const Waypoint& goal, const Waypoint* waypoints,
                             int num_waypoints, float* v) const {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  // Distance and bearing (ego, /pi) of a world point.
  auto polar = [&](double wx, double wy, double scale, float* dst) {
    const double rx = wx - pose.x, ry = wy - pose.y;
    const double ex = c * rx + s * ry, ey = -s * rx + c * ry;
    dst[0] = NormDist(std::hypot(ex, ey), scale);
    dst[1] = float(std::atan2(ey, ex) / kPi);
  };
  polar(goal.x, goal.y, config_.goal_dist_scale_m, v + kObsGoalOffset);
  // The next waypoints, padded by repeating the last (the goal when there are none).
  for (int k = 0; k < kObsWaypoints; ++k) {
    const Waypoint& w = num_waypoints <= 0 ? goal : waypoints[std::min(k, num_waypoints - 1)];
    polar(w.x, w.y, config_.waypoint_dist_scale_m, v + kObsWaypointOffset + 2 * k);
  }
}

void Sensor::EncodePedestrian(const RobotPose& pose, double x, double y, double vx, double vy,
                              float flag, float* f) const {
  const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
  const double rx = x - pose.x, ry = y - pose.y;
  const double ex = c * rx + s * ry, ey = -s * rx + c * ry;
  WritePedSlot(ex, ey, std::hypot(ex, ey), vx, vy, c, s, config_.ped_dist_scale_m, flag, f);
}

}  // namespace socnav
