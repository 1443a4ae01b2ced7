#pragma once
// Static obstacles for ORCA: polygons traced from an occupancy grid (or given explicitly), with
// RVO2's per-vertex data, and a bucket index for the neighbour query. Built once per map and
// shared read-only by every env on that map.
//
// Conventions (RVO2's): a polygon lists the vertices of a solid counter-clockwise, so the solid
// is on the left of each edge and free space on its right. A room's boundary around free space is
// then clockwise. A two-vertex polygon is a line segment, seen from both sides. Vertex k of the
// set is also "segment k", the edge from vertex k to vertex next[k].
#include <algorithm>
#include <cstdint>
#include <memory>
#include <vector>

#include "envs/grid.h"

namespace socnav {

struct Point2f {
  float x = 0, y = 0;
};
using Polygon2f = std::vector<Point2f>;

// One obstacle vertex, as RVO2's Obstacle: position, the unit direction of the edge leaving it,
// whether the solid's corner at it is convex, and its neighbours along the polygon.
struct ObstacleVertex {
  float x = 0, y = 0;
  float dir_x = 0, dir_y = 0;
  int32_t next = 0, prev = 0;
  uint8_t convex = 1;
};

// Options for tracing a grid's outlines. The simplified outline stays within `max_into_free_m` of
// the cell boundary on the free side (so free-cell centres, 0.05 m in at 0.1 m cells, stay free)
// and within `max_into_solid_m` on the solid side (so 45-degree staircases become one line).
struct TraceOptions {
  float max_into_free_m = 0.04f;
  float max_into_solid_m = 0.08f;
};

// The outlines of the non-free regions (occupied, unknown, and everything outside the grid) of
// `grid`: boundaries between free and non-free cells chained into closed loops (at a vertex where
// two solid cells touch diagonally the loops stay separate), collinear runs merged, then
// simplified by a one-sided Douglas-Peucker (see TraceOptions). Oriented as RVO2 expects: solid
// on the left. Each loop has at least 3 vertices.
std::vector<Polygon2f> TraceGridOutlines(const OccupancyGrid& grid,
                                         const TraceOptions& options = {});

// The read-only obstacle data of one map.
struct ObstacleSet {
  std::vector<ObstacleVertex> vertices;
  std::vector<int32_t>
      polygon_begin;  // polygon k is vertices [polygon_begin[k], polygon_begin[k+1])

  // Bucket index: bucket (bx, by) covers [x0 + bx*bucket_m, +bucket_m) x [y0 + by*bucket_m, ...)
  // and lists (ascending) every segment that comes within reach_m of some point of it, so a
  // query of radius <= reach_m from a point inside the grid only needs that point's bucket.
  float reach_m = 0;
  float bucket_m = 0.5f;
  float x0 = 0, y0 = 0;
  int buckets_x = 0, buckets_y = 0;
  std::vector<int32_t> bucket_begin;  // size buckets_x * buckets_y + 1
  std::vector<int32_t> bucket_items;
  int max_bucket_size = 0;

  // Optional blocked-cell mask for the "revert moves into walls" variant: 1 = not free.
  // Empty when the set was not built from a grid (nothing is blocked then).
  int grid_width = 0, grid_height = 0;
  float grid_res = 0.1f, grid_x0 = 0, grid_y0 = 0;
  std::vector<uint8_t> blocked;

  int num_polygons() const { return int(polygon_begin.size()) - 1; }
  int num_segments() const { return int(vertices.size()); }
  // The polygons back as vertex lists (for the test oracle and for export).
  std::vector<Polygon2f> Polygons() const;
  // True when the point lies in a non-free cell of the attached grid (false without one).
  bool BlockedAt(float x, float y) const;
  // Segments (ids ascending) that may lie within reach of (x, y): one bucket's list, or nullptr
  // with *count = -1 when the point is outside the index (then test every segment).
  const int32_t* Candidates(float x, float y, int* count) const;
};

// Builds the set from polygons (counter-clockwise around solids; 2 vertices = a segment; polygons
// with fewer than 2 vertices are skipped). Convexity as RVO2: a 2-vertex obstacle is convex, else
// vertex i is convex when leftOf(prev, i, next) >= 0. `reach_m` is the largest neighbour range any
// agent will query: (time_horizon_obst * max_speed + radius).
ObstacleSet BuildObstacleSet(const std::vector<Polygon2f>& polygons, float reach_m,
                             float bucket_m = 0.5f);

// Traces `grid` and builds its set, attaching the blocked-cell mask.
ObstacleSet BuildObstacleSetFromGrid(const OccupancyGrid& grid, float reach_m,
                                     const TraceOptions& options = {});

// The per-map obstacle sets that a batch of envs refers to by index (CrowdState::obstacle_set).
class ObstacleSetTable {
 public:
  int Add(std::shared_ptr<const ObstacleSet> set) {
    sets_.push_back(std::move(set));
    return int(sets_.size()) - 1;
  }
  // Set `id` becomes `set` (an env slot's layout, rebuilt at reset). Only the env on that id
  // may be stepping meanwhile: other ids are untouched.
  void Replace(int id, std::shared_ptr<const ObstacleSet> set) {
    sets_.at(size_t(id)) = std::move(set);
  }
  int size() const { return int(sets_.size()); }
  const ObstacleSet* Get(int id) const {
    return id >= 0 && id < int(sets_.size()) ? sets_[id].get() : nullptr;
  }
  // The most segments any set has: the size ORCA's per-thread scratch starts with (it grows for
  // a larger set added later).
  int MaxSegments() const {
    int m = 0;
    for (const auto& s : sets_)
      if (s) m = std::max(m, s->num_segments());
    return m;
  }

 private:
  std::vector<std::shared_ptr<const ObstacleSet>> sets_;
};

// Signed area (positive = counter-clockwise) and winding number of a polygon, for tests and checks.
double SignedArea(const Polygon2f& polygon);
int WindingNumber(const Polygon2f& polygon, double x, double y);

}  // namespace socnav
