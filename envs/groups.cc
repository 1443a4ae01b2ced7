#include "envs/groups.h"

#include <algorithm>
#include <cmath>

namespace socnav {
namespace {

constexpr double kTwoPi = 6.283185307179586;

Vec2 TowardWithin(Vec2 p, Vec2 target, double time_s, double max_speed) {
  Vec2 v{(target.x - p.x) / time_s, (target.y - p.y) / time_s};
  const double s = std::sqrt(v.x * v.x + v.y * v.y);
  if (s > max_speed) v = {v.x * max_speed / s, v.y * max_speed / s};
  return v;
}

}  // namespace

void ComputeGroupCentres(const CrowdState& state, int env, const int8_t* group, GroupCentres* out) {
  const int cap = std::min(state.capacity(), kMaxCrowdSlots);
  for (int i = 0; i < cap; ++i) out->x[i] = out->y[i] = 0, out->size[i] = 0;
  for (int i = 0; i < cap; ++i) {
    const int s = state.Slot(env, i);
    if (group[i] < 0 || !state.active[s]) continue;
    out->x[group[i]] += state.px[s];
    out->y[group[i]] += state.py[s];
    ++out->size[group[i]];
  }
  for (int i = 0; i < cap; ++i)
    if (out->size[i] > 0) out->x[i] /= float(out->size[i]), out->y[i] /= float(out->size[i]);
}

Vec2 FormationVelocity(Vec2 p, Vec2 c, Vec2 e, int rank, int size, double spacing, double speed) {
  // Left of e is (-e.y, e.x); rank 0 is the rightmost place.
  const double lateral = (rank - 0.5 * (size - 1)) * spacing;
  // Ahead of the centre by the look-ahead plus half the group's length in single file: where a
  // corridor makes the group walk in file, its front member is that far ahead and keeps going;
  // only one further ahead than that slows for the others.
  const double ahead = speed * kFormationLookAheadS + 0.5 * (size - 1) * spacing;
  const Vec2 target{c.x + e.x * ahead - e.y * lateral, c.y + e.y * ahead + e.x * lateral};
  return TowardWithin(p, target, kFormationLookAheadS, speed);
}

int FormationRank(const CrowdState& state, int env, const int8_t* group, int i, Vec2 c, Vec2 e) {
  const auto lateral = [&](int j) {
    const int s = state.Slot(env, j);
    return -e.y * (state.px[s] - c.x) + e.x * (state.py[s] - c.y);
  };
  const double mine = lateral(i);
  int rank = 0;
  const int cap = std::min(state.capacity(), kMaxCrowdSlots);
  for (int j = 0; j < cap; ++j) {
    if (j == i || group[j] != group[i] || !state.active[state.Slot(env, j)]) continue;
    const double other = lateral(j);
    if (other < mine || (other == mine && j < i)) ++rank;
  }
  return rank;
}

Vec2 MemberFormationVelocity(const CrowdState& state, int env, const int8_t* group,
                             const GroupCentres& centres, int i, Vec2 e, double speed) {
  const int s = state.Slot(env, i), l = group[i];
  const Vec2 c{centres.x[l], centres.y[l]};
  return FormationVelocity({state.px[s], state.py[s]}, c, e,
                           FormationRank(state, env, group, i, c, e), centres.size[l],
                           FormationSpacing(state.radius[s]), speed);
}

Vec2 TalkVelocity(Vec2 p, Vec2 c, int rank, int size, double spacing, double speed) {
  const double r = std::max(0.5 * spacing, size * spacing / kTwoPi);
  double dx = p.x - c.x, dy = p.y - c.y;
  const double d = std::sqrt(dx * dx + dy * dy);
  if (d < 1e-3) {  // on the centre: its place by rank
    dx = std::cos(kTwoPi * rank / size), dy = std::sin(kTwoPi * rank / size);
  } else {
    dx /= d, dy /= d;
  }
  return TowardWithin(p, {c.x + dx * r, c.y + dy * r}, kFormationLookAheadS, 0.5 * speed);
}

int DrawGroupSize(Rng& rng, double lambda, int max_size, int left) {
  // Knuth's product of uniforms: fine for the small lambdas groups have.
  const double limit = std::exp(-lambda);
  int k = 0;
  for (double prod = rng.Uniform(); prod > limit && k < 1000; prod *= rng.Uniform()) ++k;
  return std::max(1, std::min({1 + k, max_size, left}));
}

}  // namespace socnav
