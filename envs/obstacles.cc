#include "envs/obstacles.h"

#include <cassert>
#include <cmath>
#include <limits>

namespace socnav {
namespace {

// Lattice directions of boundary edges: +x, +y, -x, -y (a left turn is d + 1).
constexpr int kDx[4] = {1, 0, -1, 0};
constexpr int kDy[4] = {0, 1, 0, -1};

struct Point2d {
  double x, y;
};

// One-sided Douglas-Peucker on the closed loop `pts` (corners, solid on the left): marks in
// `keep` the vertices that must stay so that no dropped vertex lies more than tol_free on the
// solid side of its chord (the boundary would move into free space) or more than tol_solid on
// the free side.
void SimplifyLoop(const std::vector<Point2d>& pts, double tol_free, double tol_solid,
                  std::vector<uint8_t>* keep) {
  const int n = int(pts.size());
  keep->assign(n, 0);
  // Anchor at vertex 0 and the vertex farthest from it; simplify both chains between them.
  int far = 1;
  double far_d = -1;
  for (int i = 1; i < n; ++i) {
    const double d = std::hypot(pts[i].x - pts[0].x, pts[i].y - pts[0].y);
    if (d > far_d) far_d = d, far = i;
  }
  (*keep)[0] = (*keep)[far] = 1;
  std::vector<std::pair<int, int>> stack = {{0, far}, {far, n}};  // chain ends, b may be n (= 0)
  while (!stack.empty()) {
    const auto [a, b] = stack.back();
    stack.pop_back();
    if (b - a < 2) continue;
    const Point2d& pa = pts[a];
    const Point2d& pb = pts[b % n];
    const double ex = pb.x - pa.x, ey = pb.y - pa.y;
    const double len = std::hypot(ex, ey);
    int worst = -1;
    double worst_ratio = 1.0;
    for (int k = a + 1; k < b; ++k) {
      const double vx = pts[k].x - pa.x, vy = pts[k].y - pa.y;
      // Signed distance, positive when the vertex is left of the chord (on the solid side).
      const double side = len > 0 ? (ex * vy - ey * vx) / len : std::hypot(vx, vy);
      const double ratio =
          side >= 0 ? side / std::max(tol_free, 1e-12) : -side / std::max(tol_solid, 1e-12);
      if (ratio > worst_ratio) worst_ratio = ratio, worst = k;
    }
    if (worst < 0) continue;
    (*keep)[worst] = 1;
    stack.push_back({a, worst});
    stack.push_back({worst, b});
  }
}

float DistSqPointSegment(float ax, float ay, float bx, float by, float px, float py) {
  const float ex = bx - ax, ey = by - ay;
  const float r = ((px - ax) * ex + (py - ay) * ey) / (ex * ex + ey * ey);
  if (r < 0.0f) return (px - ax) * (px - ax) + (py - ay) * (py - ay);
  if (r > 1.0f) return (px - bx) * (px - bx) + (py - by) * (py - by);
  const float qx = px - (ax + r * ex), qy = py - (ay + r * ey);
  return qx * qx + qy * qy;
}

}  // namespace

std::vector<Polygon2f> TraceGridOutlines(const OccupancyGrid& grid, const TraceOptions& options) {
  const int w = grid.width(), h = grid.height();
  const int vw = w + 1;
  // Directed boundary edges, solid on the left, as a 4-bit mask of outgoing directions per
  // lattice vertex (vertex (x, y) is the corner at x*res, y*res from the origin).
  std::vector<uint8_t> out(size_t(vw) * (h + 1), 0);
  auto solid = [&](int cx, int cy) { return !grid.IsFree(cx, cy); };
  auto vid = [&](int x, int y) { return size_t(y) * vw + x; };
  for (int cy = 0; cy < h; ++cy) {
    for (int cx = 0; cx < w; ++cx) {
      if (solid(cx, cy)) continue;
      if (solid(cx, cy - 1)) out[vid(cx + 1, cy)] |= 1 << 2;      // south: travel -x
      if (solid(cx, cy + 1)) out[vid(cx, cy + 1)] |= 1 << 0;      // north: travel +x
      if (solid(cx + 1, cy)) out[vid(cx + 1, cy + 1)] |= 1 << 3;  // east: travel -y
      if (solid(cx - 1, cy)) out[vid(cx, cy)] |= 1 << 1;          // west: travel +y
    }
  }
  const std::vector<uint8_t> all = out;
  // Chain edges into loops. At a vertex with two outgoing edges (two solids touching
  // diagonally) turn left, which wraps the same solid cell: the pairing is one-to-one, so every
  // loop closes on its first edge and the solids stay separate simple polygons.
  const double res = grid.resolution();
  const double ox = grid.origin().x, oy = grid.origin().y;
  std::vector<Polygon2f> polygons;
  std::vector<Point2d> corners;
  std::vector<uint8_t> keep;
  for (int y0 = 0; y0 <= h; ++y0) {
    for (int x0 = 0; x0 <= w; ++x0) {
      while (out[vid(x0, y0)]) {
        int d0 = 0;
        while (!(out[vid(x0, y0)] & (1 << d0))) ++d0;
        corners.clear();
        int x = x0, y = y0, d = d0;
        // The rule reads the original mask, so it pairs incoming with outgoing edges the same
        // way whatever has been used; the loop ends when it would take its first edge again.
        int incoming_at_start = -1;
        while (true) {
          out[vid(x, y)] &= uint8_t(~(1 << d));
          x += kDx[d];
          y += kDy[d];
          const uint8_t m = all[vid(x, y)];
          const int nd = (m & (1 << ((d + 1) & 3))) ? (d + 1) & 3
                         : (m & (1 << d))           ? d
                                                    : (d + 3) & 3;
          if (x == x0 && y == y0 && nd == d0) {
            incoming_at_start = d;
            break;
          }
          if (nd != d) corners.push_back({ox + x * res, oy + y * res});
          d = nd;
        }
        if (incoming_at_start != d0)
          corners.insert(corners.begin(), {ox + x0 * res, oy + y0 * res});
        // One-sided simplification; a loop that would fall below 3 vertices stays as traced.
        SimplifyLoop(corners, options.max_into_free_m, options.max_into_solid_m, &keep);
        Polygon2f poly;
        for (size_t i = 0; i < corners.size(); ++i)
          if (keep[i]) poly.push_back({float(corners[i].x), float(corners[i].y)});
        if (poly.size() < 3) {
          poly.clear();
          for (const auto& c : corners) poly.push_back({float(c.x), float(c.y)});
        }
        polygons.push_back(std::move(poly));
      }
    }
  }
  return polygons;
}

ObstacleSet BuildObstacleSet(const std::vector<Polygon2f>& polygons, float reach_m,
                             float bucket_m) {
  ObstacleSet set;
  set.reach_m = reach_m;
  set.bucket_m = bucket_m;
  set.polygon_begin.push_back(0);
  // RVO2's addObstacle: links, unit edge directions, convexity.
  for (const Polygon2f& poly : polygons) {
    const int n = int(poly.size());
    if (n < 2) continue;
    const int base = int(set.vertices.size());
    for (int i = 0; i < n; ++i) {
      const Point2f& p = poly[i];
      const Point2f& q = poly[(i + 1) % n];
      const Point2f& r = poly[(i + n - 1) % n];
      ObstacleVertex v;
      v.x = p.x;
      v.y = p.y;
      v.next = base + (i + 1) % n;
      v.prev = base + (i + n - 1) % n;
      const float ex = q.x - p.x, ey = q.y - p.y;
      // RVO2's normalize: v * (1 / |v|).
      const float inv_len = 1.0f / std::sqrt(ex * ex + ey * ey);
      v.dir_x = ex * inv_len;
      v.dir_y = ey * inv_len;
      // leftOf(prev, this, next) = det(prev - next, this - prev) >= 0.
      v.convex = n == 2 || ((r.x - q.x) * (p.y - r.y) - (r.y - q.y) * (p.x - r.x)) >= 0.0f;
      set.vertices.push_back(v);
    }
    set.polygon_begin.push_back(int(set.vertices.size()));
  }
  if (set.vertices.empty()) return set;
  // Bucket index over the vertices' bounding box grown by the reach.
  float lo_x = std::numeric_limits<float>::infinity(), lo_y = lo_x, hi_x = -lo_x, hi_y = -lo_x;
  for (const auto& v : set.vertices) {
    lo_x = std::min(lo_x, v.x), lo_y = std::min(lo_y, v.y);
    hi_x = std::max(hi_x, v.x), hi_y = std::max(hi_y, v.y);
  }
  set.x0 = lo_x - reach_m;
  set.y0 = lo_y - reach_m;
  set.buckets_x = std::max(1, int(std::ceil((hi_x - lo_x + 2 * reach_m) / bucket_m)));
  set.buckets_y = std::max(1, int(std::ceil((hi_y - lo_y + 2 * reach_m) / bucket_m)));
  const int nb = set.buckets_x * set.buckets_y;
  // A segment goes into every bucket whose centre is within reach + half a diagonal of it.
  const float slack = reach_m + 0.5f * std::sqrt(2.0f) * bucket_m + 1e-3f;
  std::vector<std::vector<int32_t>> lists(nb);
  for (int s = 0; s < set.num_segments(); ++s) {
    const ObstacleVertex& a = set.vertices[s];
    const ObstacleVertex& b = set.vertices[a.next];
    const int bx0 = std::max(0, int(std::floor((std::min(a.x, b.x) - slack - set.x0) / bucket_m)));
    const int by0 = std::max(0, int(std::floor((std::min(a.y, b.y) - slack - set.y0) / bucket_m)));
    const int bx1 = std::min(set.buckets_x - 1,
                             int(std::floor((std::max(a.x, b.x) + slack - set.x0) / bucket_m)));
    const int by1 = std::min(set.buckets_y - 1,
                             int(std::floor((std::max(a.y, b.y) + slack - set.y0) / bucket_m)));
    for (int by = by0; by <= by1; ++by) {
      for (int bx = bx0; bx <= bx1; ++bx) {
        const float cx = set.x0 + (bx + 0.5f) * bucket_m, cy = set.y0 + (by + 0.5f) * bucket_m;
        if (DistSqPointSegment(a.x, a.y, b.x, b.y, cx, cy) <= slack * slack)
          lists[by * set.buckets_x + bx].push_back(s);
      }
    }
  }
  set.bucket_begin.assign(nb + 1, 0);
  for (int i = 0; i < nb; ++i) {
    set.bucket_begin[i + 1] = set.bucket_begin[i] + int(lists[i].size());
    set.max_bucket_size = std::max(set.max_bucket_size, int(lists[i].size()));
  }
  set.bucket_items.reserve(set.bucket_begin[nb]);
  for (const auto& l : lists) set.bucket_items.insert(set.bucket_items.end(), l.begin(), l.end());
  return set;
}

ObstacleSet BuildObstacleSetFromGrid(const OccupancyGrid& grid, float reach_m,
                                     const TraceOptions& options) {
  ObstacleSet set = BuildObstacleSet(TraceGridOutlines(grid, options), reach_m);
  set.grid_width = grid.width();
  set.grid_height = grid.height();
  set.grid_res = float(grid.resolution());
  set.grid_x0 = float(grid.origin().x);
  set.grid_y0 = float(grid.origin().y);
  set.blocked.resize(grid.size());
  for (int i = 0; i < grid.size(); ++i) set.blocked[i] = grid.at(i) != Cell::kFree;
  return set;
}

std::vector<Polygon2f> ObstacleSet::Polygons() const {
  std::vector<Polygon2f> polys;
  for (int k = 0; k < num_polygons(); ++k) {
    Polygon2f p;
    for (int i = polygon_begin[k]; i < polygon_begin[k + 1]; ++i)
      p.push_back({vertices[i].x, vertices[i].y});
    polys.push_back(std::move(p));
  }
  return polys;
}

bool ObstacleSet::BlockedAt(float x, float y) const {
  if (blocked.empty()) return false;
  const int cx = int(std::floor((x - grid_x0) / grid_res));
  const int cy = int(std::floor((y - grid_y0) / grid_res));
  if (cx < 0 || cy < 0 || cx >= grid_width || cy >= grid_height) return true;
  return blocked[size_t(cy) * grid_width + cx] != 0;
}

const int32_t* ObstacleSet::Candidates(float x, float y, int* count) const {
  const float fx = (x - x0) / bucket_m, fy = (y - y0) / bucket_m;
  if (!(fx >= 0 && fy >= 0 && fx < float(buckets_x) && fy < float(buckets_y))) {
    *count = -1;
    return nullptr;
  }
  const int b = int(fy) * buckets_x + int(fx);
  *count = bucket_begin[b + 1] - bucket_begin[b];
  return bucket_items.data() + bucket_begin[b];
}

double SignedArea(const Polygon2f& polygon) {
  double a = 0;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const Point2f& p = polygon[i];
    const Point2f& q = polygon[(i + 1) % n];
    a += double(p.x) * q.y - double(q.x) * p.y;
  }
  return 0.5 * a;
}

int WindingNumber(const Polygon2f& polygon, double x, double y) {
  int wn = 0;
  const size_t n = polygon.size();
  for (size_t i = 0; i < n; ++i) {
    const double ax = polygon[i].x, ay = polygon[i].y;
    const double bx = polygon[(i + 1) % n].x, by = polygon[(i + 1) % n].y;
    const double side = (bx - ax) * (y - ay) - (x - ax) * (by - ay);
    if (ay <= y) {
      if (by > y && side > 0) ++wn;
    } else {
      if (by <= y && side < 0) --wn;
    }
  }
  return wn;
}

}  // namespace socnav
