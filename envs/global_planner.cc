#include "envs/global_planner.h"

#include <algorithm>
#include <chrono>
#include <cmath>

#include "core/error.h"

namespace socnav {
namespace {

// The Gaussian of one pedestrian: centre, unit heading and inverse squared sigmas.
struct PedGaussian {
  double cx, cy, c, s, inv_along2, inv_lateral2, sigma_along, sigma_lateral;
};

PedGaussian MakeGaussian(const PppConfig& p, const PedSnapshot& ped, double robot_ped_dist_m) {
  const double w = PppWeight(p, robot_ped_dist_m);
  const double speed = std::hypot(double(ped.vx), double(ped.vy));
  PedGaussian g;
  if (speed >= p.standing_speed_mps && speed > 0) {
    g.c = ped.vx / speed;
    g.s = ped.vy / speed;
    g.sigma_along = p.sigma_along_m * w;
    g.sigma_lateral = p.sigma_lateral_m * w;
    g.cx = ped.x + p.shift_m * g.c;
    g.cy = ped.y + p.shift_m * g.s;
  } else {
    // No heading in the snapshot: isotropic, centred on the pedestrian.
    g.c = 1;
    g.s = 0;
    g.sigma_along = g.sigma_lateral = p.standing_sigma_m * w;
    g.cx = ped.x;
    g.cy = ped.y;
  }
  g.inv_along2 = 1.0 / (g.sigma_along * g.sigma_along);
  g.inv_lateral2 = 1.0 / (g.sigma_lateral * g.sigma_lateral);
  return g;
}

}  // namespace

GlobalPlannerKind ParseGlobalPlannerKind(const std::string& name) {
  if (name == "none") return GlobalPlannerKind::kNone;
  if (name == "astar") return GlobalPlannerKind::kAStar;
  if (name == "ppp") return GlobalPlannerKind::kPpp;
  throw ConfigError("global planner '" + name + "' is not one of: none, astar, ppp");
}

const char* GlobalPlannerName(GlobalPlannerKind kind) {
  switch (kind) {
    case GlobalPlannerKind::kNone:
      return "none";
    case GlobalPlannerKind::kAStar:
      return "astar";
    case GlobalPlannerKind::kPpp:
      return "ppp";
  }
  return "?";
}

const char* PlanFallbackName(PlanFallback f) {
  switch (f) {
    case PlanFallback::kNone:
      return "none";
    case PlanFallback::kNoPath:
      return "no_path";
    case PlanFallback::kStartBlocked:
      return "start_blocked";
    case PlanFallback::kTooLong:
      return "too_long";
    case PlanFallback::kNoPlanner:
      return "no_planner";
  }
  return "?";
}

double PppWeight(const PppConfig& c, double d) {
  if (d <= c.weight_near_m) return 1.0;
  if (d >= c.weight_far_m) return c.weight_far;
  const double t = (d - c.weight_near_m) / (c.weight_far_m - c.weight_near_m);
  return 1.0 + t * (c.weight_far - 1.0);
}

double PppGaussian(const PppConfig& c, const PedSnapshot& ped, double robot_ped_dist_m, double x,
                   double y) {
  const PedGaussian g = MakeGaussian(c, ped, robot_ped_dist_m);
  const double dx = x - g.cx, dy = y - g.cy;
  const double along = dx * g.c + dy * g.s, lateral = -dx * g.s + dy * g.c;
  return std::exp(-0.5 * (along * along * g.inv_along2 + lateral * lateral * g.inv_lateral2));
}

bool ReplanTriggered(const GlobalPlanParams& p, const Waypoint* waypoints, int num_waypoints,
                     const PedSnapshot* peds, int num_peds) {
  const int n = std::min(num_waypoints, p.trigger_waypoints);
  const double r2 = p.trigger_distance_m * p.trigger_distance_m;
  for (int k = 0; k < n; ++k)
    for (int i = 0; i < num_peds; ++i) {
      const double dx = waypoints[k].x - peds[i].x, dy = waypoints[k].y - peds[i].y;
      if (dx * dx + dy * dy <= r2) return true;
    }
  return false;
}

GlobalPlanner::GlobalPlanner(GlobalPlannerKind kind, const GlobalPlanParams& params,
                             const SocnavConfig& world)
    : kind_(kind),
      params_(params),
      spacing_m_(world.planner.waypoint_spacing_m),
      max_speed_mps_(world.robot.max_speed_mps),
      dt_s_(world.robot.dt_s),
      astar_(ParseConnectivity(world.planner.connectivity)) {
  if (params.ppp.weight_far_m < params.ppp.weight_near_m)
    throw ConfigError("global.ppp.weight_far_m (" + std::to_string(params.ppp.weight_far_m) +
                      ") must not be below global.ppp.weight_near_m (" +
                      std::to_string(params.ppp.weight_near_m) + ")");
}

GlobalPlanner::MapBuffers& GlobalPlanner::BuffersFor(const PlanningMap* map) {
  if (g_.size() < map->cost.cost.size()) g_.assign(map->cost.cost.size(), 0.0f);
  if (map->per_episode) {
    // A slot's own layout lives for an episode: one buffer for all of them, filled whole for
    // every plan (its address may be a dead layout's, so it is never trusted).
    episode_buffers_.map = map;
    episode_buffers_.cost = map->cost;
    episode_buffers_.holds_map_costs = true;
    return episode_buffers_;
  }
  for (auto& b : buffers_)
    if (b->map == map) return *b;
  // First plan on this map: the only allocation (a copy of its static costs).
  auto b = std::make_unique<MapBuffers>();
  b->map = map;
  b->cost = map->cost;
  buffers_.push_back(std::move(b));
  return *buffers_.back();
}

void GlobalPlanner::Warm(const PlanningMap& map) {
  RestoreCostmap();
  BuffersFor(&map);
  // A plan from a free cell to itself sizes the search buffers for this map.
  if (!map.free_cells.empty()) astar_.Plan(map.cost, map.free_cells[0], map.free_cells[0], &path_);
  path_.cells.reserve(size_t(map.cost.width + map.cost.height) * 4);
}

void GlobalPlanner::RestoreCostmap() {
  if (!applied_) return;
  // Copy the static costs back and zero the Gaussians, window by window. Costs built on a
  // request's base are not restored: that snapshot may be gone, and the next plan on the map
  // copies its base whole.
  const int w = applied_->cost.width;
  // The episode buffer is refilled by its next plan, and its map may be gone by now.
  const bool restore = applied_->holds_map_costs && applied_ != &episode_buffers_;
  const float* base = restore ? applied_->map->cost.cost.data() : nullptr;
  float* cost = applied_->cost.cost.data();
  float* g = g_.data();
  for (int k = 0; k < num_windows_; ++k) {
    const Window& win = windows_[size_t(k)];
    const int n = win.x1 - win.x0 + 1;
    for (int cy = win.y0; cy <= win.y1; ++cy) {
      const int row = cy * w + win.x0;
      if (restore) std::copy(base + row, base + row + n, cost + row);
      std::fill(g + row, g + row + n, 0.0f);
    }
  }
  num_windows_ = 0;
  applied_ = nullptr;
}

const CostGrid& GlobalPlanner::BuildCostmap(const GlobalPlanRequest& req) {
  RestoreCostmap();
  MapBuffers& buf = BuffersFor(req.map);
  applied_ = &buf;
  const OccupancyGrid& grid = req.map->grid;
  const int w = grid.width(), h = grid.height();
  const double res = grid.resolution(), ox = grid.origin().x, oy = grid.origin().y;
  const bool own_base = req.base_cost && req.base_cost->width == w && req.base_cost->height == h;
  const CostGrid& base_grid = own_base ? *req.base_cost : req.map->cost;
  if (own_base || !buf.holds_map_costs) {
    // Planning on another base than last time: start from a whole copy of it.
    std::copy(base_grid.cost.begin(), base_grid.cost.end(), buf.cost.cost.begin());
    buf.holds_map_costs = !own_base;
  }
  const float* base = base_grid.cost.data();
  float* cost = buf.cost.cost.data();
  float* gbuf = g_.data();
  const bool ppp = kind_ == GlobalPlannerKind::kPpp;
  const PppConfig& pc = params_.ppp;
  const double lethal = params_.lethal_radius_m;
  const double k2 = pc.window_sigmas * pc.window_sigmas;

  // The cell range covering [lo, hi] in world x (or y), clipped to the grid.
  auto cells = [&](double lo, double hi, double origin, int n, int* a, int* b) {
    *a = std::max(0, int(std::floor((lo - origin) / res)));
    *b = std::min(n - 1, int(std::floor((hi - origin) / res)));
  };

  // Pass 1: windows, and the Gaussians accumulated into g.
  num_windows_ = 0;
  PedGaussian gauss[kMaxPlanPeds];
  for (int i = 0; i < req.num_peds; ++i) {
    const PedSnapshot& ped = req.peds[size_t(i)];
    double lo_x = ped.x - lethal, hi_x = ped.x + lethal;
    double lo_y = ped.y - lethal, hi_y = ped.y + lethal;
    if (ppp) {
      const double d = std::hypot(ped.x - req.robot_x, ped.y - req.robot_y);
      const PedGaussian& g = gauss[i] = MakeGaussian(pc, ped, d);
      // Bounding box of the ellipse q <= window_sigmas^2.
      const double sa2 = g.sigma_along * g.sigma_along, sl2 = g.sigma_lateral * g.sigma_lateral;
      const double hx = pc.window_sigmas * std::sqrt(sa2 * g.c * g.c + sl2 * g.s * g.s);
      const double hy = pc.window_sigmas * std::sqrt(sa2 * g.s * g.s + sl2 * g.c * g.c);
      lo_x = std::min(lo_x, g.cx - hx);
      hi_x = std::max(hi_x, g.cx + hx);
      lo_y = std::min(lo_y, g.cy - hy);
      hi_y = std::max(hi_y, g.cy + hy);
    }
    Window win;
    cells(lo_x, hi_x, ox, w, &win.x0, &win.x1);
    cells(lo_y, hi_y, oy, h, &win.y0, &win.y1);
    if (win.x0 > win.x1 || win.y0 > win.y1) continue;  // entirely off the map
    windows_[size_t(num_windows_++)] = win;
    if (!ppp) continue;
    const PedGaussian& g = gauss[i];
    const float c = float(g.c), s = float(g.s);
    const float ia = float(g.inv_along2), il = float(g.inv_lateral2), kk = float(k2);
    for (int cy = win.y0; cy <= win.y1; ++cy) {
      const float dy = float(oy + (cy + 0.5) * res - g.cy);
      float* grow = gbuf + size_t(cy) * w;
      for (int cx = win.x0; cx <= win.x1; ++cx) {
        const float dx = float(ox + (cx + 0.5) * res - g.cx);
        const float a = dx * c + dy * s, l = dy * c - dx * s;
        const float q = a * a * ia + l * l * il;
        if (q <= kk) grow[cx] += std::exp(-0.5f * q);
      }
    }
  }

  // Pass 2: costs from the accumulated g (idempotent, so overlapping windows are harmless).
  if (ppp) {
    const float scale = float(pc.cost_scale), thr = float(pc.cost_threshold);
    for (int k = 0; k < num_windows_; ++k) {
      const Window& win = windows_[size_t(k)];
      for (int cy = win.y0; cy <= win.y1; ++cy)
        for (int cx = win.x0; cx <= win.x1; ++cx) {
          const int idx = cy * w + cx;
          if (base[idx] < CostGrid::kBlocked)
            cost[idx] = base[idx] + scale * std::max(0.0f, gbuf[idx] - thr);
        }
    }
  }

  // Pass 3: a lethal disc at every pedestrian.
  const double r2 = lethal * lethal * (1 + 1e-9);
  for (int i = 0; i < req.num_peds; ++i) {
    const PedSnapshot& ped = req.peds[size_t(i)];
    int x0, x1, y0, y1;
    cells(ped.x - lethal, ped.x + lethal, ox, w, &x0, &x1);
    cells(ped.y - lethal, ped.y + lethal, oy, h, &y0, &y1);
    for (int cy = y0; cy <= y1; ++cy) {
      const double dy = oy + (cy + 0.5) * res - ped.y;
      for (int cx = x0; cx <= x1; ++cx) {
        const double dx = ox + (cx + 0.5) * res - ped.x;
        if (dx * dx + dy * dy <= r2) cost[cy * w + cx] = CostGrid::kBlocked;
      }
    }
  }
  return buf.cost;
}

int32_t GlobalPlanner::EscapeCell(const CostGrid& cost, const OccupancyGrid& grid, double x,
                                  double y) const {
  const double res = grid.resolution();
  const int cx = int(std::floor((x - grid.origin().x) / res));
  const int cy = int(std::floor((y - grid.origin().y) / res));
  if (cost.Passable(cx, cy)) return cy * cost.width + cx;
  // The nearest passable cell centre within the escape radius (ties: row-major order).
  const double r = params_.start_escape_radius_m;
  const int reach = int(std::ceil(r / res));
  double best = r * r * (1 + 1e-9);
  int32_t best_cell = -1;
  for (int ny = cy - reach; ny <= cy + reach; ++ny)
    for (int nx = cx - reach; nx <= cx + reach; ++nx) {
      if (!cost.Passable(nx, ny)) continue;
      const double dx = grid.CellCenterX(nx) - x, dy = grid.CellCenterY(ny) - y;
      const double d2 = dx * dx + dy * dy;
      if (d2 < best) {
        best = d2;
        best_cell = ny * cost.width + nx;
      }
    }
  return best_cell;
}

void GlobalPlanner::Plan(const GlobalPlanRequest& req, GlobalPlanResult* out) {
  const auto t0 = std::chrono::steady_clock::now();
  out->found = false;
  out->fallback = PlanFallback::kNone;
  out->waypoints.clear();
  out->path_length_m = 0;
  out->expansions = 0;
  out->version = req.version;
  auto finish = [&](PlanFallback f) {
    out->fallback = f;
    RestoreCostmap();
    out->ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  };
  if (kind_ == GlobalPlannerKind::kNone || !req.map) return finish(PlanFallback::kNoPlanner);

  const CostGrid& cost = BuildCostmap(req);
  const OccupancyGrid& grid = req.map->grid;
  const int32_t start = EscapeCell(cost, grid, req.robot_x, req.robot_y);
  if (start < 0) return finish(PlanFallback::kStartBlocked);
  int gx, gy;
  if (!grid.WorldToCell(req.goal.x, req.goal.y, &gx, &gy)) return finish(PlanFallback::kNoPath);
  astar_.Plan(cost, start, grid.Index(gx, gy), &path_);
  out->expansions = path_.expansions;
  if (!path_.found) return finish(PlanFallback::kNoPath);

  // Drivable in the remaining steps at full speed, with the slack?
  out->path_length_m = path_.length_cells * grid.resolution();
  const double budget_m = double(req.remaining_steps) * max_speed_mps_ * dt_s_;
  if (out->path_length_m * (1.0 + params_.length_slack) >= budget_m)
    return finish(PlanFallback::kTooLong);

  PathWaypoints(grid, path_, spacing_m_, req.goal, &out->waypoints);
  out->found = true;
  finish(PlanFallback::kNone);
}

}  // namespace socnav
