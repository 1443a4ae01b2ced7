#include "envs/astar.h"

#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <queue>
#include <vector>

#include "core/rng.h"

namespace socnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr int kDx[8] = {1, -1, 0, 0, 1, 1, -1, -1};
constexpr int kDy[8] = {0, 0, 1, -1, 1, -1, 1, -1};

bool Blocked(const CostGrid& g, int cx, int cy) { return !g.Passable(cx, cy); }

// The move rules, written independently of the planner: the cost of (a -> b), or inf when the
// move is not allowed (blocked end, not a neighbour, diagonal between two blocked cells).
double MoveCost(const CostGrid& g, int32_t a, int32_t b, Connectivity conn) {
  const int ax = a % g.width, ay = a / g.width, bx = b % g.width, by = b / g.width;
  const int dx = bx - ax, dy = by - ay;
  if (std::abs(dx) > 1 || std::abs(dy) > 1 || (dx == 0 && dy == 0)) return kInf;
  if (Blocked(g, ax, ay) || Blocked(g, bx, by)) return kInf;
  const bool diagonal = dx != 0 && dy != 0;
  if (diagonal && conn == Connectivity::kFour) return kInf;
  if (diagonal && Blocked(g, ax + dx, ay) && Blocked(g, ax, ay + dy)) return kInf;
  const double len = diagonal ? std::sqrt(2.0) : 1.0;
  return len * 0.5 * (double(g.cost[size_t(a)]) + double(g.cost[size_t(b)]));
}

// Brute-force Dijkstra over all cells (double precision, no heuristic): the oracle.
std::vector<double> Dijkstra(const CostGrid& g, int32_t start, Connectivity conn) {
  std::vector<double> dist(size_t(g.width) * g.height, kInf);
  if (!g.Passable(start)) return dist;
  using Item = std::pair<double, int32_t>;
  std::priority_queue<Item, std::vector<Item>, std::greater<Item>> open;
  dist[size_t(start)] = 0;
  open.push({0, start});
  while (!open.empty()) {
    auto [d, c] = open.top();
    open.pop();
    if (d > dist[size_t(c)]) continue;
    const int cx = c % g.width, cy = c / g.width;
    for (int k = 0; k < 8; ++k) {
      const int nx = cx + kDx[k], ny = cy + kDy[k];
      if (nx < 0 || ny < 0 || nx >= g.width || ny >= g.height) continue;
      const int32_t n = ny * g.width + nx;
      const double m = MoveCost(g, c, n, conn);
      if (d + m < dist[size_t(n)]) {
        dist[size_t(n)] = d + m;
        open.push({d + m, n});
      }
    }
  }
  return dist;
}

CostGrid RandomGrid(Rng& rng, int w, int h, double blocked_fraction, bool random_costs) {
  CostGrid g;
  g.width = w;
  g.height = h;
  g.cost.resize(size_t(w) * h);
  for (float& c : g.cost) {
    if (rng.Uniform() < blocked_fraction)
      c = CostGrid::kBlocked;
    else
      c = random_costs && rng.Uniform() < 0.7 ? float(1.0 + 4.0 * rng.Uniform()) : 1.0f;
  }
  return g;
}

// Checks that the path is a chain of allowed moves from start to goal whose costs sum to
// path.cost and whose lengths sum to path.length_cells.
void ExpectConsistentPath(const CostGrid& g, const GridPath& p, int32_t start, int32_t goal,
                          Connectivity conn) {
  ASSERT_TRUE(p.found);
  ASSERT_FALSE(p.cells.empty());
  EXPECT_EQ(p.cells.front(), start);
  EXPECT_EQ(p.cells.back(), goal);
  double cost = 0, length = 0;
  for (size_t i = 1; i < p.cells.size(); ++i) {
    const double m = MoveCost(g, p.cells[i - 1], p.cells[i], conn);
    ASSERT_TRUE(std::isfinite(m)) << "illegal move " << p.cells[i - 1] << " -> " << p.cells[i];
    cost += m;
    const bool diagonal = p.cells[i] % g.width != p.cells[i - 1] % g.width &&
                          p.cells[i] / g.width != p.cells[i - 1] / g.width;
    length += diagonal ? std::sqrt(2.0) : 1.0;
  }
  EXPECT_NEAR(p.cost, cost, 1e-9 * (1 + cost));
  EXPECT_NEAR(p.length_cells, length, 1e-9 * (1 + length));
}

void CompareWithDijkstra(Connectivity conn, bool random_costs) {
  Rng rng(42, random_costs, conn == Connectivity::kEight);
  AStarPlanner planner(conn);
  GridPath path;
  int found = 0, not_found = 0;
  for (int trial = 0; trial < 300; ++trial) {
    const int w = rng.Int(1, 24), h = rng.Int(1, 24);
    const CostGrid g = RandomGrid(rng, w, h, rng.Uniform(0.0, 0.45), random_costs);
    const int32_t start = int32_t(rng.Below(uint64_t(w * h)));
    const std::vector<double> dist = Dijkstra(g, start, conn);
    for (int q = 0; q < 8; ++q) {
      const int32_t goal = int32_t(rng.Below(uint64_t(w * h)));
      planner.Plan(g, start, goal, &path);
      const double expected = dist[size_t(goal)];
      if (!std::isfinite(expected)) {
        EXPECT_FALSE(path.found) << "trial " << trial;
        EXPECT_TRUE(path.cells.empty());
        ++not_found;
        continue;
      }
      ++found;
      ASSERT_TRUE(path.found) << "trial " << trial << " goal " << goal;
      // The planner accumulates g in float; the returned cost is recomputed in double.
      EXPECT_NEAR(path.cost, expected, 1e-4 * (1 + expected)) << "trial " << trial;
      ExpectConsistentPath(g, path, start, goal, conn);
    }
  }
  EXPECT_GT(found, 500);
  EXPECT_GT(not_found, 100);
}

TEST(AStar, MatchesDijkstraEightConnectedUnitCosts) {
  CompareWithDijkstra(Connectivity::kEight, false);
}
TEST(AStar, MatchesDijkstraEightConnectedRandomCosts) {
  CompareWithDijkstra(Connectivity::kEight, true);
}
TEST(AStar, MatchesDijkstraFourConnectedUnitCosts) {
  CompareWithDijkstra(Connectivity::kFour, false);
}
TEST(AStar, MatchesDijkstraFourConnectedRandomCosts) {
  CompareWithDijkstra(Connectivity::kFour, true);
}

TEST(AStar, OpenGridLengths) {
  CostGrid g = CostGrid::FromMask(10, 10, std::vector<uint8_t>(100, 1));
  AStarPlanner planner;
  GridPath p;
  planner.Plan(g, 0, 99, &p);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.length_cells, 9 * std::sqrt(2.0), 1e-9);
  EXPECT_EQ(p.cells.size(), 10u);
  AStarPlanner four(Connectivity::kFour);
  four.Plan(g, 0, 99, &p);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.length_cells, 18, 1e-9);
  EXPECT_EQ(p.cells.size(), 19u);
}

TEST(AStar, StartEqualsGoal) {
  CostGrid g = CostGrid::FromMask(3, 3, std::vector<uint8_t>(9, 1));
  AStarPlanner planner;
  GridPath p;
  planner.Plan(g, 4, 4, &p);
  ASSERT_TRUE(p.found);
  EXPECT_EQ(p.cells, std::vector<int32_t>{4});
  EXPECT_EQ(p.cost, 0);
  EXPECT_EQ(p.length_cells, 0);
}

TEST(AStar, BlockedOrOutsideEndsAreNoPathNotErrors) {
  std::vector<uint8_t> mask(9, 1);
  mask[4] = 0;
  CostGrid g = CostGrid::FromMask(3, 3, mask);
  AStarPlanner planner;
  GridPath p;
  for (int32_t bad : {4, -1, 9, 1000}) {
    planner.Plan(g, bad, 0, &p);
    EXPECT_FALSE(p.found);
    planner.Plan(g, 0, bad, &p);
    EXPECT_FALSE(p.found);
  }
}

// 2x2 grid with the anti-diagonal blocked: the diagonal squeezes between two blocked cells.
TEST(AStar, NoCornerCuttingBetweenTwoBlockedCells) {
  CostGrid g = CostGrid::FromMask(2, 2, {1, 0, 0, 1});
  AStarPlanner planner;
  GridPath p;
  planner.Plan(g, 0, 3, &p);
  EXPECT_FALSE(p.found);
  // One blocked side is allowed.
  g = CostGrid::FromMask(2, 2, {1, 0, 1, 1});
  planner.Plan(g, 0, 3, &p);
  ASSERT_TRUE(p.found);
  EXPECT_EQ(p.cells.size(), 2u);
}

TEST(AStar, AvoidsExpensiveCells) {
  // A 5x3 corridor: the middle row is expensive, the top row cheap; the path detours.
  CostGrid g = CostGrid::FromMask(5, 3, std::vector<uint8_t>(15, 1));
  for (int x = 1; x < 4; ++x) g.cost[size_t(1 * 5 + x)] = 50;
  AStarPlanner planner(Connectivity::kFour);
  GridPath p;
  planner.Plan(g, 5, 9, &p);
  ASSERT_TRUE(p.found);
  for (int32_t c : p.cells) EXPECT_TRUE(c == 5 || c == 9 || c / 5 != 1) << c;
}

TEST(AStar, WarmPlannerReusesBuffers) {
  Rng rng(7);
  const CostGrid g = RandomGrid(rng, 60, 60, 0.2, true);
  AStarPlanner planner;
  GridPath p;
  p.cells.reserve(60 * 60);
  planner.Plan(g, 0, 60 * 60 - 1, &p);
  const void* nodes = planner.buffer_identity();
  const void* heap = planner.heap_identity();
  const int32_t* cells = p.cells.data();
  const size_t capacity = p.cells.capacity();
  for (int i = 0; i < 200; ++i) {
    planner.Plan(g, int32_t(rng.Below(3600)), int32_t(rng.Below(3600)), &p);
    EXPECT_EQ(planner.buffer_identity(), nodes);
    EXPECT_EQ(planner.heap_identity(), heap);
    EXPECT_EQ(p.cells.capacity(), capacity);
    if (!p.cells.empty()) {
      EXPECT_EQ(p.cells.data(), cells);
    }
  }
  // A smaller grid reuses the same buffers too.
  const CostGrid small = RandomGrid(rng, 20, 20, 0.1, false);
  planner.Plan(small, 0, 399, &p);
  EXPECT_EQ(planner.buffer_identity(), nodes);
}

TEST(AStar, ResultsIndependentOfHistory) {
  // Stale state from earlier plans (other grids, other ends) must never leak into a result.
  Rng rng(9);
  const CostGrid g = RandomGrid(rng, 30, 30, 0.25, true);
  AStarPlanner fresh_planner, used;
  GridPath a, b;
  for (int i = 0; i < 100; ++i) {
    const CostGrid other = RandomGrid(rng, rng.Int(5, 40), rng.Int(5, 40), 0.3, true);
    used.Plan(other, 0, other.width * other.height - 1, &b);
    const int32_t s = int32_t(rng.Below(900)), t = int32_t(rng.Below(900));
    AStarPlanner fresh;
    fresh.Plan(g, s, t, &a);
    used.Plan(g, s, t, &b);
    EXPECT_EQ(a.found, b.found);
    EXPECT_EQ(a.cells, b.cells);
    EXPECT_EQ(a.expansions, b.expansions);
  }
}

OccupancyGrid UnitGrid(int w, int h) { return OccupancyGrid(w, h, 0.1, MapOrigin{}, Cell::kFree); }

GridPath StraightPath(int n) {
  GridPath p;
  p.found = true;
  for (int i = 0; i < n; ++i) p.cells.push_back(i);
  p.length_cells = n - 1;
  p.cost = n - 1;
  return p;
}

TEST(Waypoints, EverySpacingAlongAStraightPathGoalLast) {
  const OccupancyGrid grid = UnitGrid(20, 1);
  const GridPath p = StraightPath(20);  // centres 0.05 .. 1.95, length 1.9 m
  const Waypoint goal{1.95, 0.05};
  const auto w = PathWaypoints(grid, p, 0.5, goal);
  ASSERT_EQ(w.size(), 4u);
  EXPECT_NEAR(w[0].x, 0.55, 1e-12);
  EXPECT_NEAR(w[1].x, 1.05, 1e-12);
  EXPECT_NEAR(w[2].x, 1.55, 1e-12);
  EXPECT_EQ(w[3].x, goal.x);
  EXPECT_EQ(w[3].y, goal.y);
}

TEST(Waypoints, NoDuplicateGoalWhenLengthIsAMultipleOfSpacing) {
  const OccupancyGrid grid = UnitGrid(11, 1);
  const GridPath p = StraightPath(11);  // length 1.0 m exactly
  const Waypoint goal{grid.CellCenterX(10), grid.CellCenterY(0)};
  const auto w = PathWaypoints(grid, p, 0.5, goal);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_NEAR(w[0].x, 0.55, 1e-12);
  EXPECT_EQ(w[1].x, goal.x);
  // Spacing 0.1 m: one waypoint per cell centre after the start, the goal once at the end.
  const auto dense = PathWaypoints(grid, p, 0.1, goal);
  ASSERT_EQ(dense.size(), 10u);
  for (size_t i = 0; i + 1 < dense.size(); ++i) EXPECT_NEAR(dense[i].x, 0.15 + 0.1 * i, 1e-9);
}

TEST(Waypoints, ShortAndMissingPaths) {
  const OccupancyGrid grid = UnitGrid(3, 3);
  GridPath one = StraightPath(1);
  const Waypoint goal{0.07, 0.03};  // the true goal, not the cell centre
  auto w = PathWaypoints(grid, one, 0.5, goal);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_EQ(w[0].x, goal.x);
  EXPECT_EQ(w[0].y, goal.y);
  GridPath none;
  EXPECT_TRUE(PathWaypoints(grid, none, 0.5, goal).empty());
}

TEST(Waypoints, ArcLengthSpacingOnPlannedPaths) {
  Rng rng(3);
  const int n = 50;
  const CostGrid g = RandomGrid(rng, n, n, 0.15, false);
  const OccupancyGrid grid = UnitGrid(n, n);
  AStarPlanner planner;
  GridPath p;
  std::vector<Waypoint> w;
  int checked = 0;
  for (int i = 0; i < 200; ++i) {
    const int32_t s = int32_t(rng.Below(n * n)), t = int32_t(rng.Below(n * n));
    planner.Plan(g, s, t, &p);
    if (!p.found) continue;
    const Waypoint goal{grid.CellCenterX(t % n), grid.CellCenterY(t / n)};
    PathWaypoints(grid, p, 0.5, goal, &w);
    const double length_m = p.length_cells * 0.1;
    // One waypoint per full spacing strictly inside the path, then the goal.
    const size_t expected = size_t(std::ceil(length_m / 0.5 - 1e-9));
    ASSERT_EQ(w.size(), std::max<size_t>(expected, 1)) << length_m;
    EXPECT_EQ(w.back().x, goal.x);
    EXPECT_EQ(w.back().y, goal.y);
    // Chords never exceed the arc length between waypoints.
    Waypoint prev{grid.CellCenterX(s % n), grid.CellCenterY(s / n)};
    for (const Waypoint& q : w) {
      EXPECT_LE(std::hypot(q.x - prev.x, q.y - prev.y), 0.5 + 1e-9);
      EXPECT_TRUE(q.x != prev.x || q.y != prev.y) << "duplicate waypoint";
      prev = q;
    }
    ++checked;
  }
  EXPECT_GT(checked, 100);
}

}  // namespace
}  // namespace socnav
