#include "envs/map_belief.h"

#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <utility>
#include <vector>

namespace socnav {
namespace {

// A room of w x h cells at 0.1 m with a border wall and a few inner blocks, an unknown patch
// (a ROS map's unexplored space) among them.
PlanningMap Room(int w = 120, int h = 90) {
  OccupancyGrid grid(w, h, 0.1, MapOrigin{-1.0, 2.0, 0}, Cell::kFree);
  for (int y = 0; y < h; ++y)
    for (int x = 0; x < w; ++x) {
      const bool border = x == 0 || y == 0 || x == w - 1 || y == h - 1;
      const bool block = (x >= 60 && x < 64 && y >= 20 && y < 70) || (x >= 20 && x < 30 && y == 60);
      if (border || block) grid.set(x, y, Cell::kOccupied);
      if (x >= 90 && x < 100 && y >= 40 && y < 50) grid.set(x, y, Cell::kUnknown);
    }
  return BuildPlanningMap(std::move(grid), 0.25);
}

struct Observation {
  std::vector<RayStop> rays;
  SensorResult result;
};

Observation SenseInto(const Sensor& sensor, const PlanningMap& map, MapBelief& belief,
                      RobotPose pose, const std::vector<float>& ped = {}) {
  Observation o;
  o.rays.resize(size_t(sensor.num_rays()));
  std::vector<float> r{0.3f}, zero{0.0f};
  std::vector<uint8_t> active{1};
  PedView peds;
  if (!ped.empty()) peds = {&ped[0], &ped[1], zero.data(), zero.data(), r.data(), active.data(), 1};
  SensorOutput out;
  out.rays = o.rays.data();
  out.world_seen = belief.seen();
  o.result = sensor.Sense(map.grid, pose, peds, Waypoint{0, 0}, nullptr, 0, nullptr, out);
  belief.Observe(map.grid, o.rays.data(), sensor.num_rays());
  return o;
}

// Whether the ray from the robot along (dx, dy) enters cell i before `stop`: an exact ray-box
// test (slabs), independent of the traversal under test, with a tolerance of 1 um.
bool Enters(const OccupancyGrid& grid, RobotPose pose, double dx, double dy, const RayStop& stop,
            int i) {
  const double res = grid.resolution();
  const double x0 = grid.origin().x + (i % grid.width()) * res;
  const double y0 = grid.origin().y + (i / grid.width()) * res;
  double lo = 0, hi = stop.dist_m + 1e-6;
  const double p[2] = {pose.x, pose.y}, d[2] = {dx, dy}, a[2] = {x0, y0};
  for (int k = 0; k < 2; ++k) {
    if (std::abs(d[k]) < 1e-12) {
      if (p[k] < a[k] - 1e-6 || p[k] > a[k] + res + 1e-6) return false;
      continue;
    }
    double t0 = (a[k] - 1e-6 - p[k]) / d[k], t1 = (a[k] + res + 1e-6 - p[k]) / d[k];
    if (t0 > t1) std::swap(t0, t1);
    lo = std::max(lo, t0);
    hi = std::min(hi, t1);
  }
  return lo <= hi;
}

TEST(MapBelief, MarksOnlyCellsARayReachedAndAgreesWithTheMap) {
  const PlanningMap map = Room();
  const Sensor sensor{SensorConfig{}};
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> ux(-0.5, 10.5), uy(2.5, 10.5), uyaw(-3.14, 3.14);
  int checked = 0, total_marked = 0;
  for (int trial = 0; trial < 40; ++trial) {
    const RobotPose pose{ux(rng), uy(rng), uyaw(rng)};
    if (!map.grid.IsFreeAt(pose.x, pose.y)) continue;
    MapBelief belief;
    belief.Reset(map, 0.25);
    const Observation o = SenseInto(sensor, map, belief, pose);
    const double c = std::cos(pose.yaw), s = std::sin(pose.yaw);
    std::vector<double> dirs;
    for (int r = 0; r < sensor.num_rays(); ++r) {
      double dx, dy;
      sensor.RayDirection(r, c, s, &dx, &dy);
      dirs.push_back(dx), dirs.push_back(dy);
      // The ray's world stop is CastRay's, the traversal the belief was marked by.
      if (o.rays[size_t(r)].kind == RayStopKind::kWorld)
        EXPECT_NEAR(o.rays[size_t(r)].dist_m,
                    CastRay(map.grid, pose.x, pose.y, std::atan2(dy, dx), 5.0), 1e-5);
    }
    auto reached = [&](int i) {
      for (int r = 0; r < sensor.num_rays(); ++r)
        if (Enters(map.grid, pose, dirs[2 * r], dirs[2 * r + 1], o.rays[size_t(r)], i)) return true;
      return false;
    };
    int marked = 0;
    for (int i = 0; i < map.grid.size(); ++i) {
      const uint8_t code = belief.code(i);
      if (code != kBeliefUnknown) {
        ++marked;
        EXPECT_TRUE(reached(i)) << "cell " << i << " marked without a ray reaching it";
        EXPECT_EQ(code == kBeliefFree, map.grid.at(i) == Cell::kFree) << "cell " << i;
      }
      // An unknown world cell is never called free or occupied.
      if (map.grid.at(i) == Cell::kUnknown) EXPECT_EQ(code, kBeliefUnknown);
    }
    total_marked += marked;
    EXPECT_GT(marked, 0);
    ++checked;
  }
  EXPECT_GT(checked, 20);
  EXPECT_GT(total_marked, checked * 300) << "the rays marked little";
}

TEST(MapBelief, PedestrianHidesWhatIsBehindIt) {
  const PlanningMap map = Room();
  const Sensor sensor{SensorConfig{}};
  MapBelief belief;
  belief.Reset(map, 0.25);
  const RobotPose pose{1.0, 6.0, 0.0};  // facing +x along an open stretch
  const std::vector<float> ped{2.0f, 6.0f};
  SenseInto(sensor, map, belief, pose, ped);
  int cx, cy;
  ASSERT_TRUE(map.grid.WorldToCell(1.5, 6.0, &cx, &cy));
  EXPECT_EQ(belief.code(map.grid.Index(cx, cy)), kBeliefFree);  // floor before the pedestrian
  ASSERT_TRUE(map.grid.WorldToCell(3.0, 6.0, &cx, &cy));
  EXPECT_EQ(belief.code(map.grid.Index(cx, cy)), kBeliefUnknown);  // behind it
  // Without the pedestrian the same cell is seen.
  belief.Reset(map, 0.25);
  SenseInto(sensor, map, belief, pose);
  EXPECT_EQ(belief.code(map.grid.Index(cx, cy)), kBeliefFree);
}

TEST(MapBelief, CostsBlockTheInflationBandOfSeenWallsAndOpaqueCells) {
  const PlanningMap map = Room();
  const Sensor sensor{SensorConfig{}};
  MapBelief belief;
  belief.Reset(map, 0.5);
  CostGrid cost;
  belief.FillCost(&cost);
  ASSERT_EQ(cost.width, map.grid.width());
  for (float c : cost.cost) ASSERT_FLOAT_EQ(c, 1.5f);  // all unknown
  // Facing the inner wall (cells x 60..63 are world x 5.0..5.4) from 2.5 m.
  const Observation o = SenseInto(sensor, map, belief, RobotPose{2.5, 6.5, 0.0});
  EXPECT_GT(belief.newly_blocked(), 0);
  belief.FillCost(&cost);
  int cx, cy;
  map.grid.WorldToCell(5.05, 6.5, &cx, &cy);
  EXPECT_EQ(belief.code(map.grid.Index(cx, cy)), kBeliefOccupied);
  EXPECT_EQ(cost.cost[size_t(map.grid.Index(cx - 2, cy))], CostGrid::kBlocked);  // 0.2 m: band
  EXPECT_FLOAT_EQ(cost.cost[size_t(map.grid.Index(cx - 3, cy))], 1.0f);          // 0.3 m: free
  EXPECT_FLOAT_EQ(cost.cost[size_t(map.grid.Index(cx + 6, cy))], 1.5f);  // behind it: unknown
  // A second look at the same wall blocks nothing new.
  SenseInto(sensor, map, belief, RobotPose{2.5, 6.5, 0.0});
  EXPECT_EQ(belief.newly_blocked(), 0);

  // The unknown patch (world x 8.0..9.0, y 6.0..7.0) seen from 3 m: unknown, yet blocked.
  belief.Reset(map, 0.5);
  SenseInto(sensor, map, belief, RobotPose{6.5, 6.5, 0.0});
  map.grid.WorldToCell(8.05, 6.5, &cx, &cy);
  EXPECT_EQ(belief.code(map.grid.Index(cx, cy)), kBeliefUnknown);
  EXPECT_TRUE(belief.stopped_ray(map.grid.Index(cx, cy)));
  EXPECT_TRUE(belief.blocked(map.grid.Index(cx - 1, cy)));
}

TEST(MapBelief, BlurredPriorCostsUnseenCellsByTheWallsInTheirBlock) {
  const PlanningMap map = Room();
  const Sensor sensor{SensorConfig{}};
  MapBelief belief;
  belief.Reset(map, 0.5);
  belief.SetBlurredPrior(map.grid, 0.5, 10.0);  // blocks of 5 x 5 cells
  CostGrid cost;
  belief.FillCost(&cost);
  auto at = [&](int x, int y) { return cost.cost[size_t(map.grid.Index(x, y))]; };
  EXPECT_FLOAT_EQ(at(12, 12), 1.5f);                 // a free block: the unknown cost alone
  EXPECT_FLOAT_EQ(at(64, 32), 1.5f + 10.0f * 0.8f);  // 20 of its 25 cells are the inner wall
  EXPECT_FLOAT_EQ(at(92, 42), 1.5f + 10.0f);         // the unexplored patch: not free
  EXPECT_FLOAT_EQ(at(22, 61), 1.5f + 10.0f * 0.2f);  // one row of a thin wall
  // Seen cells cost what they cost without a prior; the prior is the unseen cells' only.
  SenseInto(sensor, map, belief, RobotPose{2.5, 6.5, 0.0});
  belief.FillCost(&cost);
  int cx, cy;
  map.grid.WorldToCell(5.05, 6.5, &cx, &cy);
  EXPECT_FLOAT_EQ(cost.cost[size_t(map.grid.Index(cx - 3, cy))], 1.0f);
  EXPECT_EQ(cost.cost[size_t(map.grid.Index(cx - 2, cy))], CostGrid::kBlocked);
  // Reset forgets it.
  belief.Reset(map, 0.5);
  belief.FillCost(&cost);
  for (float c : cost.cost) ASSERT_FLOAT_EQ(c, 1.5f);
}

TEST(MapBelief, PathBlockedByASeenWallOnly) {
  const PlanningMap map = Room();
  const Sensor sensor{SensorConfig{}};
  MapBelief belief;
  belief.Reset(map, 0.25);
  const std::vector<Waypoint> through{{3.5, 6.5}, {4.5, 6.5}, {5.5, 6.5}, {6.5, 6.5}};
  const std::vector<Waypoint> beside{{3.5, 6.5}, {3.5, 7.5}};
  // Unseen, the wall blocks nothing.
  EXPECT_FALSE(PathBlocked(belief, map.grid, 2.5, 6.5, through.data(), int(through.size())));
  SenseInto(sensor, map, belief, RobotPose{2.5, 6.5, 0.0});
  EXPECT_TRUE(PathBlocked(belief, map.grid, 2.5, 6.5, through.data(), int(through.size())));
  EXPECT_FALSE(PathBlocked(belief, map.grid, 2.5, 6.5, beside.data(), int(beside.size())));
}

}  // namespace
}  // namespace socnav
