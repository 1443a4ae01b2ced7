#include "envs/grid_ops.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "core/rng.h"

namespace socnav {
namespace {

// Random grid with roughly `density` occupied cells.
OccupancyGrid RandomGrid(Rng& rng, int w, int h, double density, double res = 0.1) {
  OccupancyGrid g(w, h, res, MapOrigin{}, Cell::kFree);
  for (int cy = 0; cy < h; ++cy)
    for (int cx = 0; cx < w; ++cx) {
      const double u = rng.Uniform();
      if (u < density) g.set(cx, cy, u < density * 0.8 ? Cell::kOccupied : Cell::kUnknown);
    }
  return g;
}

std::vector<uint8_t> NonFree(const OccupancyGrid& g) {
  std::vector<uint8_t> m(g.size());
  for (int i = 0; i < g.size(); ++i) m[i] = g.at(i) != Cell::kFree;
  return m;
}

TEST(DistanceTransform, MatchesBruteForceOnRandomGrids) {
  Rng rng(11);
  for (int trial = 0; trial < 60; ++trial) {
    const int w = rng.Int(1, 40), h = rng.Int(1, 40);
    const double density = std::vector<double>{0.0, 0.002, 0.02, 0.2, 0.7, 1.0}[trial % 6];
    const OccupancyGrid g = RandomGrid(rng, w, h, density);
    const std::vector<uint8_t> src = NonFree(g);
    const std::vector<float> d = DistanceTransformCells(w, h, src);
    const std::vector<double> d2 = SquaredDistanceTransformCells(w, h, src);
    for (int cy = 0; cy < h; ++cy) {
      for (int cx = 0; cx < w; ++cx) {
        double best = std::numeric_limits<double>::infinity();
        for (int sy = 0; sy < h; ++sy)
          for (int sx = 0; sx < w; ++sx)
            if (src[sy * w + sx])
              best = std::min(best, double((sx - cx) * (sx - cx) + (sy - cy) * (sy - cy)));
        const int i = cy * w + cx;
        ASSERT_EQ(d2[i], best) << "trial " << trial << " cell " << cx << "," << cy;
        if (std::isinf(best)) {
          ASSERT_TRUE(std::isinf(d[i]));
        } else {
          ASSERT_NEAR(d[i], std::sqrt(best), 1e-4);
        }
      }
    }
  }
}

TEST(DistanceTransform, ObstacleDistanceInMetres) {
  OccupancyGrid g(7, 5, 0.05, MapOrigin{}, Cell::kFree);
  g.set(0, 0, Cell::kOccupied);
  const std::vector<float> d = ObstacleDistanceM(g);
  EXPECT_FLOAT_EQ(d[g.Index(0, 0)], 0.0f);
  EXPECT_FLOAT_EQ(d[g.Index(3, 4)], 0.25f);  // 3-4-5 triangle, 5 cells of 0.05 m
}

// Reference inflation: a free cell stays free when no non-free cell centre is within radius.
std::vector<uint8_t> BruteInflate(const OccupancyGrid& g, double radius_m) {
  const double r = radius_m / g.resolution() + 1e-6;
  std::vector<uint8_t> out(g.size());
  for (int cy = 0; cy < g.height(); ++cy)
    for (int cx = 0; cx < g.width(); ++cx) {
      bool ok = g.at(cx, cy) == Cell::kFree;
      for (int sy = 0; sy < g.height() && ok; ++sy)
        for (int sx = 0; sx < g.width() && ok; ++sx)
          if (g.at(sx, sy) != Cell::kFree && std::hypot(sx - cx, sy - cy) <= r) ok = false;
      out[g.Index(cx, cy)] = ok;
    }
  return out;
}

TEST(Inflation, MatchesBruteForceOnRandomGrids) {
  Rng rng(5);
  const double radii[] = {0.0, 0.1, 0.15, 0.2, 0.25, 0.3, 0.45, 0.5, 1.0};
  for (int trial = 0; trial < 45; ++trial) {
    const int w = rng.Int(1, 35), h = rng.Int(1, 35);
    const double res = trial % 3 == 0 ? 0.05 : 0.1;
    const OccupancyGrid g =
        RandomGrid(rng, w, h, std::vector<double>{0.01, 0.05, 0.3}[trial % 3], res);
    const double radius = radii[trial % 9];
    ASSERT_EQ(InflatedFreeMask(g, radius), BruteInflate(g, radius))
        << "trial " << trial << " radius " << radius << " res " << res;
  }
}

TEST(NearSource, EqualsTheDistanceTransformUnderTheLimit) {
  Rng rng(11);
  const double limits[] = {0.0, 1.0, 2.0, 6.25 + 1e-6, 12.0, 30.25, 90.0, 1e4};
  for (int trial = 0; trial < 64; ++trial) {
    const int w = rng.Int(1, 40), h = rng.Int(1, 40);
    const double density = std::vector<double>{0.0, 0.005, 0.05, 0.4}[trial % 4];
    std::vector<uint8_t> source(size_t(w) * h);
    for (auto& c : source) c = rng.Uniform() < density;
    const std::vector<double> d2 = SquaredDistanceTransformCells(w, h, source);
    const double limit = limits[trial % 8];
    const std::vector<uint8_t> near = NearSource(w, h, source, limit);
    for (size_t i = 0; i < source.size(); ++i)
      ASSERT_EQ(near[i], d2[i] <= limit ? 1 : 0)
          << "trial " << trial << " cell " << i << " limit " << limit << " d2 " << d2[i];
  }
}

TEST(Inflation, QuarterMetreKernelIsTheBenchmarkDisc) {
  // One obstacle in the middle of a free grid: 0.25 m at 0.1 m blocks the 21-cell disc.
  OccupancyGrid g(21, 21, 0.1, MapOrigin{}, Cell::kFree);
  g.set(10, 10, Cell::kOccupied);
  const std::vector<uint8_t> m = InflatedFreeMask(g, 0.25);
  int blocked = 0;
  for (uint8_t v : m) blocked += !v;
  EXPECT_EQ(blocked, 21);
  EXPECT_FALSE(m[g.Index(12, 11)]);  // d^2 = 5
  EXPECT_TRUE(m[g.Index(12, 12)]);   // d^2 = 8
  EXPECT_TRUE(m[g.Index(13, 10)]);   // d = 3
  // Exactly 3 cells (0.3 / 0.1 = 2.9999999999999996) is inclusive too.
  const std::vector<uint8_t> m3 = InflatedFreeMask(g, 0.3);
  EXPECT_FALSE(m3[g.Index(13, 10)]);
}

TEST(Inflation, OutsideTheGridCountsAsFree) {
  OccupancyGrid g(5, 5, 0.1, MapOrigin{}, Cell::kFree);
  const std::vector<uint8_t> m = InflatedFreeMask(g, 0.25);
  for (uint8_t v : m) EXPECT_TRUE(v);
  g.set(0, 0, Cell::kUnknown);  // unknown inflates like occupied
  EXPECT_FALSE(InflatedFreeMask(g, 0.25)[g.Index(2, 1)]);
}

TEST(Components, FourAndEightConnectivity) {
  // Two diagonal cells and a separate bar.
  const int w = 5, h = 3;
  std::vector<uint8_t> m = {1, 0, 0, 1, 1,  //
                            0, 1, 0, 0, 0,  //
                            0, 0, 0, 1, 1};
  const Components c4 = ConnectedComponents(w, h, m);
  EXPECT_EQ(c4.count(), 4);
  EXPECT_EQ(c4.sizes, (std::vector<int32_t>{1, 2, 1, 2}));
  EXPECT_EQ(c4.labels[0], 0);
  EXPECT_EQ(c4.labels[3], 1);
  EXPECT_EQ(c4.labels[2], -1);
  const Components c8 = ConnectedComponents(w, h, m, /*eight_connected=*/true);
  EXPECT_EQ(c8.count(), 3);
  EXPECT_EQ(c8.largest_size(), 2);
  EXPECT_EQ(c8.labels[0], c8.labels[6]);
  const Components none = ConnectedComponents(w, h, std::vector<uint8_t>(w * h, 0));
  EXPECT_EQ(none.count(), 0);
  EXPECT_EQ(none.largest(), -1);
  EXPECT_EQ(none.largest_size(), 0);
}

TEST(Components, RandomGridsAreConsistent) {
  Rng rng(9);
  for (int trial = 0; trial < 20; ++trial) {
    const int w = rng.Int(1, 60), h = rng.Int(1, 60);
    std::vector<uint8_t> m(w * h);
    for (auto& v : m) v = rng.Uniform() < 0.55;
    for (bool eight : {false, true}) {
      const Components c = ConnectedComponents(w, h, m, eight);
      int total = 0;
      for (int s : c.sizes) total += s;
      int set = 0;
      for (uint8_t v : m) set += v;
      ASSERT_EQ(total, set);
      // Neighbours in the mask share a label; Reachable from any cell is exactly its component.
      for (int cy = 0; cy < h; ++cy)
        for (int cx = 0; cx < w; ++cx) {
          const int i = cy * w + cx;
          ASSERT_EQ(c.labels[i] >= 0, bool(m[i]));
          if (!m[i]) continue;
          auto same = [&](bool neighbour, int j) {
            return !neighbour || c.labels[i] == c.labels[j];
          };
          ASSERT_TRUE(same(cx + 1 < w && m[i + 1], i + 1));
          ASSERT_TRUE(same(cy + 1 < h && m[i + w], i + w));
          ASSERT_TRUE(same(eight && cx + 1 < w && cy + 1 < h && m[i + w + 1], i + w + 1));
          ASSERT_TRUE(same(eight && cx > 0 && cy + 1 < h && m[i + w - 1], i + w - 1));
        }
      if (!eight && set > 0) {
        int seed = 0;
        while (!m[seed]) ++seed;
        const std::vector<uint8_t> r = Reachable(w, h, m, seed % w, seed / w);
        for (int i = 0; i < w * h; ++i) ASSERT_EQ(bool(r[i]), c.labels[i] == c.labels[seed]);
      }
    }
  }
}

TEST(Components, ReachableFromABlockedOrOutsideCellIsEmpty) {
  std::vector<uint8_t> m = {1, 0, 1};
  for (auto [cx, cy] : {std::pair{1, 0}, std::pair{-1, 0}, std::pair{3, 0}, std::pair{0, 1}}) {
    const std::vector<uint8_t> r = Reachable(3, 1, m, cx, cy);
    EXPECT_EQ(r, (std::vector<uint8_t>{0, 0, 0}));
  }
  EXPECT_EQ(Reachable(3, 1, m, 2, 0), (std::vector<uint8_t>{0, 0, 1}));
}

}  // namespace
}  // namespace socnav
