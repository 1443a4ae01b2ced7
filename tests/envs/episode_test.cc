#include "envs/episode.h"

#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <string>

#include "core/error.h"
#include "envs/map_loaders.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

// Two rooms with walls all round and no door between them: 10 x 10 m and 10 x 4 m interiors.
OccupancyGrid TwoRooms() {
  OccupancyGrid g(160, 110, 0.1, MapOrigin{-8.0, -5.5, 0}, Cell::kOccupied);
  auto carve = [&](int x0, int y0, int x1, int y1) {
    for (int y = y0; y < y1; ++y)
      for (int x = x0; x < x1; ++x) g.set(x, y, Cell::kFree);
  };
  carve(2, 2, 102, 102);    // room A
  carve(110, 2, 150, 102);  // room B, 4 m wide
  g.name = "two-rooms";
  return g;
}

void ExpectValidEpisode(const PlanningMap& map, const EpisodeConfig& ec, const EpisodeSpec& e) {
  const OccupancyGrid& g = map.grid;
  int sx, sy, gx, gy;
  ASSERT_TRUE(g.WorldToCell(e.start_x, e.start_y, &sx, &sy));
  ASSERT_TRUE(g.WorldToCell(e.goal_x, e.goal_y, &gx, &gy));
  EXPECT_EQ(g.Index(sx, sy), e.start_cell);
  EXPECT_EQ(g.Index(gx, gy), e.goal_cell);
  EXPECT_DOUBLE_EQ(e.start_x, g.CellCenterX(sx));
  EXPECT_DOUBLE_EQ(e.goal_y, g.CellCenterY(gy));
  EXPECT_TRUE(map.inflated_free[size_t(e.start_cell)]);
  EXPECT_TRUE(map.inflated_free[size_t(e.goal_cell)]);
  EXPECT_EQ(map.components.labels[size_t(e.start_cell)],
            map.components.labels[size_t(e.goal_cell)]);
  EXPECT_GE(e.path_length_m, ec.min_path_m);
  EXPECT_LE(e.path_length_m, ec.max_path_m);
  EXPECT_GE(e.start_yaw, -M_PI);
  EXPECT_LT(e.start_yaw, M_PI);
  EXPECT_GE(e.tries, 1);
  // The geodesic length is the A* length between the two cells (a fresh planner agrees).
  AStarPlanner fresh;
  GridPath p;
  fresh.Plan(map.cost, e.start_cell, e.goal_cell, &p);
  ASSERT_TRUE(p.found);
  EXPECT_NEAR(p.length_cells * g.resolution(), e.path_length_m, 1e-9);
  // Waypoints: the goal last, one per 0.5 m before it.
  ASSERT_FALSE(e.waypoints.empty());
  EXPECT_EQ(e.waypoints.back().x, e.goal_x);
  EXPECT_EQ(e.waypoints.back().y, e.goal_y);
  EXPECT_EQ(e.waypoints.size(), size_t(std::ceil(e.path_length_m / 0.5 - 1e-9)));
  for (const Waypoint& w : e.waypoints) EXPECT_TRUE(g.IsFreeAt(w.x, w.y));
}

bool SameEpisode(const EpisodeSpec& a, const EpisodeSpec& b) {
  return a.start_cell == b.start_cell && a.goal_cell == b.goal_cell && a.start_yaw == b.start_yaw &&
         a.tries == b.tries && a.waypoints.size() == b.waypoints.size();
}

void CheckSampler(const PlanningMap& map, int episodes) {
  EpisodeConfig ec;
  PlannerConfig pc;
  AStarPlanner planner;
  for (int i = 0; i < episodes; ++i) {
    const EpisodeSpec e = SampleEpisode(map, ec, pc, 11, uint64_t(i), &planner);
    ExpectValidEpisode(map, ec, e);
    // Same (seed, index) -> the same episode, whatever was sampled in between.
    AStarPlanner other;
    EXPECT_TRUE(SameEpisode(e, SampleEpisode(map, ec, pc, 11, uint64_t(i), &other)));
    // Another seed or index -> another episode (ties are vanishingly unlikely).
    EXPECT_FALSE(SameEpisode(e, SampleEpisode(map, ec, pc, 12, uint64_t(i), &planner)));
    EXPECT_FALSE(SameEpisode(e, SampleEpisode(map, ec, pc, 11, uint64_t(i) + 1000, &planner)));
  }
}

TEST(PlanningMap, BucketsCellsByComponent) {
  const PlanningMap map = BuildPlanningMap(TwoRooms(), 0.25);
  EXPECT_EQ(map.grid.name, "two-rooms");
  ASSERT_EQ(map.components.count(), 2);
  // Inflation 0.25 m removes 2 cells along each wall: (100-4) x (100-4) and (40-4) x (100-4).
  EXPECT_EQ(map.free_cells.size(), size_t(96 * 96 + 36 * 96));
  ASSERT_EQ(map.component_offsets.size(), 3u);
  EXPECT_EQ(map.component_offsets.back(), int32_t(map.free_cells.size()));
  for (int c = 0; c < 2; ++c) {
    EXPECT_EQ(map.component_offsets[c + 1] - map.component_offsets[c], map.components.sizes[c]);
    for (int32_t k = map.component_offsets[c]; k < map.component_offsets[c + 1]; ++k)
      EXPECT_EQ(map.components.labels[size_t(map.component_cells[size_t(k)])], c);
  }
  for (size_t i = 0; i < map.inflated_free.size(); ++i)
    ASSERT_EQ(map.cost.Passable(int32_t(i)), map.inflated_free[i] != 0) << i;
}

TEST(SampleEpisode, HandMadeRoomsConstraintsAndDeterminism) {
  CheckSampler(BuildPlanningMap(TwoRooms(), 0.25), 40);
}

TEST(SampleEpisode, StartIsUniformOverFreeCells) {
  // With no length constraint the start lands in room B in proportion to its cells (36/132).
  const PlanningMap map = BuildPlanningMap(TwoRooms(), 0.25);
  EpisodeConfig ec;
  ec.min_path_m = 0;
  ec.max_path_m = 1000;
  AStarPlanner planner;
  const int n = 2000;
  int in_b = 0;
  for (int i = 0; i < n; ++i) {
    const EpisodeSpec e = SampleEpisode(map, ec, PlannerConfig{}, 5, uint64_t(i), &planner);
    EXPECT_EQ(map.components.labels[size_t(e.start_cell)],
              map.components.labels[size_t(e.goal_cell)]);
    in_b += e.start_x > 2.0;
  }
  EXPECT_NEAR(double(in_b) / n, 36.0 / 132.0, 0.04);
}

TEST(SampleEpisode, GeneratedPlan) {
  CheckSampler(BuildPlanningMap(LoadMap("proc:3", ""), 0.25), 30);
}

TEST(SampleEpisode, IgibsonTestMaps) {
  const std::filesystem::path dir = testing::IgibsonMapsDir();
  if (dir.empty()) GTEST_SKIP() << "iGibson maps not present";
  for (const char* scene :
       {"Beechwood_1", "Benevolence_2", "Ihlen_1", "Wainscott_1", "Merom_1", "Pomaria_2"}) {
    SCOPED_TRACE(scene);
    CheckSampler(BuildPlanningMap(LoadMap(scene, dir), 0.25), 10);
  }
}

TEST(SampleEpisode, FourConnectedPlannerGivesFourConnectedLengths) {
  const PlanningMap map = BuildPlanningMap(TwoRooms(), 0.25);
  AStarPlanner four(Connectivity::kFour);
  const EpisodeSpec e = SampleEpisode(map, EpisodeConfig{}, PlannerConfig{}, 1, 0, &four);
  GridPath p;
  four.Plan(map.cost, e.start_cell, e.goal_cell, &p);
  EXPECT_NEAR(p.length_cells * 0.1, e.path_length_m, 1e-9);
  // In an open room the 4-connected length is the Manhattan distance.
  EXPECT_NEAR(e.path_length_m, std::abs(e.start_x - e.goal_x) + std::abs(e.start_y - e.goal_y),
              1e-9);
}

TEST(SampleEpisode, ImpossibleLengthsThrowNamingTheMap) {
  const PlanningMap map = BuildPlanningMap(TwoRooms(), 0.25);
  EpisodeConfig ec;
  ec.min_path_m = 40;  // longer than any path in either room
  ec.max_path_m = 50;
  ec.max_sample_tries = 500;
  AStarPlanner planner;
  try {
    SampleEpisode(map, ec, PlannerConfig{}, 1, 0, &planner);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("two-rooms"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("500 tries"), std::string::npos) << e.what();
  }
  ec.min_path_m = 9;
  ec.max_path_m = 8;
  EXPECT_THROW(SampleEpisode(map, ec, PlannerConfig{}, 1, 0, &planner), ConfigError);
}

TEST(SampleEpisode, NoFreeCellThrows) {
  // One free cell in a solid block: the 0.25 m inflation leaves nothing.
  OccupancyGrid g(10, 10, 0.1, MapOrigin{}, Cell::kOccupied);
  g.set(5, 5, Cell::kFree);
  g.name = "cramped";
  const PlanningMap map = BuildPlanningMap(g, 0.25);
  ASSERT_TRUE(map.free_cells.empty());
  AStarPlanner planner;
  try {
    SampleEpisode(map, EpisodeConfig{}, PlannerConfig{}, 1, 0, &planner);
    FAIL() << "expected InputError";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("cramped"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace socnav
