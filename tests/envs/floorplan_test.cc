#include "envs/floorplan.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <deque>

#include "core/error.h"
#include "envs/grid_ops.h"

namespace socnav {
namespace {

FloorPlan Plan(uint64_t seed, double size_m = 24.0) {
  FloorPlanParams p;
  p.seed = seed;
  p.size_m = size_m;
  return GenerateFloorPlanDetailed(p);
}

std::vector<uint8_t> FreeMask(const OccupancyGrid& g) {
  std::vector<uint8_t> m(g.size());
  for (int i = 0; i < g.size(); ++i) m[i] = g.at(i) == Cell::kFree;
  return m;
}

// Longest 4-connected BFS distance (m) from the first inflated-free cell: a lower bound on the
// longest geodesic, to show the plan offers long episodes.
double Eccentricity(const OccupancyGrid& g, const std::vector<uint8_t>& m) {
  std::vector<int> dist(g.size(), -1);
  const int start = int(std::find(m.begin(), m.end(), 1) - m.begin());
  std::deque<int> q{start};
  dist[start] = 0;
  int far = 0;
  while (!q.empty()) {
    const int i = q.front();
    q.pop_front();
    far = std::max(far, dist[i]);
    const int cx = i % g.width(), cy = i / g.width();
    const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
    for (const auto& d : nb) {
      const int nx = cx + d[0], ny = cy + d[1];
      if (!g.InBounds(nx, ny) || !m[g.Index(nx, ny)] || dist[g.Index(nx, ny)] >= 0) continue;
      dist[g.Index(nx, ny)] = dist[i] + 1;
      q.push_back(g.Index(nx, ny));
    }
  }
  return far * g.resolution();
}

TEST(FloorPlan, FreeSpaceIsConnectedBeforeAndAfterInflation) {
  int furniture = 0, removed = 0;
  for (double size : {8.0, 12.0, 24.0, 24.0, 24.0, 40.0}) {
    for (uint64_t seed = 0; seed < 8; ++seed) {
      const FloorPlan plan = Plan(seed * 31 + uint64_t(size), size);
      const OccupancyGrid& g = plan.grid;
      SCOPED_TRACE("seed " + std::to_string(seed * 31 + uint64_t(size)) + " size " +
                   std::to_string(size));
      const Components plain = ConnectedComponents(g.width(), g.height(), FreeMask(g));
      EXPECT_EQ(plain.count(), 1);
      const std::vector<uint8_t> inflated = InflatedFreeMask(g, 0.25);
      const Components c = ConnectedComponents(g.width(), g.height(), inflated);
      EXPECT_EQ(c.count(), 1);
      EXPECT_GT(c.largest_size(), g.size() / 3);
      furniture += int(plan.furniture.size());
      removed += plan.furniture_removed;
      if (size >= 24) {
        EXPECT_GE(Eccentricity(g, inflated), 15.0);
      }
    }
  }
  EXPECT_GT(furniture, 100);
  RecordProperty("furniture", furniture);
  RecordProperty("furniture_removed", removed);
}

TEST(FloorPlan, RepairRemovesFurnitureThatDisconnects) {
  // Without the furniture clearance blocks can seal off corners; the repair must catch it.
  int removed = 0;
  for (uint64_t seed = 0; seed < 40; ++seed) {
    FloorPlanParams p;
    p.seed = seed;
    p.furniture_gap_m = 0;
    const FloorPlan plan = GenerateFloorPlanDetailed(p);
    removed += plan.furniture_removed;
    const Components c = ConnectedComponents(plan.grid.width(), plan.grid.height(),
                                             InflatedFreeMask(plan.grid, 0.25));
    ASSERT_EQ(c.count(), 1) << "seed " << seed;
  }
  EXPECT_GT(removed, 0);
}

TEST(FloorPlan, WallsAroundTheBorderAndFrameLikeIgibson) {
  const FloorPlan plan = Plan(4, 20.0);
  const OccupancyGrid& g = plan.grid;
  ASSERT_EQ(g.width(), 200);
  ASSERT_EQ(g.height(), 200);
  EXPECT_DOUBLE_EQ(g.resolution(), 0.1);
  EXPECT_DOUBLE_EQ(g.origin().x, -10.0);
  EXPECT_DOUBLE_EQ(g.origin().y, -10.0);
  for (int i = 0; i < g.width(); ++i) {
    for (int k : {0, 1, g.width() - 2, g.width() - 1}) {
      EXPECT_EQ(g.at(i, k), Cell::kOccupied);
      EXPECT_EQ(g.at(k, i), Cell::kOccupied);
    }
  }
  EXPECT_EQ(g.Count(Cell::kUnknown), 0);
}

TEST(FloorPlan, DeterministicInTheSeed) {
  const FloorPlan a = Plan(77), b = Plan(77), c = Plan(78);
  EXPECT_EQ(a.grid.cells(), b.grid.cells());
  EXPECT_EQ(a.doors.size(), b.doors.size());
  EXPECT_NE(a.grid.cells(), c.grid.cells());
  // Every seed in a range gives a different plan.
  std::vector<std::vector<Cell>> seen;
  for (uint64_t s = 0; s < 10; ++s) seen.push_back(Plan(s, 16).grid.cells());
  for (size_t i = 0; i < seen.size(); ++i)
    for (size_t j = i + 1; j < seen.size(); ++j) EXPECT_NE(seen[i], seen[j]) << i << " " << j;
}

TEST(FloorPlan, DoorwaysAreOpenings0_8To1_5MetresWide) {
  int doors = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    const FloorPlan plan = Plan(seed);
    const OccupancyGrid& g = plan.grid;
    EXPECT_GE(plan.doors.size(), plan.rooms.size() - 1);  // at least a spanning tree
    for (const Door& d : plan.doors) {
      ++doors;
      EXPECT_GE(d.width_m, 0.8 - 1e-9);
      EXPECT_LE(d.width_m, 1.5 + 1e-9);
      const CellRect& r = d.cells;
      EXPECT_NEAR((d.along_x ? r.width() : r.height()) * g.resolution(), d.width_m, 1e-9);
      // The opening is free, and the wall is closed just beyond both of its ends: the measured
      // width is the real gap.
      for (int y = r.y0; y < r.y1; ++y)
        for (int x = r.x0; x < r.x1; ++x) ASSERT_EQ(g.at(x, y), Cell::kFree);
      if (d.along_x) {
        for (int y = r.y0; y < r.y1; ++y) {
          EXPECT_EQ(g.at(r.x0 - 1, y), Cell::kOccupied);
          EXPECT_EQ(g.at(r.x1, y), Cell::kOccupied);
        }
      } else {
        for (int x = r.x0; x < r.x1; ++x) {
          EXPECT_EQ(g.at(x, r.y0 - 1), Cell::kOccupied);
          EXPECT_EQ(g.at(x, r.y1), Cell::kOccupied);
        }
      }
    }
  }
  EXPECT_GT(doors, 50);
}

TEST(FloorPlan, RoomsOfVariedSizesAndCorridors) {
  int corridors = 0;
  for (uint64_t seed = 0; seed < 10; ++seed) {
    const FloorPlan plan = Plan(seed);
    EXPECT_GE(plan.rooms.size(), 10u);
    int smallest = 1 << 30, largest = 0;
    for (size_t i = 0; i < plan.rooms.size(); ++i) {
      if (plan.is_corridor[i]) {
        ++corridors;
        continue;
      }
      const int area = plan.rooms[i].width() * plan.rooms[i].height();
      smallest = std::min(smallest, area);
      largest = std::max(largest, area);
      EXPECT_GE(std::min(plan.rooms[i].width(), plan.rooms[i].height()), 30);  // >= 3 m
    }
    EXPECT_LT(smallest * 2, largest);
    EXPECT_GE(std::count(plan.is_corridor.begin(), plan.is_corridor.end(), true), 1);
  }
  EXPECT_GE(corridors, 15);
}

TEST(FloorPlan, LargePlansStayFastAndConnected) {
  const FloorPlan plan = Plan(1, 120.0);
  const Components c =
      ConnectedComponents(plan.grid.width(), plan.grid.height(), InflatedFreeMask(plan.grid, 0.25));
  EXPECT_EQ(c.count(), 1);
}

TEST(FloorPlan, ProcSpecParsing) {
  EXPECT_EQ(ParseProcSpec("proc:7").seed, 7u);
  EXPECT_DOUBLE_EQ(ParseProcSpec("proc:7").size_m, 24.0);
  EXPECT_DOUBLE_EQ(ParseProcSpec("proc:7:30.5").size_m, 30.5);
  EXPECT_DOUBLE_EQ(ParseProcSpec("proc:0:8").size_m, 8.0);
  EXPECT_DOUBLE_EQ(ParseProcSpec("proc:0:200").size_m, 200.0);
  EXPECT_EQ(ParseProcSpec("proc:18446744073709551615").seed, 18446744073709551615ull);
  for (const char* bad : {"proc", "proc:", "proc:x", "proc:1.5", "proc:1:7.9", "proc:1:nan",
                          "proc:1:inf", "proc:1:2e3", "proc: 1", "proc:18446744073709551616"}) {
    EXPECT_THROW(ParseProcSpec(bad), InputError) << bad;
  }
}

}  // namespace
}  // namespace socnav
