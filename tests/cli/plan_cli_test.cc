// `socnav plan` and `socnav bench plan`, run as the binary (SOCNAV_BINARY).
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "envs/episode.h"
#include "envs/map_loaders.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

using testing::RunCommand;

std::string Point(double x, double y) {
  std::ostringstream s;
  s.precision(17);
  s << x << "," << y;
  return s.str();
}

std::string Plan(const std::string& map, const std::string& from, const std::string& to,
                 const std::string& extra = "") {
  return std::string(SOCNAV_BINARY) + " plan " + map + " --from " + from + " --to " + to + " " +
         extra;
}

// A sampled episode on proc:1 gives a start and goal that are surely valid.
struct Proc1 {
  PlanningMap map = BuildPlanningMap(LoadMap("proc:1", ""), 0.25);
  EpisodeSpec episode = [this] {
    AStarPlanner planner;
    return SampleEpisode(map, EpisodeConfig{}, PlannerConfig{}, 4, 0, &planner);
  }();
};

TEST(PlanCli, JsonFoundWithWaypointsEndingAtTheGoal) {
  const Proc1 p;
  const EpisodeSpec& e = p.episode;
  const auto r =
      RunCommand(Plan("proc:1", Point(e.start_x, e.start_y), Point(e.goal_x, e.goal_y), "--json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_TRUE(j.at("found").get<bool>());
  EXPECT_NEAR(j.at("length_m").get<double>(), e.path_length_m, 1e-9);
  EXPECT_GT(j.at("expansions").get<int64_t>(), 0);
  EXPECT_GE(j.at("ms").get<double>(), 0.0);
  const auto& w = j.at("waypoints");
  ASSERT_EQ(w.size(), e.waypoints.size());
  EXPECT_NEAR(w.back()[0].get<double>(), e.goal_x, 1e-12);
  EXPECT_NEAR(w.back()[1].get<double>(), e.goal_y, 1e-12);
  // The four-connected path is at least as long.
  const auto r4 = RunCommand(Plan("proc:1", Point(e.start_x, e.start_y), Point(e.goal_x, e.goal_y),
                                  "--json --connectivity 4"));
  ASSERT_EQ(r4.status, 0) << r4.output;
  EXPECT_GE(nlohmann::json::parse(r4.output).at("length_m").get<double>(), e.path_length_m - 1e-9);
}

TEST(PlanCli, TextOutputAndOverrides) {
  const Proc1 p;
  const EpisodeSpec& e = p.episode;
  const auto r = RunCommand(Plan("proc:1", Point(e.start_x, e.start_y), Point(e.goal_x, e.goal_y),
                                 "planner.waypoint_spacing_m=1.0 --json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("waypoints").size(), size_t(std::ceil(e.path_length_m / 1.0 - 1e-9)));
  const auto text =
      RunCommand(Plan("proc:1", Point(e.start_x, e.start_y), Point(e.goal_x, e.goal_y)));
  ASSERT_EQ(text.status, 0) << text.output;
  EXPECT_NE(text.output.find("waypoints"), std::string::npos) << text.output;
}

TEST(PlanCli, BadStartOrGoalExitsTwoNamingThePoint) {
  const Proc1 p;
  const OccupancyGrid& g = p.map.grid;
  const std::string good = Point(p.episode.goal_x, p.episode.goal_y);
  // Outside the map.
  auto r = RunCommand(Plan("proc:1", "500,0", good));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--from (500, 0) is outside the map"), std::string::npos) << r.output;
  // An occupied cell (the border wall) as the goal.
  ASSERT_EQ(g.at(0, 0), Cell::kOccupied);
  r = RunCommand(Plan("proc:1", good, Point(g.CellCenterX(0), g.CellCenterY(0))));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--to"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("occupied"), std::string::npos) << r.output;
  // A free cell inside the inflation band.
  int32_t band = -1;
  for (int32_t i = 0; i < g.size() && band < 0; ++i)
    if (g.at(i) == Cell::kFree && !p.map.inflated_free[size_t(i)]) band = i;
  ASSERT_GE(band, 0);
  r = RunCommand(Plan(
      "proc:1", Point(g.CellCenterX(band % g.width()), g.CellCenterY(band / g.width())), good));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("inflation band"), std::string::npos) << r.output;
  // A malformed point.
  r = RunCommand(Plan("proc:1", "'1;2'", good));
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("--from"), std::string::npos) << r.output;
}

TEST(PlanCli, IgibsonMapWhenPresent) {
  const auto dir = testing::IgibsonMapsDir();
  if (dir.empty()) GTEST_SKIP() << "iGibson maps not present";
  const PlanningMap map = BuildPlanningMap(LoadMap("Ihlen_1", dir), 0.25);
  AStarPlanner planner;
  const EpisodeSpec e = SampleEpisode(map, EpisodeConfig{}, PlannerConfig{}, 2, 0, &planner);
  const auto r =
      RunCommand("SOCNAV_MAPS=" + dir.string() + " " +
                 Plan("Ihlen_1", Point(e.start_x, e.start_y), Point(e.goal_x, e.goal_y), "--json"));
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_TRUE(j.at("found").get<bool>());
  EXPECT_NEAR(j.at("length_m").get<double>(), e.path_length_m, 1e-9);
}

TEST(BenchPlanCli, JsonFiftyPlans) {
  const auto r = RunCommand(std::string(SOCNAV_BINARY) + " bench plan --json --plans 50");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("plans").get<int>(), 50);
  EXPECT_EQ(j.at("found").get<int>(), 50);
  EXPECT_GT(j.at("median_ms").get<double>(), 0.0);
  EXPECT_GE(j.at("p95_ms").get<double>(), j.at("median_ms").get<double>());
  EXPECT_GT(j.at("expansions_per_plan").get<double>(), 0.0);
  EXPECT_EQ(j.at("maps").size(), 6u);
}

TEST(BenchPlanCli, FallsBackToGeneratedPlansAndSaysSo) {
  const auto r = RunCommand("SOCNAV_MAPS=/nonexistent-socnav-maps " + std::string(SOCNAV_BINARY) +
                            " bench plan --json --plans 20");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  EXPECT_EQ(j.at("source").get<std::string>(), "proc");
  EXPECT_NE(j.at("note").get<std::string>().find("not found"), std::string::npos);
  EXPECT_EQ(j.at("plans").get<int>(), 20);
}

// The `global:` section reaches the planner (and `dwa:` the DWA benchmark); a wrong key is
// refused with the nearest valid one.
TEST(BenchPlanCli, ReadsTheGlobalAndDwaSections) {
  const std::string bin = SOCNAV_BINARY;
  auto expansions = [&](const std::string& extra) {
    const auto r = RunCommand(bin + " bench plan --json --plans 60 --planner ppp --peds 5" + extra);
    EXPECT_EQ(r.status, 0) << r.output;
    return nlohmann::json::parse(r.output).at("expansions_per_plan").get<double>();
  };
  EXPECT_NE(expansions(""), expansions(" global.ppp.sigma_along_m=2.5"));
  const auto bad = RunCommand(bin + " bench plan --plans 5 global.ppp.sigma_alng_m=2");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("sigma_along_m"), std::string::npos) << bad.output;
  const auto dwa = RunCommand(bin + " bench dwa --json --steps 20 dwa.v_sample=5");
  EXPECT_EQ(dwa.status, 2) << dwa.output;
  EXPECT_NE(dwa.output.find("dwa.v_samples"), std::string::npos) << dwa.output;
  const auto ok = RunCommand(bin + " bench dwa --json --steps 20 dwa.v_samples=5");
  EXPECT_EQ(ok.status, 0) << ok.output;
}

}  // namespace
}  // namespace socnav
