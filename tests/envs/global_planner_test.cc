#include "envs/global_planner.h"

#include <gtest/gtest.h>

#include <cmath>

namespace socnav {
namespace {

// A 10 m x 6 m room at 0.1 m (walls on the border), optionally with a wall at x = 5 m that has
// a 1 m gap at y in [2.5, 3.5].
PlanningMap Room(bool wall_with_gap = false) {
  OccupancyGrid grid(100, 60, 0.1, MapOrigin{0, 0, 0}, Cell::kFree);
  for (int x = 0; x < 100; ++x) grid.set(x, 0, Cell::kOccupied), grid.set(x, 59, Cell::kOccupied);
  for (int y = 0; y < 60; ++y) grid.set(0, y, Cell::kOccupied), grid.set(99, y, Cell::kOccupied);
  if (wall_with_gap)
    for (int y = 0; y < 60; ++y)
      if (y < 25 || y >= 35) grid.set(50, y, Cell::kOccupied);
  return BuildPlanningMap(std::move(grid), 0.25);
}

GlobalPlanRequest Request(const PlanningMap& map, double rx, double ry, double gx, double gy) {
  GlobalPlanRequest r;
  r.map = &map;
  r.robot_x = rx;
  r.robot_y = ry;
  r.goal = {gx, gy};
  r.remaining_steps = 500;
  return r;
}

double CostAt(const CostGrid& c, const PlanningMap& m, double x, double y) {
  int cx, cy;
  EXPECT_TRUE(m.grid.WorldToCell(x, y, &cx, &cy));
  return c.cost[size_t(cy * c.width + cx)];
}

// Closest approach of the polyline robot -> waypoints to (px, py).
double MinDistance(double rx, double ry, const std::vector<Waypoint>& wps, double px, double py) {
  double best = 1e9, ax = rx, ay = ry;
  for (const Waypoint& w : wps) {
    const double dx = w.x - ax, dy = w.y - ay, len2 = dx * dx + dy * dy;
    double t = len2 > 0 ? ((px - ax) * dx + (py - ay) * dy) / len2 : 0;
    t = std::clamp(t, 0.0, 1.0);
    best = std::min(best, std::hypot(ax + t * dx - px, ay + t * dy - py));
    ax = w.x;
    ay = w.y;
  }
  return best;
}

TEST(PppShape, WeightRamp) {
  const PppConfig c;
  EXPECT_DOUBLE_EQ(PppWeight(c, 0.3), 1.0);
  EXPECT_DOUBLE_EQ(PppWeight(c, 1.0), 1.0);
  EXPECT_NEAR(PppWeight(c, 1.75), 0.75, 1e-12);
  EXPECT_DOUBLE_EQ(PppWeight(c, 2.5), 0.5);
  EXPECT_DOUBLE_EQ(PppWeight(c, 4.0), 0.5);
}

TEST(PppShape, AheadAlongNear) {
  const PppConfig c;
  const PedSnapshot walking{5, 3, 0.5f, 0};  // walking along +x
  // Ahead more than behind, at the same distance from the pedestrian.
  EXPECT_GT(PppGaussian(c, walking, 1.0, 6.0, 3.0), PppGaussian(c, walking, 1.0, 4.0, 3.0));
  // Along more than across, at the same distance from the (shifted) centre.
  EXPECT_GT(PppGaussian(c, walking, 1.0, 5.2 + 0.8, 3.0),
            PppGaussian(c, walking, 1.0, 5.2, 3.0 + 0.8));
  // Peak 0.2 m ahead of the pedestrian.
  EXPECT_NEAR(PppGaussian(c, walking, 1.0, 5.2, 3.0), 1.0, 1e-6);
  // A near pedestrian (w = 1) spreads wider than a far one (w = 0.5).
  EXPECT_GT(PppGaussian(c, walking, 0.5, 6.0, 3.0), PppGaussian(c, walking, 4.0, 6.0, 3.0));
  // The heading follows the velocity: walking along +y, ahead is +y.
  const PedSnapshot up{5, 3, 0, 0.5f};
  EXPECT_GT(PppGaussian(c, up, 1.0, 5.0, 4.0), PppGaussian(c, up, 1.0, 5.0, 2.0));
  // Standing: isotropic and centred on the pedestrian.
  const PedSnapshot still{5, 3, 0, 0};
  EXPECT_NEAR(PppGaussian(c, still, 1.0, 6.0, 3.0), PppGaussian(c, still, 1.0, 5.0, 4.0), 1e-12);
  EXPECT_NEAR(PppGaussian(c, still, 1.0, 4.0, 3.0), PppGaussian(c, still, 1.0, 6.0, 3.0), 1e-12);
}

TEST(PppShape, CostmapPinsTheShape) {
  const PlanningMap map = Room();
  const SocnavConfig world;
  GlobalPlanner ppp(GlobalPlannerKind::kPpp, GlobalPlanParams{}, world);
  GlobalPlanRequest req = Request(map, 5.5, 3.0, 9, 3);  // robot 0.5 m away: w = 1
  req.AddPed(5.05f, 3.05f, 0.5f, 0);
  const CostGrid& c = ppp.BuildCostmap(req);
  const double ahead = CostAt(c, map, 5.85, 3.05), behind = CostAt(c, map, 4.25, 3.05);
  const double along = CostAt(c, map, 5.25 + 0.8, 3.05), across = CostAt(c, map, 5.25, 3.05 + 0.8);
  EXPECT_GT(ahead, behind);
  EXPECT_GT(along, across);
  EXPECT_GT(ahead, 1.0);
  // The code's mapping: cost 1 + 14 (g - 0.5) inside the g >= 0.5 region.
  const double g = PppGaussian(PppConfig{}, req.peds[0], 0.45, 5.85, 3.05);
  EXPECT_NEAR(ahead, 1 + 14 * (g - 0.5), 1e-4);
  // Far from every pedestrian the static cost is untouched.
  EXPECT_EQ(CostAt(c, map, 8.55, 1.05), 1.0f);

  // The same pedestrian seen from 4 m (w = 0.5): less cost at the same cell.
  GlobalPlanRequest far = Request(map, 1.05, 3.05, 9, 3);
  far.AddPed(5.05f, 3.05f, 0.5f, 0);
  const double ahead_far = CostAt(ppp.BuildCostmap(far), map, 5.85, 3.05);
  EXPECT_LT(ahead_far, ahead);
  ppp.RestoreCostmap();
}

TEST(GlobalPlanner, LethalDiscAndRestore) {
  const PlanningMap map = Room();
  const SocnavConfig world;
  for (GlobalPlannerKind kind : {GlobalPlannerKind::kAStar, GlobalPlannerKind::kPpp}) {
    GlobalPlanner planner(kind, GlobalPlanParams{}, world);
    GlobalPlanRequest req = Request(map, 1, 3, 9, 3);
    req.AddPed(5.05f, 3.05f, 0.5f, 0);
    req.AddPed(2.05f, 4.05f, 0, -0.4f);
    const CostGrid& c = planner.BuildCostmap(req);
    const float* first = c.cost.data();
    EXPECT_FALSE(c.Passable(50, 30));  // the pedestrian's cell
    EXPECT_FALSE(c.Passable(54, 30));  // 0.4 m away: inside
    EXPECT_TRUE(c.Passable(45, 30));   // 0.5 m behind: outside
    EXPECT_FALSE(c.Passable(20, 40));
    if (kind == GlobalPlannerKind::kAStar) {
      EXPECT_EQ(c.cost[30 * 100 + 56], 1.0f);  // no Gaussian
    }
    planner.RestoreCostmap();
    EXPECT_EQ(c.cost, map.cost.cost);  // restored exactly
    // Plans leave it restored too, and reuse the same buffer.
    GlobalPlanResult out;
    planner.Plan(req, &out);
    EXPECT_TRUE(out.found);
    const CostGrid& again = planner.BuildCostmap(Request(map, 1, 3, 9, 3));
    EXPECT_EQ(again.cost, map.cost.cost);
    EXPECT_EQ(again.cost.data(), first);
  }
}

TEST(GlobalPlanner, PppDetoursAroundOncomingPedestrian) {
  const PlanningMap map = Room();
  const SocnavConfig world;
  // Robot at (3, 3) heading for (9, 3); a pedestrian 0.55 m beside the straight line, 1 m ahead,
  // walking toward the robot. Its lethal disc does not touch the straight line.
  const double px = 4.05, py = 3.55;
  GlobalPlanRequest req = Request(map, 3.05, 3.05, 9.05, 3.05);
  req.AddPed(float(px), float(py), -0.5f, 0);
  GlobalPlanner astar(GlobalPlannerKind::kAStar, GlobalPlanParams{}, world);
  GlobalPlanner ppp(GlobalPlannerKind::kPpp, GlobalPlanParams{}, world);
  GlobalPlanResult a, p;
  astar.Plan(req, &a);
  ppp.Plan(req, &p);
  ASSERT_TRUE(a.found);
  ASSERT_TRUE(p.found);
  const double da = MinDistance(req.robot_x, req.robot_y, a.waypoints, px, py);
  const double dp = MinDistance(req.robot_x, req.robot_y, p.waypoints, px, py);
  EXPECT_LT(da, 0.6);  // A* keeps the straight line past the disc
  EXPECT_GT(dp, 0.7);  // PPP gives it room
  EXPECT_GT(p.path_length_m, a.path_length_m);
  // The goal stays the true goal; waypoints every 0.5 m.
  ASSERT_FALSE(p.waypoints.empty());
  EXPECT_EQ(p.waypoints.back().x, req.goal.x);
  EXPECT_EQ(p.waypoints.back().y, req.goal.y);
  for (size_t k = 1; k < p.waypoints.size(); ++k)
    EXPECT_LE(std::hypot(p.waypoints[k].x - p.waypoints[k - 1].x,
                         p.waypoints[k].y - p.waypoints[k - 1].y),
              0.5 + 1e-9);
  EXPECT_EQ(p.fallback, PlanFallback::kNone);
}

TEST(GlobalPlanner, Trigger) {
  const GlobalPlanParams p;
  std::vector<Waypoint> wps;
  for (int k = 0; k < 10; ++k) wps.push_back({1.0 + 0.5 * k, 3.0});
  auto near = [&](int k, double d) {
    const PedSnapshot ped{float(wps[size_t(k)].x), float(wps[size_t(k)].y + d), 0, 0};
    return ReplanTriggered(p, wps.data(), int(wps.size()), &ped, 1);
  };
  EXPECT_TRUE(near(0, 0.45));
  EXPECT_TRUE(near(4, 0.45));   // the fifth waypoint counts
  EXPECT_FALSE(near(0, 0.55));  // beyond 0.5 m
  // The sixth does not (and its neighbours are farther than 0.5 m away).
  const PedSnapshot ped6{float(wps[5].x + 0.3), 3.45f, 0, 0};
  EXPECT_FALSE(ReplanTriggered(p, wps.data(), int(wps.size()), &ped6, 1));
  // Only the remaining waypoints count, and no pedestrian never triggers.
  const PedSnapshot ped2{float(wps[2].x), 3.2f, 0, 0};
  EXPECT_TRUE(ReplanTriggered(p, wps.data(), 3, &ped2, 1));
  EXPECT_FALSE(ReplanTriggered(p, wps.data(), 2, &ped2, 1));
  EXPECT_FALSE(ReplanTriggered(p, wps.data(), int(wps.size()), nullptr, 0));
}

TEST(GlobalPlanner, FallbackNoPath) {
  const PlanningMap map = Room(/*wall_with_gap=*/true);
  const SocnavConfig world;
  GlobalPlanner ppp(GlobalPlannerKind::kPpp, GlobalPlanParams{}, world);
  GlobalPlanRequest req = Request(map, 2.05, 3.05, 8.05, 3.05);
  GlobalPlanResult out;
  ppp.Plan(req, &out);
  EXPECT_TRUE(out.found);          // through the gap
  req.AddPed(5.05f, 3.05f, 0, 0);  // standing in the gap
  ppp.Plan(req, &out);
  EXPECT_FALSE(out.found);
  EXPECT_EQ(out.fallback, PlanFallback::kNoPath);
  EXPECT_TRUE(out.waypoints.empty());
}

TEST(GlobalPlanner, FallbackTooLongHasThreePercentSlack) {
  const PlanningMap map = Room();
  const SocnavConfig world;  // 0.5 m/s, 0.1 s: 0.05 m per step
  GlobalPlanner astar(GlobalPlannerKind::kAStar, GlobalPlanParams{}, world);
  GlobalPlanRequest req = Request(map, 1.05, 3.05, 9.05, 3.05);
  req.AddPed(5.05f, 5.05f, 0, 0);  // far from the path: it is the straight 8 m line
  GlobalPlanResult out;
  astar.Plan(req, &out);
  ASSERT_TRUE(out.found);
  const double length = out.path_length_m;
  EXPECT_NEAR(length, 8.0, 1e-9);
  req.remaining_steps = int(std::floor(length * 1.02 / 0.05));  // fits without the slack only
  astar.Plan(req, &out);
  EXPECT_FALSE(out.found);
  EXPECT_EQ(out.fallback, PlanFallback::kTooLong);
  req.remaining_steps = int(std::ceil(length * 1.04 / 0.05));
  astar.Plan(req, &out);
  EXPECT_TRUE(out.found);
}

TEST(GlobalPlanner, BlockedStartEscapes) {
  const PlanningMap map = Room();
  const SocnavConfig world;
  GlobalPlanner ppp(GlobalPlannerKind::kPpp, GlobalPlanParams{}, world);
  GlobalPlanResult out;
  // The robot 0.2 m from a pedestrian: its cell is inside the lethal disc.
  GlobalPlanRequest req = Request(map, 3.05, 3.05, 8.05, 3.05);
  req.AddPed(3.25f, 3.05f, -0.5f, 0);
  ppp.Plan(req, &out);
  EXPECT_TRUE(out.found);
  // The robot inside the inflated band beside a wall.
  ppp.Plan(Request(map, 0.15, 3.05, 8.05, 3.05), &out);
  EXPECT_TRUE(out.found);
  // No passable cell within the escape radius.
  GlobalPlanParams tight;
  tight.start_escape_radius_m = 0.1;
  GlobalPlanner stuck(GlobalPlannerKind::kPpp, tight, world);
  stuck.Plan(req, &out);
  EXPECT_FALSE(out.found);
  EXPECT_EQ(out.fallback, PlanFallback::kStartBlocked);
}

TEST(GlobalPlanner, NoneAndBadConfig) {
  const PlanningMap map = Room();
  const SocnavConfig world;
  GlobalPlanner none(GlobalPlannerKind::kNone, GlobalPlanParams{}, world);
  GlobalPlanResult out;
  none.Plan(Request(map, 1, 3, 9, 3), &out);
  EXPECT_FALSE(out.found);
  EXPECT_EQ(out.fallback, PlanFallback::kNoPlanner);
  EXPECT_EQ(ParseGlobalPlannerKind("ppp"), GlobalPlannerKind::kPpp);
  EXPECT_THROW(ParseGlobalPlannerKind("rrt"), ConfigError);
  GlobalPlanParams bad;
  bad.ppp.weight_far_m = 0.5;
  EXPECT_THROW(GlobalPlanner(GlobalPlannerKind::kPpp, bad, world), ConfigError);
}

}  // namespace
}  // namespace socnav
