#include "envs/crowd.h"

#include <gtest/gtest.h>

#include <cmath>

#include "envs/batch_env.h"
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
    table.Add(
        std::make_shared<ObstacleSet>(BuildObstacleSetFromGrid(map.grid, OrcaObstacleReach(orca))));
  }
  // A free cell centre of the largest component, for the robot.
  void RobotCell(double* x, double* y) {
    const int c = map.components.largest();
    const int32_t cell = map.component_cells[map.component_offsets[c]];
    *x = map.grid.CellCenterX(cell % map.grid.width());
    *y = map.grid.CellCenterY(cell / map.grid.width());
  }
  // One uncooperative pedestrian (slot 1) in `one_state` / `one_paths`: one env, capacity 2.
  CrowdState one_state{1, 2};
  PedPaths one_paths{1, 2};
  Rng one_rng{9};
  void SpawnOne() {
    double rx, ry;
    RobotCell(&rx, &ry);
    SpawnCrowd(map, ped_map, crowd, orca, 0, 1, false, rx, ry, one_rng, planner, one_state,
               one_paths);
  }
  void UpdateOne() {
    UpdatePedestrians(ped_map, crowd, orca, 0, one_rng, planner, one_state, one_paths);
  }
};

TEST_F(CrowdFixture, SpawnPlacesPedestriansOnFreeCellsAwayFromTheRobot) {
  CrowdState state(1, 8);
  PedPaths paths(1, 8);
  double rx, ry;
  RobotCell(&rx, &ry);
  Rng rng(3);
  SpawnCrowd(map, ped_map, crowd, orca, 0, 6, /*cooperative=*/true, rx, ry, rng, planner, state,
             paths);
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
    UpdatePedestrians(ped_map, crowd, orca, 0, rng, planner, state, paths);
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
  SpawnOne();
  const int before = one_paths.goals_assigned[1];
  // Not moving at all: a new goal after exactly stuck_steps steps.
  for (int t = 0; t < crowd.stuck_steps - 1; ++t) UpdateOne();
  EXPECT_EQ(one_paths.goals_assigned[1], before);
  UpdateOne();
  EXPECT_EQ(one_paths.goals_assigned[1], before + 1);
  EXPECT_EQ(one_paths.stuck[1], 0);
}

// A pedestrian held in place by ORCA jitters: most steps a few millimetres, every third a
// twitch of 9 mm (seen in a deadlock at a doorway). It never gets 0.1 m away, so it is stuck;
// a per-step test (moved under 5 mm) would restart its count at every twitch.
TEST_F(CrowdFixture, JitteringPedestrianIsStuck) {
  SpawnOne();
  const int before = one_paths.goals_assigned[1];
  const float x0 = one_state.px[1];
  for (int t = 0; t < crowd.stuck_steps; ++t) {
    one_state.px[1] = x0 + ((t % 3 == 2) ? 0.009f : (t % 2 ? 0.003f : -0.003f));
    UpdateOne();
  }
  EXPECT_EQ(one_paths.goals_assigned[1], before + 1);
}

// A pedestrian that walks slowly but steadily (0.1 m in fewer than stuck_steps steps) is not.
TEST_F(CrowdFixture, SlowWalkerIsNotStuck) {
  SpawnOne();
  // Keep it far from its waypoint so that arrival cannot assign goals either.
  one_paths.wp_x[1 * PedPaths::kMaxWaypoints] = one_state.px[1] + 1000.f;
  one_paths.wp_count[1] = 1;
  one_paths.wp_next[1] = 0;
  const int before = one_paths.goals_assigned[1];
  for (int t = 0; t < 10 * crowd.stuck_steps; ++t) {
    one_state.px[1] += 0.006f;  // 6 mm a step: 0.1 m in 17 steps
    UpdateOne();
  }
  EXPECT_EQ(one_paths.goals_assigned[1], before);
}

// crowd.step_aside_after_s: a pedestrian held up steps to its right for step_aside_for_s, at half
// its preferred speed, then heads for its waypoint again; before stuck_steps would give up.
TEST_F(CrowdFixture, HeldUpPedestrianStepsAsideThenWalksOn) {
  crowd.step_aside_after_s = 1.0;  // 10 steps
  crowd.step_aside_for_s = 0.5;    // 5 steps
  SpawnOne();
  // The next waypoint 5 m along +x, far enough that it is not reached.
  one_paths.wp_x[1 * PedPaths::kMaxWaypoints] = one_state.px[1] + 5.f;
  one_paths.wp_y[1 * PedPaths::kMaxWaypoints] = one_state.py[1];
  one_paths.wp_count[1] = 1;
  one_paths.wp_next[1] = 0;
  const int goals = one_paths.goals_assigned[1];
  auto pref = [&] {
    SetPreferredVelocities(orca, 0, one_state, one_paths);
    return std::pair<float, float>{one_state.pref_vx[1], one_state.pref_vy[1]};
  };
  EXPECT_GT(pref().first, 0.f);             // walking along +x
  for (int t = 0; t < 9; ++t) UpdateOne();  // held in place
  EXPECT_EQ(one_paths.asides[1], 0);
  EXPECT_GT(pref().first, 0.f);
  UpdateOne();
  EXPECT_EQ(one_paths.asides[1], 1);
  const auto [ax, ay] = pref();
  EXPECT_NEAR(ax, 0.f, 1e-6);  // to its right of +x: -y, at half speed
  EXPECT_NEAR(ay, -0.5f * float(orca.pref_speed), 1e-6);
  for (int t = 0; t < 5; ++t) UpdateOne();
  EXPECT_GT(pref().first, 0.f);  // on its way again
  EXPECT_NEAR(pref().second, 0.f, 1e-6);
  EXPECT_EQ(one_paths.asides[1], 1);  // once per no-progress window
  EXPECT_EQ(one_paths.goals_assigned[1], goals);
  // Still held: stuck_steps gives up on the goal as before.
  for (int t = 15; t < crowd.stuck_steps; ++t) UpdateOne();
  EXPECT_EQ(one_paths.goals_assigned[1], goals + 1);
}

TEST(StepAside, MustComeBeforeTheStuckLimit) {
  WorldConfig c;
  c.crowd.step_aside_after_s = 1.9;  // 19 of the 20 stuck steps: fine
  EXPECT_NO_THROW(CheckWorldConfig(c));
  c.crowd.step_aside_after_s = 2.0;
  EXPECT_THROW(CheckWorldConfig(c), ConfigError);
}

TEST_F(CrowdFixture, StepAsideIsOffByDefault) {
  SpawnOne();
  for (int t = 0; t < 3 * crowd.stuck_steps; ++t) UpdateOne();
  EXPECT_EQ(one_paths.asides[1], 0);
  EXPECT_EQ(one_paths.aside_steps[1], 0);
}

}  // namespace
}  // namespace socnav
