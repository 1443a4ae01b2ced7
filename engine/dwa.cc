#include "engine/dwa.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>

#include "core/error.h"
#include "envs/robot.h"

namespace socnav {
namespace {

// Below this |v| (m/s) a sample counts as "not moving" for the stuck rule.
constexpr double kStuckSpeedMps = 1e-3;

// |atan2(y, x)| in [0, pi]; libm's atan2 was half of a decision's time. An odd polynomial of
// degree 13 for atan on [0, 1] (our own least-squares fit, error < 3e-7 rad) after reducing
// by the octant.
inline double AbsAtan2(double y, double x) {
  const double ay = std::fabs(y), ax = std::fabs(x);
  const double hi = std::max(ay, ax), lo = std::min(ay, ax);
  const double a = hi > 0 ? lo / hi : 0.0, q = a * a;
  double r = 0.00681164620493889;
  r = r * q - 0.03360379206010651;
  r = r * q + 0.07962321700064356;
  r = r * q - 0.13233321309810164;
  r = r * q + 0.19807812270342087;
  r = r * q - 0.3331736820407355;
  r = r * q + 0.9999961120074063;
  r *= a;
  if (ay > ax) r = M_PI / 2 - r;
  if (x < 0) r = M_PI - r;
  return r;
}

}  // namespace

DwaPlanner::DwaPlanner(const DwaConfig& config, const RobotConfig& robot,
                       const SensorConfig& sensor)
    : config_(config), n_(sensor.map_cells), res_(sensor.map_resolution_m) {
  linear_cost_ = config.obstacle_cost == "linear";
  escape_ = config.no_admissible == "escape";
  // The obstacle term's normaliser; r <= c costs 1 and r >= R costs 0 whatever it is.
  {
    const double cl = config.clearance_m, big_r = config.obstacle_range_m;
    const double den = linear_cost_ ? big_r - cl : 1.0 / std::max(cl, 1e-9) - 1.0 / big_r;
    inv_den_ = den > 0 ? 1.0 / den : 0.0;
  }
  robot_v_max_ = robot.max_speed_mps;
  robot_omega_max_ = robot.max_turn_rps;
  v_max_ = config.max_speed_mps > 0 ? config.max_speed_mps : robot_v_max_;
  omega_max_ = config.max_turn_rps > 0 ? config.max_turn_rps : robot_omega_max_;
  // Faster than the robot would be clamped by the env, and the rollout would be wrong.
  if (v_max_ > robot_v_max_ + 1e-12)
    throw ConfigError("dwa.max_speed_mps: exceeds robot.max_speed_mps");
  if (omega_max_ > robot_omega_max_ + 1e-12)
    throw ConfigError("dwa.max_turn_rps: exceeds robot.max_turn_rps");
  steps_ = std::max(1, int(std::lround(config.horizon_s / config.dt_s)));

  // The samples, v-major. Integer numerators keep the grid symmetric with an exact 0.
  const int nv = config.v_samples, nw = config.omega_samples;
  const double v_lo = config.reverse ? -v_max_ : 0.0;
  for (int i = 0; i < nv; ++i) {
    double v = v_max_;
    if (nv > 1) {
      v = config.reverse ? v_max_ * double(2 * i - (nv - 1)) / double(nv - 1)
                         : v_max_ * double(i) / double(nv - 1);
    }
    for (int j = 0; j < nw; ++j) {
      const double w = nw > 1 ? omega_max_ * double(2 * j - (nw - 1)) / double(nw - 1) : 0.0;
      sample_v_.push_back(v);
      sample_omega_.push_back(w);
    }
  }

  // Roll every arc out once in the ego frame (the robot's motion model: turn, then move) and
  // record the distinct ego cells it visits; the start point is left out (see the header).
  const size_t num = sample_v_.size();
  std::vector<int32_t> u_of_cell(size_t(n_) * n_, -1);
  arc_begin_.assign(1, 0);
  for (size_t s = 0; s < num; ++s) {
    const double v = sample_v_[s], w = sample_omega_[s];
    double x = 0, y = 0, th = 0;
    const int32_t begin = int32_t(arc_cells_.size());
    for (int k = 0; k < steps_; ++k) {
      th += w * config.dt_s;
      x += v * std::cos(th) * config.dt_s;
      y += v * std::sin(th) * config.dt_s;
      const int col = int(std::floor(x / res_ + n_ / 2.0));
      const int row = int(std::floor(y / res_ + n_ / 2.0));
      if (col < 0 || row < 0 || col >= n_ || row >= n_)
        throw ConfigError("dwa: the arcs (" + std::to_string(v_max_ * config.horizon_s) +
                          " m) leave the ego map; shorten dwa.horizon_s or enlarge the map");
      int32_t& u = u_of_cell[size_t(row) * n_ + col];
      if (u < 0) {
        u = int32_t(cell_row_.size());
        cell_row_.push_back(row);
        cell_col_.push_back(col);
        cell_index_.push_back(ptrdiff_t(row) * n_ + col);
        cell_rowf_.push_back(float(row));
        cell_colf_.push_back(float(col));
      }
      if (std::find(arc_cells_.begin() + begin, arc_cells_.end(), uint16_t(u)) == arc_cells_.end())
        arc_cells_.push_back(uint16_t(u));
    }
    arc_begin_.push_back(int32_t(arc_cells_.size()));
    end_x_.push_back(float(x));
    end_y_.push_back(float(y));
    end_cos_.push_back(float(std::cos(th)));
    end_sin_.push_back(float(std::sin(th)));
    speed_cost_.push_back(v_max_ > v_lo ? float((v_max_ - v) / (v_max_ - v_lo)) : 0.0f);
  }
  // Clearance in metres by squared cell distance, capped at R.
  // (No distance inside the ego map exceeds its diagonal, so neither need the table.)
  range_cells_ = int(std::min(std::ceil(config.obstacle_range_m / res_), std::ceil(n_ * M_SQRT2)));
  range_cells_ += 1;
  for (int32_t d2 = 0; d2 <= range_cells_ * range_cells_; ++d2)
    r_of_d2_.push_back(std::min(config.obstacle_range_m, std::sqrt(double(d2)) * res_));
  if (cell_row_.size() > 65535) throw ConfigError("dwa: too many arc cells; fewer samples");
}

std::vector<std::pair<int, int>> DwaPlanner::ArcCells(int i) const {
  std::vector<std::pair<int, int>> out;
  for (int32_t k = arc_begin_[size_t(i)]; k < arc_begin_[size_t(i) + 1]; ++k)
    out.emplace_back(cell_row_[arc_cells_[size_t(k)]], cell_col_[arc_cells_[size_t(k)]]);
  return out;
}

void DwaPlanner::Terms(int i, double r, double tx, double ty, double terms[3]) const {
  // Heading: the angle between the end heading and the direction from the end to the target.
  const double c = end_cos_[size_t(i)], s = end_sin_[size_t(i)];
  const double dx = tx - end_x_[size_t(i)], dy = ty - end_y_[size_t(i)];
  terms[0] = AbsAtan2(c * dy - s * dx, c * dx + s * dy) * (1.0 / M_PI);
  terms[1] = speed_cost_[size_t(i)];
  terms[2] = ObstacleTerm(r);
}

double DwaPlanner::ObstacleTerm(double r) const {
  const double big_r = config_.obstacle_range_m;
  if (r <= config_.clearance_m) return 1.0;
  if (r >= big_r) return 0.0;
  const double o = linear_cost_ ? (big_r - r) * inv_den_ : (1.0 / r - 1.0 / big_r) * inv_den_;
  return std::clamp(o, 0.0, 1.0);
}

DwaDecision DwaPlanner::Decide(const uint8_t* local_map, const uint8_t* ped_map, double tx,
                               double ty, DwaScratch* sc) const {
  const int n = n_;
  const bool peds = config_.peds_as_obstacles && ped_map != nullptr;
  const bool unknown = config_.unknown_is_obstacle;
  auto member = [&](ptrdiff_t idx) {
    const uint8_t l = local_map[idx];
    return l == kEgoOccupied || (unknown && l == kEgoUnknown) || (peds && ped_map[idx] != 0);
  };

  // The obstacle set's boundary cells within reach of the arcs' cells (R beyond them).
  const size_t num_u = cell_row_.size();
  const int range_cells = range_cells_;
  int r0 = n, r1 = -1, c0 = n, c1 = -1;
  for (size_t u = 0; u < num_u; ++u) {
    r0 = std::min(r0, cell_row_[u]);
    r1 = std::max(r1, cell_row_[u]);
    c0 = std::min(c0, cell_col_[u]);
    c1 = std::max(c1, cell_col_[u]);
  }
  r0 = std::max(0, r0 - range_cells);
  c0 = std::max(0, c0 - range_cells);
  r1 = std::min(n - 1, r1 + range_cells);
  c1 = std::min(n - 1, c1 + range_cells);
  int32_t* orow = sc->obstacle_row.data();
  int32_t* ocol = sc->obstacle_col.data();
  int num_o = 0;
  constexpr uint64_t kOccupiedBits = 0x0202020202020202ULL;  // kEgoOccupied is bit 1
  for (int row = r0; row <= r1; ++row) {
    const ptrdiff_t base = ptrdiff_t(row) * n;
    for (int col = c0; col <= c1;) {
      // Skip 8 cells at a time where no local cell is occupied and no pedestrian is drawn.
      if (!unknown && col + 8 <= c1 + 1) {
        uint64_t lw, pw = 0;
        std::memcpy(&lw, local_map + base + col, 8);
        if (peds) std::memcpy(&pw, ped_map + base + col, 8);
        if (((lw & kOccupiedBits) | pw) == 0) {
          col += 8;
          continue;
        }
      }
      const ptrdiff_t idx = base + col;
      if (member(idx)) {
        const bool inner = row > 0 && row < n - 1 && col > 0 && col < n - 1 && member(idx - 1) &&
                           member(idx + 1) && member(idx - n) && member(idx + n);
        if (!inner) {
          orow[num_o] = row;
          ocol[num_o] = col;
          ++num_o;
        }
      }
      ++col;
    }
  }

  // Exact squared distances (cells) from every arc cell to the nearest boundary cell, capped.
  // Floats hold these integers exactly (< 2^24) and vectorise where SSE2 lacks int32 products.
  float* d2 = sc->dist2.data();
  const int32_t cap = int32_t(r_of_d2_.size()) - 1;
  for (size_t u = 0; u < num_u; ++u) d2[u] = member(cell_index_[u]) ? 0.f : float(cap);
  const float* ur = cell_rowf_.data();
  const float* uc = cell_colf_.data();
  for (int o = 0; o < num_o; ++o) {
    const float orr = float(orow[o]), occ = float(ocol[o]);
    for (size_t u = 0; u < num_u; ++u) {
      const float dr = ur[u] - orr, dc = uc[u] - occ;
      const float d = dr * dr + dc * dc;
      d2[u] = d < d2[u] ? d : d2[u];
    }
  }
  // Score every sample: its clearance is its cells' smallest distance; the admissibility test
  // and the costs use the same double metres as r_of_d2_ (exact for the oracle to compare).
  const double clearance = config_.clearance_m;
  const double wh = config_.heading_weight, ws = config_.speed_weight, wo = config_.obstacle_weight;
  const int num = num_samples();
  const uint16_t* arc = arc_cells_.data();
  int best = -1;
  double best_cost = std::numeric_limits<double>::infinity(), best_r = 0;
  int escape = -1;
  int32_t escape_d2 = -1, escape_end = -1;
  double escape_cost = std::numeric_limits<double>::infinity();
  for (int i = 0; i < num; ++i) {
    const int32_t k0 = arc_begin_[size_t(i)], k1 = arc_begin_[size_t(i) + 1];
    float m2f = float(cap);
    for (int32_t k = k0; k < k1; ++k) m2f = std::min(m2f, d2[arc[k]]);
    const int32_t m2 = int32_t(m2f);
    const double r = r_of_d2_[size_t(m2)];
    if (r > clearance) {
      // As Terms, inline: this loop is the decision's inner loop.
      const double c = end_cos_[size_t(i)], s = end_sin_[size_t(i)];
      const double dx = tx - end_x_[size_t(i)], dy = ty - end_y_[size_t(i)];
      const double heading = AbsAtan2(c * dy - s * dx, c * dx + s * dy) * (1.0 / M_PI);
      const double cost = wh * heading + ws * speed_cost_[size_t(i)] + wo * ObstacleTerm(r);
      if (cost <= best_cost) {  // ties go to the later sample, as the code
        best = i;
        best_cost = cost;
        best_r = r;
      }
    } else if (best < 0 && escape_) {
      // Escape candidate: the largest clearance, then the largest clearance at the arc's end,
      // then the lowest cost.
      const int32_t end = k1 > k0 ? int32_t(d2[arc[k1 - 1]]) : m2;
      if (m2 < escape_d2 || (m2 == escape_d2 && end < escape_end)) continue;
      double terms[3];
      Terms(i, r, tx, ty, terms);
      const double cost = wh * terms[0] + ws * terms[1] + wo * terms[2];
      if (m2 > escape_d2 || end > escape_end || cost <= escape_cost) {
        escape = i;
        escape_d2 = m2;
        escape_end = end;
        escape_cost = cost;
      }
    }
  }

  DwaDecision d;
  if (best >= 0) {
    d.sample = best;
    d.cost = best_cost;
    d.clearance_m = best_r;
    d.admissible = true;
  } else if (escape_ && escape >= 0) {
    d.sample = escape;
    d.cost = escape_cost;
    d.clearance_m = r_of_d2_[size_t(escape_d2)];
  } else {
    return d;  // the code's (0, 0)
  }
  d.v_mps = sample_v_[size_t(d.sample)];
  d.omega_rps = sample_omega_[size_t(d.sample)];
  if (config_.stuck_turn && std::fabs(d.v_mps) < kStuckSpeedMps) {
    d.omega_rps = -omega_max_;
    d.stuck_turn = true;
  }
  d.action[0] = robot_v_max_ > 0 ? float(std::clamp(d.v_mps / robot_v_max_, -1.0, 1.0)) : 0.f;
  d.action[1] =
      robot_omega_max_ > 0 ? float(std::clamp(d.omega_rps / robot_omega_max_, -1.0, 1.0)) : 0.f;
  return d;
}

int DwaPlanner::EgoTarget(const BatchEnv& env, int e, int progress, double* ex, double* ey) const {
  const RobotState& r = env.robot(e);
  const Waypoint* wp = env.waypoints(e);
  const int n = env.num_waypoints(e);
  const Waypoint goal = env.goal(e);
  // Index n stands for the goal.
  auto at = [&](int k) { return k < n ? wp[k] : goal; };
  auto dist = [&](int k) {
    const Waypoint p = at(k);
    return std::hypot(p.x - r.x, p.y - r.y);
  };
  int k = std::clamp(progress, 0, n);
  if (k < n && config_.target_lookahead_m > 0) {
    // The nearest waypoint of the window, then onward to the first one the lookahead away.
    const int end = std::min(n, k + config_.target_search_waypoints);
    double best = std::numeric_limits<double>::infinity();
    for (int j = k; j < end; ++j) {
      const double dj = dist(j);
      if (dj < best) {
        best = dj;
        k = j;
      }
    }
    while (k < n && dist(k) < config_.target_lookahead_m) ++k;
  }
  const Waypoint t = at(k);
  const double c = std::cos(r.yaw), s = std::sin(r.yaw);
  const double dx = t.x - r.x, dy = t.y - r.y;
  *ex = c * dx + s * dy;
  *ey = -s * dx + c * dy;
  return k;
}

void DwaPlanner::Act(BatchEnv& env, int threads, DwaDecision* decisions) {
  if (env.map_cells() != n_ || std::fabs(env.config().sensor.map_resolution_m - res_) > 1e-12)
    throw ConfigError("dwa: the env's ego maps differ from the planner's sensor config");
  if (threads <= 0) threads = env.config().env.threads;
  if (threads <= 0) threads = omp_get_max_threads();
  // Working memory, once per thread (never per step).
  if (int(scratch_.size()) < threads) {
    const size_t cells = size_t(n_) * n_;
    scratch_.resize(size_t(threads));
    for (DwaScratch& s : scratch_) {
      s.obstacle_row.resize(cells);
      s.obstacle_col.resize(cells);
      s.dist2.resize(cell_row_.size());
    }
  }
  if (int(progress_.size()) != env.num_envs()) progress_.assign(size_t(env.num_envs()), {});
  const size_t cells = size_t(n_) * n_;
  float* actions = env.actions();
  const uint8_t* done = env.done();
  const uint8_t* local = env.local_maps();
  const uint8_t* ped = env.ped_maps();
  const int num_envs = env.num_envs();
#pragma omp parallel for num_threads(threads) schedule(static)
  for (int e = 0; e < num_envs; ++e) {
    if (done[e]) continue;
    // Where along its path the robot had got to, carried over the waypoints the env dropped.
    Progress& pr = progress_[size_t(e)];
    const int remaining = env.num_waypoints(e);
    int from = 0;
    if (pr.serial == env.episode_serial(e)) {
      const int shifted = pr.index - (pr.remaining - remaining);
      const Waypoint* wp = env.waypoints(e);
      if (shifted >= 0 && shifted < remaining && wp[shifted].x == pr.x && wp[shifted].y == pr.y)
        from = shifted;
      else if (shifted == remaining && pr.index == pr.remaining)
        from = remaining;  // heading for the goal already
    }
    double tx, ty;
    const int k = EgoTarget(env, e, from, &tx, &ty);
    const Waypoint tw = k < remaining ? env.waypoints(e)[k] : env.goal(e);
    pr = {env.episode_serial(e), remaining, k, tw.x, tw.y};
    const DwaDecision d = Decide(local + size_t(e) * cells, ped + size_t(e) * cells, tx, ty,
                                 &scratch_[size_t(omp_get_thread_num())]);
    actions[2 * e] = d.action[0];
    actions[2 * e + 1] = d.action[1];
    if (decisions) decisions[e] = d;
  }
}

namespace {

class DwaLocalPolicy : public LocalPolicy {
 public:
  DwaLocalPolicy(const DwaConfig& dwa, const WorldConfig& world)
      : planner_(dwa, world.robot, world.sensor) {}
  void Act(BatchEnv& env, int64_t step) override { planner_.Act(env); }
  std::string name() const override { return "dwa"; }

 private:
  DwaPlanner planner_;
};

}  // namespace

std::unique_ptr<LocalPolicy> MakeDwaPolicy(const DwaConfig& dwa, const WorldConfig& world) {
  return std::make_unique<DwaLocalPolicy>(dwa, world);
}

}  // namespace socnav
