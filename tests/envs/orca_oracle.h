#pragma once
// The test oracle for the batched ORCA kernel: a plain scalar ORCA in the shape of RVO2's
// classes (a simulator owning agents and obstacles, std::vector everywhere, one agent at a time,
// brute-force neighbour search). Slow and obvious on purpose. Float arithmetic, as RVO2.
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <utility>
#include <vector>

namespace socnav::oracle {

struct Vector2 {
  float x = 0, y = 0;
  Vector2() = default;
  Vector2(float x_in, float y_in) : x(x_in), y(y_in) {}
  Vector2 operator-() const { return Vector2(-x, -y); }
  float operator*(const Vector2& o) const { return x * o.x + y * o.y; }  // dot product
  Vector2 operator*(float s) const { return Vector2(x * s, y * s); }
  Vector2 operator/(float s) const {
    const float inv = 1.0f / s;
    return Vector2(x * inv, y * inv);
  }
  Vector2 operator+(const Vector2& o) const { return Vector2(x + o.x, y + o.y); }
  Vector2 operator-(const Vector2& o) const { return Vector2(x - o.x, y - o.y); }
};
inline Vector2 operator*(float s, const Vector2& v) { return Vector2(s * v.x, s * v.y); }
inline float absSq(const Vector2& v) { return v * v; }
inline float abs(const Vector2& v) { return std::sqrt(v * v); }
inline float det(const Vector2& a, const Vector2& b) { return a.x * b.y - a.y * b.x; }
inline Vector2 normalize(const Vector2& v) { return v / abs(v); }
inline float sqr(float a) { return a * a; }
inline float leftOf(const Vector2& a, const Vector2& b, const Vector2& c) {
  return det(a - c, b - a);
}
inline float distSqPointLineSegment(const Vector2& a, const Vector2& b, const Vector2& c) {
  const float r = ((c - a) * (b - a)) / absSq(b - a);
  if (r < 0.0f) return absSq(c - a);
  if (r > 1.0f) return absSq(c - b);
  return absSq(c - (a + r * (b - a)));
}

constexpr float kEps = 0.00001f;

struct Line {
  Vector2 point, direction;
};

struct Obstacle {
  Vector2 point, unit_dir;
  bool convex = true;
  Obstacle* next = nullptr;
  Obstacle* prev = nullptr;
};

inline bool LinearProgram1(const std::vector<Line>& lines, size_t line_no, float radius,
                           const Vector2& opt, bool direction_opt, Vector2& result) {
  const float dot = lines[line_no].point * lines[line_no].direction;
  const float disc = sqr(dot) + sqr(radius) - absSq(lines[line_no].point);
  if (disc < 0.0f) return false;
  const float sq = std::sqrt(disc);
  float t_left = -dot - sq, t_right = -dot + sq;
  for (size_t i = 0; i < line_no; ++i) {
    const float den = det(lines[line_no].direction, lines[i].direction);
    const float num = det(lines[i].direction, lines[line_no].point - lines[i].point);
    if (std::fabs(den) <= kEps) {
      if (num < 0.0f) return false;
      continue;
    }
    const float t = num / den;
    if (den >= 0.0f)
      t_right = std::min(t_right, t);
    else
      t_left = std::max(t_left, t);
    if (t_left > t_right) return false;
  }
  if (direction_opt) {
    if (opt * lines[line_no].direction > 0.0f)
      result = lines[line_no].point + t_right * lines[line_no].direction;
    else
      result = lines[line_no].point + t_left * lines[line_no].direction;
  } else {
    const float t = lines[line_no].direction * (opt - lines[line_no].point);
    if (t < t_left)
      result = lines[line_no].point + t_left * lines[line_no].direction;
    else if (t > t_right)
      result = lines[line_no].point + t_right * lines[line_no].direction;
    else
      result = lines[line_no].point + t * lines[line_no].direction;
  }
  return true;
}

inline size_t LinearProgram2(const std::vector<Line>& lines, float radius, const Vector2& opt,
                             bool direction_opt, Vector2& result) {
  if (direction_opt)
    result = opt * radius;
  else if (absSq(opt) > sqr(radius))
    result = normalize(opt) * radius;
  else
    result = opt;
  for (size_t i = 0; i < lines.size(); ++i) {
    if (det(lines[i].direction, lines[i].point - result) > 0.0f) {
      const Vector2 temp = result;
      if (!LinearProgram1(lines, i, radius, opt, direction_opt, result)) {
        result = temp;
        return i;
      }
    }
  }
  return lines.size();
}

inline void LinearProgram3(const std::vector<Line>& lines, size_t num_obst, size_t begin,
                           float radius, Vector2& result) {
  float distance = 0.0f;
  for (size_t i = begin; i < lines.size(); ++i) {
    if (det(lines[i].direction, lines[i].point - result) > distance) {
      std::vector<Line> proj(lines.begin(), lines.begin() + num_obst);
      for (size_t j = num_obst; j < i; ++j) {
        Line line;
        const float d = det(lines[i].direction, lines[j].direction);
        if (std::fabs(d) <= kEps) {
          if (lines[i].direction * lines[j].direction > 0.0f) continue;
          line.point = 0.5f * (lines[i].point + lines[j].point);
        } else {
          line.point =
              lines[i].point +
              (det(lines[j].direction, lines[i].point - lines[j].point) / d) * lines[i].direction;
        }
        line.direction = normalize(lines[j].direction - lines[i].direction);
        proj.push_back(line);
      }
      const Vector2 temp = result;
      if (LinearProgram2(proj, radius, Vector2(-lines[i].direction.y, lines[i].direction.x), true,
                         result) < proj.size())
        result = temp;
      distance = det(lines[i].direction, lines[i].point - result);
    }
  }
}

struct Agent {
  Vector2 position, velocity, pref_velocity, new_velocity;
  float radius = 0.5f, max_speed = 0.5f;
  bool external = false;  // moved by the caller, seen by the others
};

class Simulator {
 public:
  float time_step = 0.1f, neighbor_dist = 5, time_horizon = 2, time_horizon_obst = 2;
  size_t max_neighbors = 10;
  bool revert_into_walls = false;
  std::vector<Agent> agents;
  std::vector<std::unique_ptr<Obstacle>> obstacles;
  // Optional test for the revert-into-walls variant.
  std::function<bool(float, float)> blocked;

  void AddObstacle(const std::vector<Vector2>& vertices) {
    if (vertices.size() < 2) return;
    const size_t first = obstacles.size();
    for (size_t i = 0; i < vertices.size(); ++i) {
      auto o = std::make_unique<Obstacle>();
      o->point = vertices[i];
      if (i != 0) {
        o->prev = obstacles.back().get();
        o->prev->next = o.get();
      }
      if (i == vertices.size() - 1) {
        o->next = obstacles[first].get();
        o->next->prev = o.get();
      }
      o->unit_dir = normalize(vertices[i == vertices.size() - 1 ? 0 : i + 1] - vertices[i]);
      if (vertices.size() == 2) {
        o->convex = true;
      } else {
        o->convex = leftOf(vertices[i == 0 ? vertices.size() - 1 : i - 1], vertices[i],
                           vertices[i == vertices.size() - 1 ? 0 : i + 1]) >= 0.0f;
      }
      obstacles.push_back(std::move(o));
    }
  }

  void DoStep() {
    for (Agent& a : agents)
      if (!a.external) a.new_velocity = ComputeNewVelocity(a);
    for (Agent& a : agents) {
      if (a.external) continue;
      a.velocity = a.new_velocity;
      const Vector2 next = a.position + a.velocity * time_step;
      if (revert_into_walls && blocked && blocked(next.x, next.y)) continue;
      a.position = next;
    }
  }

  Vector2 ComputeNewVelocity(const Agent& me) const {
    // Neighbours, brute force.
    std::vector<std::pair<float, const Obstacle*>> obstacle_neighbors;
    const float obst_range_sq = sqr(time_horizon_obst * me.max_speed + me.radius);
    for (const auto& o : obstacles) {
      if (leftOf(o->point, o->next->point, me.position) >= 0.0f) continue;
      const float d = distSqPointLineSegment(o->point, o->next->point, me.position);
      if (d < obst_range_sq) {
        obstacle_neighbors.push_back({d, o.get()});
        size_t i = obstacle_neighbors.size() - 1;
        while (i != 0 && d < obstacle_neighbors[i - 1].first) {
          obstacle_neighbors[i] = obstacle_neighbors[i - 1];
          --i;
        }
        obstacle_neighbors[i] = {d, o.get()};
      }
    }
    std::vector<std::pair<float, const Agent*>> agent_neighbors;
    float range_sq = sqr(neighbor_dist);
    if (max_neighbors > 0) {
      for (const Agent& other : agents) {
        if (&other == &me) continue;
        const float d = absSq(me.position - other.position);
        if (d < range_sq) {
          if (agent_neighbors.size() < max_neighbors) agent_neighbors.push_back({d, &other});
          size_t i = agent_neighbors.size() - 1;
          while (i != 0 && d < agent_neighbors[i - 1].first) {
            agent_neighbors[i] = agent_neighbors[i - 1];
            --i;
          }
          agent_neighbors[i] = {d, &other};
          if (agent_neighbors.size() == max_neighbors) range_sq = agent_neighbors.back().first;
        }
      }
    }

    std::vector<Line> lines;
    const float inv_th_obst = 1.0f / time_horizon_obst;
    const float radius = me.radius;
    const Vector2 position = me.position, velocity = me.velocity;
    for (const auto& [dist, first] : obstacle_neighbors) {
      const Obstacle* obstacle1 = first;
      const Obstacle* obstacle2 = obstacle1->next;
      const Vector2 rel1 = obstacle1->point - position;
      const Vector2 rel2 = obstacle2->point - position;
      bool covered = false;
      for (const Line& l : lines) {
        if (det(inv_th_obst * rel1 - l.point, l.direction) - inv_th_obst * radius >= -kEps &&
            det(inv_th_obst * rel2 - l.point, l.direction) - inv_th_obst * radius >= -kEps) {
          covered = true;
          break;
        }
      }
      if (covered) continue;
      const float dist_sq1 = absSq(rel1), dist_sq2 = absSq(rel2), radius_sq = sqr(radius);
      const Vector2 obstacle_vector = obstacle2->point - obstacle1->point;
      const float s = (-rel1 * obstacle_vector) / absSq(obstacle_vector);
      const float dist_sq_line = absSq(-rel1 - s * obstacle_vector);
      Line line;
      if (s < 0.0f && dist_sq1 <= radius_sq) {
        if (obstacle1->convex) {
          line.point = Vector2(0, 0);
          line.direction = normalize(Vector2(-rel1.y, rel1.x));
          lines.push_back(line);
        }
        continue;
      } else if (s > 1.0f && dist_sq2 <= radius_sq) {
        if (obstacle2->convex && det(rel2, obstacle2->unit_dir) >= 0.0f) {
          line.point = Vector2(0, 0);
          line.direction = normalize(Vector2(-rel2.y, rel2.x));
          lines.push_back(line);
        }
        continue;
      } else if (s >= 0.0f && s <= 1.0f && dist_sq_line <= radius_sq) {
        line.point = Vector2(0, 0);
        line.direction = -obstacle1->unit_dir;
        lines.push_back(line);
        continue;
      }
      Vector2 left_leg, right_leg;
      if (s < 0.0f && dist_sq_line <= radius_sq) {
        if (!obstacle1->convex) continue;
        obstacle2 = obstacle1;
        const float leg1 = std::sqrt(dist_sq1 - radius_sq);
        left_leg =
            Vector2(rel1.x * leg1 - rel1.y * radius, rel1.x * radius + rel1.y * leg1) / dist_sq1;
        right_leg =
            Vector2(rel1.x * leg1 + rel1.y * radius, -rel1.x * radius + rel1.y * leg1) / dist_sq1;
      } else if (s > 1.0f && dist_sq_line <= radius_sq) {
        if (!obstacle2->convex) continue;
        obstacle1 = obstacle2;
        const float leg2 = std::sqrt(dist_sq2 - radius_sq);
        left_leg =
            Vector2(rel2.x * leg2 - rel2.y * radius, rel2.x * radius + rel2.y * leg2) / dist_sq2;
        right_leg =
            Vector2(rel2.x * leg2 + rel2.y * radius, -rel2.x * radius + rel2.y * leg2) / dist_sq2;
      } else {
        if (obstacle1->convex) {
          const float leg1 = std::sqrt(dist_sq1 - radius_sq);
          left_leg =
              Vector2(rel1.x * leg1 - rel1.y * radius, rel1.x * radius + rel1.y * leg1) / dist_sq1;
        } else {
          left_leg = -obstacle1->unit_dir;
        }
        if (obstacle2->convex) {
          const float leg2 = std::sqrt(dist_sq2 - radius_sq);
          right_leg =
              Vector2(rel2.x * leg2 + rel2.y * radius, -rel2.x * radius + rel2.y * leg2) / dist_sq2;
        } else {
          right_leg = obstacle1->unit_dir;
        }
      }
      const Obstacle* left_neighbor = obstacle1->prev;
      bool left_foreign = false, right_foreign = false;
      if (obstacle1->convex && det(left_leg, -left_neighbor->unit_dir) >= 0.0f) {
        left_leg = -left_neighbor->unit_dir;
        left_foreign = true;
      }
      if (obstacle2->convex && det(right_leg, obstacle2->unit_dir) <= 0.0f) {
        right_leg = obstacle2->unit_dir;
        right_foreign = true;
      }
      const Vector2 left_cutoff = inv_th_obst * (obstacle1->point - position);
      const Vector2 right_cutoff = inv_th_obst * (obstacle2->point - position);
      const Vector2 cutoff_vec = right_cutoff - left_cutoff;
      const float t = obstacle1 == obstacle2
                          ? 0.5f
                          : ((velocity - left_cutoff) * cutoff_vec) / absSq(cutoff_vec);
      const float t_left = (velocity - left_cutoff) * left_leg;
      const float t_right = (velocity - right_cutoff) * right_leg;
      if ((t < 0.0f && t_left < 0.0f) ||
          (obstacle1 == obstacle2 && t_left < 0.0f && t_right < 0.0f)) {
        const Vector2 w = normalize(velocity - left_cutoff);
        line.direction = Vector2(w.y, -w.x);
        line.point = left_cutoff + radius * inv_th_obst * w;
        lines.push_back(line);
        continue;
      } else if (t > 1.0f && t_right < 0.0f) {
        const Vector2 w = normalize(velocity - right_cutoff);
        line.direction = Vector2(w.y, -w.x);
        line.point = right_cutoff + radius * inv_th_obst * w;
        lines.push_back(line);
        continue;
      }
      const float inf = std::numeric_limits<float>::infinity();
      const float d_cut = (t < 0.0f || t > 1.0f || obstacle1 == obstacle2)
                              ? inf
                              : absSq(velocity - (left_cutoff + t * cutoff_vec));
      const float d_left =
          t_left < 0.0f ? inf : absSq(velocity - (left_cutoff + t_left * left_leg));
      const float d_right =
          t_right < 0.0f ? inf : absSq(velocity - (right_cutoff + t_right * right_leg));
      if (d_cut <= d_left && d_cut <= d_right) {
        line.direction = -obstacle1->unit_dir;
        line.point =
            left_cutoff + radius * inv_th_obst * Vector2(-line.direction.y, line.direction.x);
        lines.push_back(line);
      } else if (d_left <= d_right) {
        if (left_foreign) continue;
        line.direction = left_leg;
        line.point =
            left_cutoff + radius * inv_th_obst * Vector2(-line.direction.y, line.direction.x);
        lines.push_back(line);
      } else {
        if (right_foreign) continue;
        line.direction = -right_leg;
        line.point =
            right_cutoff + radius * inv_th_obst * Vector2(-line.direction.y, line.direction.x);
        lines.push_back(line);
      }
    }
    const size_t num_obst_lines = lines.size();

    const float inv_th = 1.0f / time_horizon;
    for (const auto& [dist, other] : agent_neighbors) {
      const Vector2 rel_pos = other->position - position;
      const Vector2 rel_vel = velocity - other->velocity;
      const float dist_sq = absSq(rel_pos);
      const float comb = radius + other->radius;
      const float comb_sq = sqr(comb);
      Line line;
      Vector2 u;
      if (dist_sq > comb_sq) {
        const Vector2 w = rel_vel - inv_th * rel_pos;
        const float w_len_sq = absSq(w);
        const float dot1 = w * rel_pos;
        if (dot1 < 0.0f && sqr(dot1) > comb_sq * w_len_sq) {
          const float w_len = std::sqrt(w_len_sq);
          const Vector2 unit_w = w / w_len;
          line.direction = Vector2(unit_w.y, -unit_w.x);
          u = (comb * inv_th - w_len) * unit_w;
        } else {
          const float leg = std::sqrt(dist_sq - comb_sq);
          if (det(rel_pos, w) > 0.0f) {
            line.direction =
                Vector2(rel_pos.x * leg - rel_pos.y * comb, rel_pos.x * comb + rel_pos.y * leg) /
                dist_sq;
          } else {
            line.direction =
                -Vector2(rel_pos.x * leg + rel_pos.y * comb, -rel_pos.x * comb + rel_pos.y * leg) /
                dist_sq;
          }
          u = (rel_vel * line.direction) * line.direction - rel_vel;
        }
      } else {
        const float inv_ts = 1.0f / time_step;
        const Vector2 w = rel_vel - inv_ts * rel_pos;
        const float w_len = abs(w);
        const Vector2 unit_w = w / w_len;
        line.direction = Vector2(unit_w.y, -unit_w.x);
        u = (comb * inv_ts - w_len) * unit_w;
      }
      line.point = velocity + 0.5f * u;
      lines.push_back(line);
    }

    Vector2 result;
    const size_t fail = LinearProgram2(lines, me.max_speed, me.pref_velocity, false, result);
    if (fail < lines.size()) LinearProgram3(lines, num_obst_lines, fail, me.max_speed, result);
    return result;
  }
};

}  // namespace socnav::oracle

// Test scenarios shared by the ORCA and obstacle tests.
#include "core/rng.h"
#include "envs/grid.h"

namespace socnav::oracle {

// A walled room (12 x 9 m, 0.1 m cells, 0.3 m walls) with random interior blocks, a diagonal
// band (45-degree staircases), two cells touching diagonally and a patch of unknown cells.
inline OccupancyGrid MakeTestRooms(uint64_t seed, bool with_diagonal = true) {
  OccupancyGrid g(120, 90, 0.1, MapOrigin{-6.0, -4.5, 0.0}, Cell::kFree);
  Rng rng(seed, 31);
  for (int cy = 0; cy < g.height(); ++cy)
    for (int cx = 0; cx < g.width(); ++cx)
      if (cx < 3 || cy < 3 || cx >= g.width() - 3 || cy >= g.height() - 3)
        g.set(cx, cy, Cell::kOccupied);
  for (int b = 0; b < 6; ++b) {
    const int w = rng.Int(4, 16), h = rng.Int(4, 16);
    const int x0 = rng.Int(10, g.width() - 10 - w), y0 = rng.Int(10, g.height() - 10 - h);
    for (int cy = y0; cy < y0 + h; ++cy)
      for (int cx = x0; cx < x0 + w; ++cx) g.set(cx, cy, b == 5 ? Cell::kUnknown : Cell::kOccupied);
  }
  if (with_diagonal) {
    for (int cy = 20; cy < 45; ++cy)
      for (int cx = 0; cx < g.width(); ++cx)
        if (std::abs((cx - 70) - (cy - 20)) <= 1) g.set(cx, cy, Cell::kOccupied);
  }
  g.set(20, 70, Cell::kOccupied);
  g.set(21, 71, Cell::kOccupied);
  return g;
}

}  // namespace socnav::oracle
