#include "envs/orca.h"

#include <omp.h>

#include <algorithm>
#include <cmath>
#include <limits>

namespace socnav {
namespace {

constexpr float kEpsilon = 0.00001f;  // RVO2's RVO_EPSILON

// Float 2-vectors with RVO2's operation order (a / s is a * (1 / s)), so that results match it.
struct V2 {
  float x, y;
};
inline V2 operator+(V2 a, V2 b) { return {a.x + b.x, a.y + b.y}; }
inline V2 operator-(V2 a, V2 b) { return {a.x - b.x, a.y - b.y}; }
inline V2 operator-(V2 a) { return {-a.x, -a.y}; }
inline V2 operator*(float s, V2 a) { return {a.x * s, a.y * s}; }
inline V2 operator*(V2 a, float s) { return {a.x * s, a.y * s}; }
inline V2 operator/(V2 a, float s) {
  const float inv = 1.0f / s;
  return {inv * a.x, inv * a.y};
}
inline float Dot(V2 a, V2 b) { return a.x * b.x + a.y * b.y; }
inline float Det(V2 a, V2 b) { return a.x * b.y - a.y * b.x; }
inline float AbsSq(V2 a) { return Dot(a, a); }
inline V2 Normalize(V2 a) { return a / std::sqrt(AbsSq(a)); }
inline float Sqr(float a) { return a * a; }
inline V2 Point(const OrcaLine& l) { return {l.px, l.py}; }
inline V2 Dir(const OrcaLine& l) { return {l.dx, l.dy}; }
inline OrcaLine MakeLine(V2 point, V2 dir) { return {point.x, point.y, dir.x, dir.y}; }

inline float DistSqPointSegment(V2 a, V2 b, V2 c) {
  const float r = Dot(c - a, b - a) / AbsSq(b - a);
  if (r < 0.0f) return AbsSq(c - a);
  if (r > 1.0f) return AbsSq(c - b);
  return AbsSq(c - (a + r * (b - a)));
}

// leftOf(a, b, c) = det(a - c, b - a): positive when c is left of the directed line a -> b.
inline float LeftOf(V2 a, V2 b, V2 c) { return Det(a - c, b - a); }

// LP1: the optimum on line `line_no` subject to lines [0, line_no) and the speed circle.
bool LinearProgram1(const OrcaLine* lines, int line_no, float radius, V2 opt, bool direction_opt,
                    V2* result) {
  const V2 p = Point(lines[line_no]), d = Dir(lines[line_no]);
  const float dot = Dot(p, d);
  const float discriminant = Sqr(dot) + Sqr(radius) - AbsSq(p);
  // The speed circle misses the line entirely.
  if (discriminant < 0.0f) return false;
  const float sqrt_disc = std::sqrt(discriminant);
  float t_left = -dot - sqrt_disc;
  float t_right = -dot + sqrt_disc;
  // Clip the feasible interval of the line by every earlier line.
  for (int i = 0; i < line_no; ++i) {
    const float denominator = Det(d, Dir(lines[i]));
    const float numerator = Det(Dir(lines[i]), p - Point(lines[i]));
    if (std::fabs(denominator) <= kEpsilon) {
      // (Almost) parallel: either everything or nothing of this line is feasible.
      if (numerator < 0.0f) return false;
      continue;
    }
    const float t = numerator / denominator;
    if (denominator >= 0.0f) {
      t_right = std::min(t_right, t);
    } else {
      t_left = std::max(t_left, t);
    }
    if (t_left > t_right) return false;
  }
  if (direction_opt) {
    // Extreme point in the optimisation direction.
    *result = Dot(opt, d) > 0.0f ? p + t_right * d : p + t_left * d;
  } else {
    // Closest point to the optimisation velocity.
    const float t = Dot(d, opt - p);
    if (t < t_left) {
      *result = p + t_left * d;
    } else if (t > t_right) {
      *result = p + t_right * d;
    } else {
      *result = p + t * d;
    }
  }
  return true;
}

// LP2: incremental 2-D program; returns the number of lines on success, else the failing line.
int LinearProgram2(const OrcaLine* lines, int num_lines, float radius, V2 opt, bool direction_opt,
                   V2* result) {
  if (direction_opt) {
    *result = opt * radius;
  } else if (AbsSq(opt) > Sqr(radius)) {
    *result = Normalize(opt) * radius;
  } else {
    *result = opt;
  }
  for (int i = 0; i < num_lines; ++i) {
    // Only a violated line moves the optimum.
    if (Det(Dir(lines[i]), Point(lines[i]) - *result) > 0.0f) {
      const V2 temp = *result;
      if (!LinearProgram1(lines, i, radius, opt, direction_opt, result)) {
        *result = temp;
        return i;
      }
    }
  }
  return num_lines;
}

// LP3: the infeasible case. Minimises the largest violation of the agent lines, keeping the
// obstacle lines [0, num_obst) hard. `proj` has room for num_lines lines.
void LinearProgram3(const OrcaLine* lines, int num_lines, int num_obst, int begin_line,
                    float radius, V2* result, OrcaLine* proj) {
  float distance = 0.0f;
  for (int i = begin_line; i < num_lines; ++i) {
    if (Det(Dir(lines[i]), Point(lines[i]) - *result) <= distance) continue;
    // The result violates line i by more than the current worst: re-solve on the bisectors.
    int n = 0;
    for (int j = 0; j < num_obst; ++j) proj[n++] = lines[j];
    const V2 pi = Point(lines[i]), di = Dir(lines[i]);
    for (int j = num_obst; j < i; ++j) {
      const V2 pj = Point(lines[j]), dj = Dir(lines[j]);
      V2 point;
      const float determinant = Det(di, dj);
      if (std::fabs(determinant) <= kEpsilon) {
        // Parallel lines: same direction adds nothing; opposite ones meet halfway.
        if (Dot(di, dj) > 0.0f) continue;
        point = 0.5f * (pi + pj);
      } else {
        point = pi + (Det(dj, pi - pj) / determinant) * di;
      }
      proj[n++] = MakeLine(point, Normalize(dj - di));
    }
    const V2 temp = *result;
    // Failure here is only floating-point noise: the old result is feasible by construction.
    if (LinearProgram2(proj, n, radius, V2{-di.y, di.x}, true, result) < n) *result = temp;
    distance = Det(di, pi - *result);
  }
}

// The tangents from the agent to the disc of `radius` (radius_sq its square) about a vertex at
// relative position r, |r|^2 = dist_sq > radius_sq: the left and right legs of the vertex's
// velocity obstacle, as unit vectors.
inline V2 LeftLeg(V2 r, float dist_sq, float radius, float radius_sq) {
  const float leg = std::sqrt(dist_sq - radius_sq);
  return V2{r.x * leg - r.y * radius, r.x * radius + r.y * leg} / dist_sq;
}
inline V2 RightLeg(V2 r, float dist_sq, float radius, float radius_sq) {
  const float leg = std::sqrt(dist_sq - radius_sq);
  return V2{r.x * leg + r.y * radius, -r.x * radius + r.y * leg} / dist_sq;
}

// The obstacle half-planes of one agent (RVO2's computeNewVelocity, first part).
int ObstacleLines(const ObstacleSet& set, const int32_t* neighbours, int num_neighbours,
                  V2 position, V2 velocity, float radius, float inv_time_horizon_obst,
                  OrcaLine* lines) {
  int num_lines = 0;
  const ObstacleVertex* verts = set.vertices.data();
  auto pos_of = [&](int k) { return V2{verts[k].x, verts[k].y}; };
  auto dir_of = [&](int k) { return V2{verts[k].dir_x, verts[k].dir_y}; };
  for (int n = 0; n < num_neighbours; ++n) {
    int obstacle1 = neighbours[n];
    int obstacle2 = verts[obstacle1].next;
    const V2 relative_position1 = pos_of(obstacle1) - position;
    const V2 relative_position2 = pos_of(obstacle2) - position;
    // Skip the segment when earlier lines already cover its velocity obstacle.
    bool already_covered = false;
    for (int j = 0; j < num_lines; ++j) {
      const V2 lp = Point(lines[j]), ld = Dir(lines[j]);
      if (Det(inv_time_horizon_obst * relative_position1 - lp, ld) -
                  inv_time_horizon_obst * radius >=
              -kEpsilon &&
          Det(inv_time_horizon_obst * relative_position2 - lp, ld) -
                  inv_time_horizon_obst * radius >=
              -kEpsilon) {
        already_covered = true;
        break;
      }
    }
    if (already_covered) continue;

    // Collisions with the vertices or the segment itself.
    const float dist_sq1 = AbsSq(relative_position1);
    const float dist_sq2 = AbsSq(relative_position2);
    const float radius_sq = Sqr(radius);
    const V2 obstacle_vector = pos_of(obstacle2) - pos_of(obstacle1);
    const float s = Dot(-relative_position1, obstacle_vector) / AbsSq(obstacle_vector);
    const float dist_sq_line = AbsSq(-relative_position1 - s * obstacle_vector);
    if (s < 0.0f && dist_sq1 <= radius_sq) {
      // Collision with the left vertex; ignored when it is non-convex.
      if (verts[obstacle1].convex)
        lines[num_lines++] =
            MakeLine({0.0f, 0.0f}, Normalize(V2{-relative_position1.y, relative_position1.x}));
      continue;
    }
    if (s > 1.0f && dist_sq2 <= radius_sq) {
      // Collision with the right vertex; ignored when non-convex or left to the next segment.
      if (verts[obstacle2].convex && Det(relative_position2, dir_of(obstacle2)) >= 0.0f)
        lines[num_lines++] =
            MakeLine({0.0f, 0.0f}, Normalize(V2{-relative_position2.y, relative_position2.x}));
      continue;
    }
    if (s >= 0.0f && s <= 1.0f && dist_sq_line <= radius_sq) {
      // Collision with the segment.
      lines[num_lines++] = MakeLine({0.0f, 0.0f}, -dir_of(obstacle1));
      continue;
    }

    // No collision: the legs. Viewed obliquely, both legs come from one vertex; at a
    // non-convex vertex the leg extends the cut-off line.
    V2 left_leg, right_leg;
    if (s < 0.0f && dist_sq_line <= radius_sq) {
      // The left vertex defines the velocity obstacle.
      if (!verts[obstacle1].convex) continue;
      obstacle2 = obstacle1;
      left_leg = LeftLeg(relative_position1, dist_sq1, radius, radius_sq);
      right_leg = RightLeg(relative_position1, dist_sq1, radius, radius_sq);
    } else if (s > 1.0f && dist_sq_line <= radius_sq) {
      // The right vertex defines the velocity obstacle.
      if (!verts[obstacle2].convex) continue;
      obstacle1 = obstacle2;
      left_leg = LeftLeg(relative_position2, dist_sq2, radius, radius_sq);
      right_leg = RightLeg(relative_position2, dist_sq2, radius, radius_sq);
    } else {
      // The usual case.
      left_leg = verts[obstacle1].convex ? LeftLeg(relative_position1, dist_sq1, radius, radius_sq)
                                         : -dir_of(obstacle1);
      right_leg = verts[obstacle2].convex
                      ? RightLeg(relative_position2, dist_sq2, radius, radius_sq)
                      : dir_of(obstacle1);
    }
    // A leg may not point into the neighbouring edge at a convex vertex: take that edge's
    // cut-off line instead ("foreign" leg; a velocity projected on it adds no constraint).
    const int left_neighbor = verts[obstacle1].prev;
    bool left_foreign = false, right_foreign = false;
    if (verts[obstacle1].convex && Det(left_leg, -dir_of(left_neighbor)) >= 0.0f) {
      left_leg = -dir_of(left_neighbor);
      left_foreign = true;
    }
    if (verts[obstacle2].convex && Det(right_leg, dir_of(obstacle2)) <= 0.0f) {
      right_leg = dir_of(obstacle2);
      right_foreign = true;
    }
    // Cut-off centres, and where the current velocity projects.
    const V2 left_cutoff = inv_time_horizon_obst * (pos_of(obstacle1) - position);
    const V2 right_cutoff = inv_time_horizon_obst * (pos_of(obstacle2) - position);
    const V2 cutoff_vec = right_cutoff - left_cutoff;
    const bool same = obstacle1 == obstacle2;
    const float t = same ? 0.5f : Dot(velocity - left_cutoff, cutoff_vec) / AbsSq(cutoff_vec);
    const float t_left = Dot(velocity - left_cutoff, left_leg);
    const float t_right = Dot(velocity - right_cutoff, right_leg);
    if ((t < 0.0f && t_left < 0.0f) || (same && t_left < 0.0f && t_right < 0.0f)) {
      // On the left cut-off circle.
      const V2 w = Normalize(velocity - left_cutoff);
      lines[num_lines++] =
          MakeLine(left_cutoff + radius * inv_time_horizon_obst * w, V2{w.y, -w.x});
      continue;
    }
    if (t > 1.0f && t_right < 0.0f) {
      // On the right cut-off circle.
      const V2 w = Normalize(velocity - right_cutoff);
      lines[num_lines++] =
          MakeLine(right_cutoff + radius * inv_time_horizon_obst * w, V2{w.y, -w.x});
      continue;
    }
    // Otherwise on the left leg, the right leg or the cut-off line, whichever is closest.
    constexpr float kInf = std::numeric_limits<float>::infinity();
    const float dist_sq_cutoff =
        (t < 0.0f || t > 1.0f || same) ? kInf : AbsSq(velocity - (left_cutoff + t * cutoff_vec));
    const float dist_sq_left =
        t_left < 0.0f ? kInf : AbsSq(velocity - (left_cutoff + t_left * left_leg));
    const float dist_sq_right =
        t_right < 0.0f ? kInf : AbsSq(velocity - (right_cutoff + t_right * right_leg));
    if (dist_sq_cutoff <= dist_sq_left && dist_sq_cutoff <= dist_sq_right) {
      const V2 d = -dir_of(obstacle1);
      lines[num_lines++] =
          MakeLine(left_cutoff + radius * inv_time_horizon_obst * V2{-d.y, d.x}, d);
    } else if (dist_sq_left <= dist_sq_right) {
      if (left_foreign) continue;
      const V2 d = left_leg;
      lines[num_lines++] =
          MakeLine(left_cutoff + radius * inv_time_horizon_obst * V2{-d.y, d.x}, d);
    } else {
      if (right_foreign) continue;
      const V2 d = -right_leg;
      lines[num_lines++] =
          MakeLine(right_cutoff + radius * inv_time_horizon_obst * V2{-d.y, d.x}, d);
    }
  }
  return num_lines;
}

}  // namespace

CrowdState::CrowdState(int num_envs, int capacity) : num_envs_(num_envs), capacity_(capacity) {
  const size_t n = size_t(num_envs) * capacity;
#define SOCNAV_ALLOC_FIELD(name) name.assign(n, 0);
  SOCNAV_CROWD_FLOAT_FIELDS(SOCNAV_ALLOC_FIELD)
  SOCNAV_CROWD_BYTE_FIELDS(SOCNAV_ALLOC_FIELD)
#undef SOCNAV_ALLOC_FIELD
  obstacle_set.assign(num_envs, -1);
  agent_pairs.assign(num_envs, 0);
  obstacle_pairs.assign(num_envs, 0);
}

void CrowdState::ClearEnv(int env) {
  const size_t b = size_t(env) * capacity_, e = b + capacity_;
#define SOCNAV_CLEAR_FIELD(name) std::fill(name.begin() + b, name.begin() + e, 0);
  SOCNAV_CROWD_FLOAT_FIELDS(SOCNAV_CLEAR_FIELD)
  SOCNAV_CROWD_BYTE_FIELDS(SOCNAV_CLEAR_FIELD)
#undef SOCNAV_CLEAR_FIELD
  agent_pairs[env] = obstacle_pairs[env] = 0;
}

void CrowdState::SetAgent(const OrcaConfig& config, int env, int i, float x, float y) {
  const int s = Slot(env, i);
  px[s] = x, py[s] = y;
  vx[s] = vy[s] = pref_vx[s] = pref_vy[s] = new_vx[s] = new_vy[s] = 0;
  radius[s] = float(config.radius);
  max_speed[s] = float(config.max_speed);
  active[s] = 1;
  external[s] = 0;
  reverted[s] = 0;
}

OrcaScratch::OrcaScratch(int capacity, int max_segments_in)
    : agent_dist_sq(capacity),
      agent_ids(capacity),
      obst_dist_sq(max_segments_in),
      obst_ids(max_segments_in),
      lines(max_segments_in + capacity),
      proj_lines(max_segments_in + capacity),
      max_segments(max_segments_in) {}

void OrcaScratch::Fit(int segments) {
  if (segments <= max_segments) return;
  const size_t capacity = agent_dist_sq.size();
  obst_dist_sq.resize(size_t(segments));
  obst_ids.resize(size_t(segments));
  lines.resize(size_t(segments) + capacity);
  proj_lines.resize(size_t(segments) + capacity);
  max_segments = segments;
}

OrcaWorkspace::OrcaWorkspace(const ObstacleSetTable& table, const CrowdState& state,
                             int num_threads) {
  if (num_threads <= 0) num_threads = omp_get_max_threads();
  scratch_.reserve(num_threads);
  for (int t = 0; t < num_threads; ++t)
    scratch_.emplace_back(state.capacity(), table.MaxSegments());
}

void OrcaComputeVelocities(const OrcaConfig& config, const ObstacleSetTable& table,
                           CrowdState& state, int env_begin, int env_end, OrcaScratch& scratch) {
  const int cap = state.capacity();
  const float neighbor_dist = float(config.neighbor_dist);
  const int max_neighbors = std::min(config.max_neighbors, cap);
  const float time_horizon_obst = float(config.time_horizon_obst);
  const float inv_time_horizon_obst = 1.0f / time_horizon_obst;
  const float inv_time_horizon = 1.0f / float(config.time_horizon);
  const float inv_time_step = 1.0f / float(config.dt);
  const float* px = state.px.data();
  const float* py = state.py.data();
  const float* vx = state.vx.data();
  const float* vy = state.vy.data();
  const float* rad = state.radius.data();
  const uint8_t* active = state.active.data();

  for (int env = env_begin; env < env_end; ++env) {
    const int base = env * cap;
    const ObstacleSet* set = config.wall_segments ? table.Get(state.obstacle_set[env]) : nullptr;
    if (set) scratch.Fit(set->num_segments());
    float* agent_d = scratch.agent_dist_sq.data();
    int32_t* agent_id = scratch.agent_ids.data();
    float* obst_d = scratch.obst_dist_sq.data();
    int32_t* obst_id = scratch.obst_ids.data();
    OrcaLine* lines = scratch.lines.data();
    int env_agent_pairs = 0, env_obstacle_pairs = 0;
    for (int i = 0; i < cap; ++i) {
      const int s = base + i;
      if (!active[s] || state.external[s]) continue;
      const V2 position{px[s], py[s]};
      const V2 velocity{vx[s], vy[s]};
      const float radius = rad[s];
      const float max_speed = state.max_speed[s];

      // Obstacle neighbours: faced segments within range, sorted by distance squared.
      int num_obst = 0;
      if (set) {
        const float range_sq = Sqr(time_horizon_obst * max_speed + radius);
        int count = 0;
        const int32_t* candidates = set->Candidates(position.x, position.y, &count);
        if (std::sqrt(range_sq) > set->reach_m + 5e-4f) count = -1;
        const int total = count < 0 ? set->num_segments() : count;
        const ObstacleVertex* verts = set->vertices.data();
        for (int c = 0; c < total; ++c) {
          const int k = count < 0 ? c : candidates[c];
          const V2 a{verts[k].x, verts[k].y};
          const V2 b{verts[verts[k].next].x, verts[verts[k].next].y};
          // Only a segment the agent is on the right of (its free side) can constrain it.
          if (LeftOf(a, b, position) >= 0.0f) continue;
          const float d = DistSqPointSegment(a, b, position);
          if (d >= range_sq) continue;
          int m = num_obst++;
          while (m != 0 && d < obst_d[m - 1]) {
            obst_d[m] = obst_d[m - 1];
            obst_id[m] = obst_id[m - 1];
            --m;
          }
          obst_d[m] = d;
          obst_id[m] = k;
        }
      }

      // Agent neighbours: the k nearest within neighbor_dist, RVO2's insertion.
      int num_agents = 0;
      if (max_neighbors > 0) {
        float range_sq = Sqr(neighbor_dist);
        for (int j = 0; j < cap; ++j) {
          const int o = base + j;
          if (j == i || !active[o]) continue;
          const float d = AbsSq(position - V2{px[o], py[o]});
          if (d >= range_sq) continue;
          if (num_agents < max_neighbors) ++num_agents;
          int m = num_agents - 1;
          while (m != 0 && d < agent_d[m - 1]) {
            agent_d[m] = agent_d[m - 1];
            agent_id[m] = agent_id[m - 1];
            --m;
          }
          agent_d[m] = d;
          agent_id[m] = o;
          if (num_agents == max_neighbors) range_sq = agent_d[num_agents - 1];
        }
      }

      // Obstacle half-planes first (they stay hard in LP3), then agent half-planes.
      const int num_obst_lines = num_obst
                                     ? ObstacleLines(*set, obst_id, num_obst, position, velocity,
                                                     radius, inv_time_horizon_obst, lines)
                                     : 0;
      int num_lines = num_obst_lines;
      for (int n = 0; n < num_agents; ++n) {
        const int o = agent_id[n];
        const V2 relative_position = V2{px[o], py[o]} - position;
        const V2 relative_velocity = velocity - V2{vx[o], vy[o]};
        const float dist_sq = AbsSq(relative_position);
        const float combined_radius = radius + rad[o];
        const float combined_radius_sq = Sqr(combined_radius);
        V2 direction, u;
        if (dist_sq > combined_radius_sq) {
          // No collision: project on the cut-off circle or on a leg, whichever is nearer.
          const V2 w = relative_velocity - inv_time_horizon * relative_position;
          const float w_length_sq = AbsSq(w);
          const float dot1 = Dot(w, relative_position);
          if (dot1 < 0.0f && Sqr(dot1) > combined_radius_sq * w_length_sq) {
            const float w_length = std::sqrt(w_length_sq);
            const V2 unit_w = w / w_length;
            direction = V2{unit_w.y, -unit_w.x};
            u = (combined_radius * inv_time_horizon - w_length) * unit_w;
          } else {
            const float leg = std::sqrt(dist_sq - combined_radius_sq);
            if (Det(relative_position, w) > 0.0f) {
              direction = V2{relative_position.x * leg - relative_position.y * combined_radius,
                             relative_position.x * combined_radius + relative_position.y * leg} /
                          dist_sq;
            } else {
              direction = -(V2{relative_position.x * leg + relative_position.y * combined_radius,
                               -relative_position.x * combined_radius + relative_position.y * leg} /
                            dist_sq);
            }
            u = Dot(relative_velocity, direction) * direction - relative_velocity;
          }
        } else {
          // Collision: project on the cut-off circle of one time step.
          const V2 w = relative_velocity - inv_time_step * relative_position;
          const float w_length = std::sqrt(AbsSq(w));
          const V2 unit_w = w / w_length;
          direction = V2{unit_w.y, -unit_w.x};
          u = (combined_radius * inv_time_step - w_length) * unit_w;
        }
        lines[num_lines++] = MakeLine(velocity + 0.5f * u, direction);
      }

      // Solve; fall back to LP3 when infeasible.
      V2 result{0.0f, 0.0f};
      const V2 pref{state.pref_vx[s], state.pref_vy[s]};
      const int line_fail = LinearProgram2(lines, num_lines, max_speed, pref, false, &result);
      if (line_fail < num_lines)
        LinearProgram3(lines, num_lines, num_obst_lines, line_fail, max_speed, &result,
                       scratch.proj_lines.data());
      state.new_vx[s] = result.x;
      state.new_vy[s] = result.y;
      env_agent_pairs += num_agents;
      env_obstacle_pairs += num_obst;
    }
    state.agent_pairs[env] = env_agent_pairs;
    state.obstacle_pairs[env] = env_obstacle_pairs;
  }
}

void OrcaCommit(const OrcaConfig& config, const ObstacleSetTable& table, CrowdState& state,
                int env_begin, int env_end) {
  const int cap = state.capacity();
  const float dt = float(config.dt);
  for (int env = env_begin; env < env_end; ++env) {
    const ObstacleSet* set =
        config.revert_into_walls ? table.Get(state.obstacle_set[env]) : nullptr;
    for (int s = env * cap; s < (env + 1) * cap; ++s) {
      if (!state.active[s] || state.external[s]) continue;
      state.vx[s] = state.new_vx[s];
      state.vy[s] = state.new_vy[s];
      const float nx = state.px[s] + state.vx[s] * dt;
      const float ny = state.py[s] + state.vy[s] * dt;
      // The paper's variant: a move that ends in a wall cell is undone (velocity kept).
      state.reverted[s] = set && set->BlockedAt(nx, ny);
      if (state.reverted[s]) continue;
      state.px[s] = nx;
      state.py[s] = ny;
    }
  }
}

void OrcaStep(const OrcaConfig& config, const ObstacleSetTable& table, CrowdState& state,
              OrcaWorkspace& workspace) {
  const int num_envs = state.num_envs();
  const int threads = std::max(1, std::min(workspace.num_threads(), num_envs));
  // Envs are independent: each thread computes then commits a contiguous block of them.
#pragma omp parallel num_threads(threads)
  {
    const int t = omp_get_thread_num();
    const int nt = omp_get_num_threads();
    const int begin = int(int64_t(num_envs) * t / nt);
    const int end = int(int64_t(num_envs) * (t + 1) / nt);
    OrcaComputeVelocities(config, table, state, begin, end, workspace.scratch(t));
    OrcaCommit(config, table, state, begin, end);
  }
}

}  // namespace socnav
