#include "envs/sfm.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "envs/groups.h"

namespace socnav {
SfmFactors SfmPresetFactors(const std::string& preset) {
  if (preset == "pedsim") return {1.0, 2.1, 10.0, 0.8, 3.0, 2.0, 1.0};
  if (preset == "lightsfm") return {2.0, 2.1, 10.0, 0.2, 3.0, 2.0, 1.0};
  if (preset == "pysocialforce") return {1.0, 5.1, 10.0, 0.2, 4.0, 3.0, 1.0};
  throw ConfigError("config: sfm.preset: '" + preset +
                    "' is not one of: pedsim, lightsfm, pysocialforce");
}

Vec2 SfmDesiredForce(const SfmConfig& c, const SfmFactors& f, Vec2 v, Vec2 v_pref) {
  return {f.desired * (v_pref.x - v.x) / c.tau_s, f.desired * (v_pref.y - v.y) / c.tau_s};
}

Vec2 SfmSocialForce(const SfmConfig& c, const SfmFactors& f, Vec2 pi, Vec2 vi, Vec2 pj, Vec2 vj) {
  const Vec2 diff{pi.x - pj.x, pi.y - pj.y};
  const double d = std::sqrt(diff.x * diff.x + diff.y * diff.y);
  if (d < 1e-9) return {};
  const Vec2 e{diff.x / d, diff.y / d};
  const Vec2 D{c.lambda * (vj.x - vi.x) + e.x, c.lambda * (vj.y - vi.y) + e.y};
  const double dl = std::sqrt(D.x * D.x + D.y * D.y);
  if (dl < 1e-9) return {};
  const Vec2 t{D.x / dl, D.y / dl};
  // The signed angle from e to t, in (-pi, pi], with one atan2 (the hot path of the model).
  const double theta = std::atan2(e.x * t.y - e.y * t.x, e.x * t.x + e.y * t.y);
  const double B = c.gamma * dl;
  const double base = std::exp(-d / B), bt2 = (B * theta) * (B * theta);
  const double along = base * std::exp(-c.n_prime * c.n_prime * bt2);
  const double sign = theta > 0 ? 1.0 : theta < 0 ? -1.0 : 0.0;
  const double side = -sign * base * std::exp(-c.n * c.n * bt2);
  // left(t) = (-t.y, t.x)
  return {f.social * (along * t.x - side * t.y), f.social * (along * t.y + side * t.x)};
}

Vec2 SfmObstacleForce(const SfmFactors& f, Vec2 p, double radius, Vec2 a, Vec2 b) {
  const Vec2 ab{b.x - a.x, b.y - a.y};
  const double len2 = ab.x * ab.x + ab.y * ab.y;
  double s = len2 > 0 ? ((p.x - a.x) * ab.x + (p.y - a.y) * ab.y) / len2 : 0.0;
  s = std::clamp(s, 0.0, 1.0);
  const Vec2 diff{p.x - (a.x + s * ab.x), p.y - (a.y + s * ab.y)};
  const double dist = std::sqrt(diff.x * diff.x + diff.y * diff.y);
  if (dist < 1e-9) return {};
  const double mag = f.obstacle * std::exp(-(dist - radius) / f.obstacle_sigma_m);
  return {mag * diff.x / dist, mag * diff.y / dist};
}

namespace {
// sqrt, not std::hypot: these run per member and step, and hypot's overflow care costs.
double Norm(double x, double y) { return std::sqrt(x * x + y * y); }
}  // namespace

Vec2 SfmGroupGazeForce(const SfmFactors& f, Vec2 p, Vec2 v, Vec2 c) {
  const double dx = c.x - p.x, dy = c.y - p.y, dot = v.x * dx + v.y * dy;
  // The centre within 90 degrees of the walking direction: in view (the common case).
  static_assert(kGroupGazeHalfAngle == 1.5707963267948966);
  if (dot >= 0) return {};
  const double speed = Norm(v.x, v.y), d = Norm(dx, dy);
  if (speed < 1e-9 || d < 1e-9) return {};
  const double cosine = std::clamp(dot / (speed * d), -1.0, 1.0);
  const double alpha = std::max(0.0, std::acos(cosine) - kGroupGazeHalfAngle);
  return {-f.group_gaze * alpha * v.x, -f.group_gaze * alpha * v.y};
}

Vec2 SfmGroupCoherenceForce(const SfmFactors& f, Vec2 p, Vec2 c, int size) {
  const double dx = c.x - p.x, dy = c.y - p.y, d = Norm(dx, dy);
  if (d <= 0.5 * (size - 1) || d < 1e-9) return {};
  return {f.group_coherence * dx / d, f.group_coherence * dy / d};
}

Vec2 SfmGroupRepulsionForce(const SfmFactors& f, Vec2 p, double r, Vec2 pk, double rk) {
  const double dx = p.x - pk.x, dy = p.y - pk.y, reach = r + rk + kGroupRepulsionGapM;
  if (dx * dx + dy * dy >= reach * reach) return {};
  const double d = Norm(dx, dy);
  if (d < 1e-9) return {};
  return {f.group_repulsion * dx / d, f.group_repulsion * dy / d};
}

void SfmComputeVelocities(const SfmConfig& config, const SfmFactors& f, const OrcaConfig& orca,
                          const ObstacleSetTable& table, CrowdState& state, int env,
                          const uint8_t* use_sfm, const int8_t* group) {
  const ObstacleSet* set = table.Get(state.obstacle_set[env]);
  const double dt = orca.dt, vmax = orca.max_speed,
               reach2 = config.neighbor_dist_m * config.neighbor_dist_m;
  const int cap = state.capacity();
  GroupCentres centres;
  if (group) ComputeGroupCentres(state, env, group, &centres);
  // Every active agent that is not driven from outside (BatchEnv's robot, slot 0, is external
  // or inactive).
  for (int i = 0; i < cap; ++i) {
    const int s = state.Slot(env, i);
    if (!state.active[s] || state.external[s] || (use_sfm && !use_sfm[i])) continue;
    const Vec2 p{state.px[s], state.py[s]}, v{state.vx[s], state.vy[s]};
    Vec2 force = SfmDesiredForce(config, f, v, {state.pref_vx[s], state.pref_vy[s]});
    // Other agents: pedestrians and, when it is an active agent (cooperative), the robot.
    for (int j = 0; j < cap; ++j) {
      const int o = state.Slot(env, j);
      if (j == i || !state.active[o]) continue;
      const double dx = state.px[o] - p.x, dy = state.py[o] - p.y;
      if (dx * dx + dy * dy > reach2) continue;
      const Vec2 fs =
          SfmSocialForce(config, f, p, v, {state.px[o], state.py[o]}, {state.vx[o], state.vy[o]});
      force.x += fs.x, force.y += fs.y;
    }
    if (group && group[i] >= 0 && centres.size[group[i]] > 1) {
      const Vec2 c{centres.x[group[i]], centres.y[group[i]]};
      const Vec2 fg = SfmGroupGazeForce(f, p, v, c);
      const Vec2 fc = SfmGroupCoherenceForce(f, p, c, centres.size[group[i]]);
      force.x += fg.x + fc.x, force.y += fg.y + fc.y;
      for (int j = 0; j < cap; ++j) {
        const int o = state.Slot(env, j);
        if (j == i || group[j] != group[i] || !state.active[o]) continue;
        const Vec2 fr = SfmGroupRepulsionForce(f, p, state.radius[s], {state.px[o], state.py[o]},
                                               state.radius[o]);
        force.x += fr.x, force.y += fr.y;
      }
    }
    // Walls: the segments the obstacle index lists near p (every segment outside the index).
    if (set) {
      int count = 0;
      const int32_t* ids = set->Candidates(float(p.x), float(p.y), &count);
      const int n = count < 0 ? set->num_segments() : count;
      for (int k = 0; k < n; ++k) {
        const ObstacleVertex& a = set->vertices[size_t(count < 0 ? k : ids[k])];
        const ObstacleVertex& b = set->vertices[size_t(a.next)];
        const Vec2 fo = SfmObstacleForce(f, p, state.radius[s], {a.x, a.y}, {b.x, b.y});
        force.x += fo.x, force.y += fo.y;
      }
    }
    Vec2 nv{v.x + force.x * dt, v.y + force.y * dt};
    const double speed = std::sqrt(nv.x * nv.x + nv.y * nv.y);
    if (speed > vmax) nv = {nv.x * vmax / speed, nv.y * vmax / speed};
    // Never into a wall cell (tested as OrcaCommit will move, in float): drop the move, or the
    // part of it that crosses into one.
    const float fdt = float(dt);
    auto blocked = [&](double vx, double vy) {
      return set && set->BlockedAt(state.px[s] + float(vx) * fdt, state.py[s] + float(vy) * fdt);
    };
    if (blocked(nv.x, nv.y)) {
      if (!blocked(nv.x, 0))
        nv.y = 0;
      else if (!blocked(0, nv.y))
        nv.x = 0;
      else
        nv = {};
    }
    state.new_vx[s] = float(nv.x);
    state.new_vy[s] = float(nv.y);
  }
}

}  // namespace socnav
