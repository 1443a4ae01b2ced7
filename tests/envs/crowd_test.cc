#include "envs/crowd.h"

#include <gtest/gtest.h>

#include <cmath>

#include "envs/map_loaders.h"

namespace socnav {
namespace {

struct CrowdFixture : ::testing::Test {
  PlanningMap map = BuildPlanningMap(LoadMap("proc:21:16", ""), 0.25);
  PlanningMap ped_map = BuildPlanningMap(LoadMap("proc:21:16", ""), 0.55);
  OrcaConfig orca;
  CrowdConfig crowd;
  ObstacleSetTable table;
  AStarPlanner planner;
  void SetUp() override {
    table.Add(std::make_shared<ObstacleSet>(BuildObstacleSetFromGrid(map.grid, OrcaObstacleReach(orca))));
  }
  // A free cell centre of the largest component, for the robot.
  void RobotCell(double* x, double* y) {
    const int c = map.components.largest();
    const int32_t cell = map.component_cells[map.component_offsets[c]];
    *x = map.grid.CellCenterX(cell % map.grid.width());
    *y = map.grid.CellCenterY(cell / map.grid.width());
  }
};

TEST_F(CrowdFixture, SpawnPlacesPedestriansOnFreeCellsAwayFromTheRobot) {
  CrowdState state(1, 8);
  PedPaths paths(1, 8);
  double rx, ry;
  RobotCell(&rx, &ry);
  Rng rng(3);
  SpawnCrowd(map, ped_map, crowd, orca, 0, 6, /*cooperative=*/true, rx, ry, rng, planner, state, paths);
  EXPECT_TRUE(state.active[0]);
  EXPECT_TRUE(state.external[0]);
  for (int i = 1; i <= 6; ++i) {
    EXPECT_TRUE(state.active[i]);
    EXPECT_FALSE(state.external[i]);
    EXPECT_GE(std::hypot(state.px[i] - rx, state.py[i] - ry), crowd.spawn_robot_clearance_m);
    int cx, cy;
    ASSERT_TRUE(map.grid.WorldToCell(state.px[i], state.py[i], &cx, &cy));
    EXPECT_TRUE(ped_map.inflated_free[ped_map.grid.Index(cx, cy)]);
    EXPECT_GT(paths.wp_count[i], 0) << "pedestrian " << i << " has no path";
  }
  EXPECT_FALSE(state.active[7]);
  // Uncooperative: the robot is invisible to ORCA.
  SpawnCrowd(map, ped_map, crowd, orca, 0, 2, false, rx, ry, rng, planner, state, paths);
  EXPECT_FALSE(state.active[0]);
}

TEST_F(CrowdFixture, PedestriansWalkTheirPathsAndGetNewGoals) {
  CrowdState state(1, 4);
  PedPaths paths(1, 4);
  OrcaWorkspace ws(table, state, 1);
  double rx, ry;
  RobotCell(&rx, &ry);
  Rng rng(5);
  SpawnCrowd(map, ped_map, crowd, orca, 0, 3, false, rx, ry, rng, planner, state, paths);
  state.obstacle_set[0] = 0;
  float px[4], py[4];
  double walked = 0;
  for (int t = 0; t < 1500; ++t) {
    for (int i = 0; i < 4; ++i) px[i] = state.px[i], py[i] = state.py[i];
    SetPreferredVelocities(orca, 0, state, paths);
    OrcaStep(orca, table, state, ws);
    UpdatePedestrians(ped_map, crowd, orca, 0, px, py, rng, planner, state, paths);
    for (int i = 1; i < 4; ++i) {
      walked += std::hypot(state.px[i] - px[i], state.py[i] - py[i]);
      // Never inside a wall.
      EXPECT_TRUE(map.grid.IsFreeAt(state.px[i], state.py[i])) << "t=" << t << " ped " << i;
    }
  }
  // 3 pedestrians for 150 s at up to 0.5 m/s: they keep moving (well over half the time).
  EXPECT_GT(walked, 3 * 150 * 0.5 * 0.5);
  // Arrivals (or stuck detection) gave every pedestrian several goals.
  for (int i = 1; i < 4; ++i) EXPECT_GE(paths.goals_assigned[i], 3) << i;
  // ... but not many more than walking allows: their paths are passable for their radius, so
  // goals are rarely abandoned as stuck (a goal takes ~100+ steps to reach; stuck churn would
  // reassign every 20).
  for (int i = 1; i < 4; ++i) EXPECT_LE(paths.goals_assigned[i], 1500 / 60) << i;
}

TEST_F(CrowdFixture, StuckPedestrianGetsANewGoal) {
  CrowdState state(1, 2);
  PedPaths paths(1, 2);
  double rx, ry;
  RobotCell(&rx, &ry);
  Rng rng(9);
  SpawnCrowd(map, ped_map, crowd, orca, 0, 1, false, rx, ry, rng, planner, state, paths);
  const int before = paths.goals_assigned[1];
  float px[2] = {state.px[0], state.px[1]}, py[2] = {state.py[0], state.py[1]};
  // Not moving at all for stuck_steps steps.
  for (int t = 0; t < crowd.stuck_steps; ++t)
    UpdatePedestrians(ped_map, crowd, orca, 0, px, py, rng, planner, state, paths);
  EXPECT_EQ(paths.goals_assigned[1], before + 1);
  EXPECT_EQ(paths.stuck[1], 0);
}

}  // namespace
}  // namespace socnav
