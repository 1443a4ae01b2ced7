#include "envs/obstacles.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <set>

#include "core/rng.h"
#include "tests/envs/orca_oracle.h"

namespace socnav {
namespace {

int TotalWinding(const std::vector<Polygon2f>& polys, double x, double y) {
  int w = 0;
  for (const auto& p : polys) w += WindingNumber(p, x, y);
  return w;
}

float DistSqToSegment(const ObstacleSet& set, int k, float x, float y) {
  const auto& a = set.vertices[k];
  const auto& b = set.vertices[a.next];
  const double ex = b.x - a.x, ey = b.y - a.y;
  double r = ((x - a.x) * ex + (y - a.y) * ey) / (ex * ex + ey * ey);
  r = std::clamp(r, 0.0, 1.0);
  const double dx = x - (a.x + r * ex), dy = y - (a.y + r * ey);
  return float(dx * dx + dy * dy);
}

// A room with one block: exactly two loops, the room clockwise (its corners non-convex for the
// solid), the block counter-clockwise with four convex corners.
TEST(TraceGridOutlines, RoomWithOneBlock) {
  OccupancyGrid g(20, 16, 0.1, MapOrigin{1.0, 2.0, 0.0}, Cell::kFree);
  for (int cy = 0; cy < 16; ++cy)
    for (int cx = 0; cx < 20; ++cx)
      if (cx == 0 || cy == 0 || cx == 19 || cy == 15 || (cx >= 8 && cx < 11 && cy >= 6 && cy < 8))
        g.set(cx, cy, Cell::kOccupied);
  const auto polys = TraceGridOutlines(g);
  ASSERT_EQ(polys.size(), 2u);
  const ObstacleSet set = BuildObstacleSet(polys, 1.5f);
  int cw = 0, ccw = 0;
  for (int k = 0; k < set.num_polygons(); ++k) {
    const Polygon2f& p = polys[k];
    ASSERT_EQ(p.size(), 4u);
    const double area = SignedArea(p);
    for (int i = set.polygon_begin[k]; i < set.polygon_begin[k + 1]; ++i)
      EXPECT_EQ(set.vertices[i].convex, area > 0 ? 1 : 0);
    if (area < 0) {
      ++cw;
      EXPECT_NEAR(area, -1.8 * 1.4, 1e-5);  // the free interior, 18 x 14 cells
    } else {
      ++ccw;
      EXPECT_NEAR(area, 0.3 * 0.2, 1e-5);
    }
  }
  EXPECT_EQ(cw, 1);
  EXPECT_EQ(ccw, 1);
}

// Free-cell centres lie in free space (total winding -1: inside the clockwise boundary of their
// region and outside every solid); deep solid cells lie in solid space (winding 0).
TEST(TraceGridOutlines, SeparatesFreeFromOccupied) {
  for (uint64_t seed = 1; seed <= 4; ++seed) {
    const OccupancyGrid g = oracle::MakeTestRooms(seed);
    const auto polys = TraceGridOutlines(g);
    int boundary_edges = 0;
    for (int cy = 0; cy < g.height(); ++cy)
      for (int cx = 0; cx < g.width(); ++cx)
        if (g.IsFree(cx, cy))
          boundary_edges += !g.IsFree(cx + 1, cy) + !g.IsFree(cx - 1, cy) + !g.IsFree(cx, cy + 1) +
                            !g.IsFree(cx, cy - 1);
    size_t vertices = 0;
    for (const auto& p : polys) {
      EXPECT_GE(p.size(), 3u);
      vertices += p.size();
    }
    // Counts: the room, up to 6 blocks (they may merge), the diagonal band, the two touching
    // cells as separate squares; simplification keeps far fewer vertices than edges.
    EXPECT_GE(polys.size(), 4u);
    EXPECT_LE(polys.size(), 11u);
    EXPECT_LT(vertices * 4, size_t(boundary_edges));
    for (int cy = 0; cy < g.height(); ++cy) {
      for (int cx = 0; cx < g.width(); ++cx) {
        const double x = g.CellCenterX(cx), y = g.CellCenterY(cy);
        if (g.IsFree(cx, cy)) {
          ASSERT_EQ(TotalWinding(polys, x, y), -1)
              << "free cell " << cx << "," << cy << " seed " << seed;
        } else {
          bool deep = true;
          for (int dy = -1; dy <= 1; ++dy)
            for (int dx = -1; dx <= 1; ++dx) deep = deep && !g.IsFree(cx + dx, cy + dy);
          if (deep) ASSERT_EQ(TotalWinding(polys, x, y), 0) << "solid cell " << cx << "," << cy;
        }
      }
    }
    // Points anywhere in a free cell at least 0.045 m from its solid neighbours stay free.
    Rng rng(seed, 7);
    for (int n = 0; n < 5000; ++n) {
      const int cx = rng.Int(0, g.width() - 1), cy = rng.Int(0, g.height() - 1);
      if (!g.IsFree(cx, cy)) continue;
      const double fx = rng.Uniform(0.45, 0.55), fy = rng.Uniform(0.45, 0.55);
      const double x = g.origin().x + (cx + fx) * 0.1, y = g.origin().y + (cy + fy) * 0.1;
      ASSERT_EQ(TotalWinding(polys, x, y), -1);
    }
  }
}

// The 45-degree band collapses to a handful of vertices instead of a staircase.
TEST(TraceGridOutlines, DiagonalStaircaseIsSimplified) {
  OccupancyGrid g(60, 60, 0.1, MapOrigin{}, Cell::kFree);
  for (int c = 10; c < 50; ++c)
    for (int d = -1; d <= 1; ++d) g.set(c + d, c, Cell::kOccupied);
  const auto polys = TraceGridOutlines(g);
  // The map border (outside the grid counts as solid) and the band.
  ASSERT_EQ(polys.size(), 2u);
  const auto& band = SignedArea(polys[0]) > 0 ? polys[0] : polys[1];
  EXPECT_LE(band.size(), 12u);
  EXPECT_NEAR(SignedArea(band), 40 * 3 * 0.01, 40 * 0.01);
}

// Explicit polygons: RVO2's convexity (one reflex corner of an L), 2-vertex segments.
TEST(BuildObstacleSet, ConvexityAndLinks) {
  const std::vector<Polygon2f> polys = {
      {{0, 0}, {2, 0}, {2, 1}, {1, 1}, {1, 2}, {0, 2}},  // an L, counter-clockwise
      {{5, 5}, {6, 6}},                                  // a segment
      {{9, 9}},                                          // skipped
  };
  const ObstacleSet set = BuildObstacleSet(polys, 1.5f);
  ASSERT_EQ(set.num_polygons(), 2);
  ASSERT_EQ(set.num_segments(), 8);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(set.vertices[i].convex, i == 3 ? 0 : 1) << i;
  EXPECT_EQ(set.vertices[6].next, 7);
  EXPECT_EQ(set.vertices[7].next, 6);
  EXPECT_EQ(set.vertices[6].prev, 7);
  EXPECT_TRUE(set.vertices[6].convex && set.vertices[7].convex);
  EXPECT_NEAR(set.vertices[6].dir_x, std::sqrt(0.5f), 1e-6);
  EXPECT_NEAR(set.vertices[7].dir_y, -std::sqrt(0.5f), 1e-6);
  EXPECT_EQ(set.vertices[5].next, 0);
  EXPECT_EQ(set.vertices[0].prev, 5);
}

// The bucket index returns every segment within reach (a superset), ids ascending.
TEST(BuildObstacleSet, BucketsCoverTheReach) {
  const OccupancyGrid g = oracle::MakeTestRooms(3);
  const ObstacleSet set = BuildObstacleSetFromGrid(g, 1.5f);
  Rng rng(5);
  for (int n = 0; n < 3000; ++n) {
    const float x = float(rng.Uniform(-6.5, 6.5)), y = float(rng.Uniform(-5, 5));
    int count = 0;
    const int32_t* c = set.Candidates(x, y, &count);
    ASSERT_GE(count, 0);
    const std::set<int> cand(c, c + count);
    EXPECT_TRUE(std::is_sorted(c, c + count));
    for (int k = 0; k < set.num_segments(); ++k)
      if (DistSqToSegment(set, k, x, y) < 1.5f * 1.5f) ASSERT_TRUE(cand.count(k)) << k;
  }
  int count = 0;
  EXPECT_EQ(set.Candidates(100.0f, 0.0f, &count), nullptr);
  EXPECT_EQ(count, -1);
  EXPECT_TRUE(set.BlockedAt(-5.95f, 0.0f));  // in the outer wall
  EXPECT_TRUE(set.BlockedAt(100.0f, 0.0f));  // outside the grid
}

}  // namespace
}  // namespace socnav
