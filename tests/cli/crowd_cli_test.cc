// `socnav crowd`: a good scenario writes one CSV row per agent and step; malformed ones exit 2
// with one line naming the file and the problem.
#include <gtest/gtest.h>

#include <cmath>
#include <fstream>
#include <sstream>
#include <string>

#include "tests/test_util.h"

namespace socnav {
namespace {

using testing::RunCommand;
using testing::TempDir;

const char* kGood = R"({
  "time_step": 0.25,
  "defaults": {"neighbor_dist": 15, "max_neighbors": 10, "time_horizon": 10,
               "time_horizon_obst": 10, "radius": 1.5, "max_speed": 2},
  "pref_speed": 1,
  "agents": [{"position": [-10, 0.5], "goal": [10, 0]},
             {"position": [10, 0], "goal": [-10, 0]},
             {"position": [0, -10], "goal": [0, 10]}],
  "obstacles": [[[-1, 4], [1, 4], [1, 6], [-1, 6]], [[3, -3], [4, -2]]]
})";

std::string WriteScenario(const std::filesystem::path& dir, const std::string& name,
                          const std::string& text) {
  const auto path = dir / name;
  std::ofstream(path) << text;
  return path.string();
}

std::string Replace(std::string s, const std::string& from, const std::string& to) {
  const size_t at = s.find(from);
  EXPECT_NE(at, std::string::npos) << from;
  return at == std::string::npos ? s : s.replace(at, from.size(), to);
}

TEST(CrowdCli, WritesTrajectories) {
  const auto dir = TempDir("crowd_good");
  const std::string scenario = WriteScenario(dir, "good.json", kGood);
  const auto out = dir / "traj.csv";
  const auto r = RunCommand(std::string(SOCNAV_BINARY) + " crowd " + scenario +
                            " --steps 40 --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  EXPECT_EQ(line, "step,agent,x,y,vx,vy");
  int rows = 0, last_step = 0;
  double x0 = 0;
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    char comma;
    int step, agent;
    double x, y, vx, vy;
    ss >> step >> comma >> agent >> comma >> x >> comma >> y >> comma >> vx >> comma >> vy;
    ASSERT_FALSE(ss.fail()) << line;
    EXPECT_EQ(agent, rows % 3);
    EXPECT_LE(std::hypot(vx, vy), 2.0 + 1e-5);
    if (agent == 0 && step == 1) x0 = x;
    if (agent == 0 && step == 40) {
      EXPECT_GT(x, x0 + 5.0);  // agent 0 heads for its goal
    }
    last_step = step;
    ++rows;
  }
  EXPECT_EQ(rows, 40 * 3);
  EXPECT_EQ(last_step, 40);
  // The first step moves agent 0 by one time step at (at most) the preferred speed.
  EXPECT_NEAR(x0, -10.0 + 0.25, 0.05);
}

TEST(CrowdCli, MalformedScenariosAreErrors) {
  const auto dir = TempDir("crowd_bad");
  const std::string good = kGood;
  struct Case {
    std::string name, text, expect;
  };
  const std::vector<Case> cases = {
      {"missing_key", Replace(good, "\"pref_speed\": 1,", ""), "missing key 'pref_speed'"},
      {"missing_default", Replace(good, "\"radius\": 1.5, ", ""), "missing key 'defaults.radius'"},
      {"wrong_type", Replace(good, "\"time_step\": 0.25", "\"time_step\": \"fast\""),
       "'time_step' must be a number"},
      {"nan", Replace(good, "\"time_step\": 0.25", "\"time_step\": NaN"), "not valid JSON"},
      {"nan_string", Replace(good, "[10, 0]}", "[\"NaN\", 0]}"),
       "agents[0].goal[0]' must be a number"},
      {"huge", Replace(good, "[10, 0]}", "[1e999, 0]}"), "not valid JSON"},
      {"one_vertex", Replace(good, "[[3, -3], [4, -2]]", "[[3, -3]]"),
       "obstacles[1]' has fewer than 2 vertices"},
      {"bad_point", Replace(good, "[4, -2]]", "[4, -2, 1]]"), "obstacles[1][1]' must be a pair"},
      {"negative", Replace(good, "\"time_step\": 0.25", "\"time_step\": -1"),
       "'time_step' must be > 0"},
      {"fraction", Replace(good, "\"max_neighbors\": 10", "\"max_neighbors\": 2.5"),
       "whole number"},
      {"not_json", "{\"time_step\": ", "not valid JSON"},
  };
  for (const Case& c : cases) {
    const std::string path = WriteScenario(dir, c.name + ".json", c.text);
    const auto r = RunCommand(std::string(SOCNAV_BINARY) + " crowd " + path + " --steps 3 --out " +
                              (dir / "x.csv").string());
    EXPECT_EQ(r.status, 2) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(path), std::string::npos) << c.name << ": " << r.output;
    EXPECT_NE(r.output.find(c.expect), std::string::npos) << c.name << ": " << r.output;
  }
  const auto r =
      RunCommand(std::string(SOCNAV_BINARY) + " crowd " + (dir / "absent.json").string() +
                 " --steps 3 --out " + (dir / "x.csv").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_FALSE(std::filesystem::exists(dir / "x.csv"));
}

}  // namespace
}  // namespace socnav

namespace socnav {
namespace {

// --model sfm: the same scenario moved by the social force model; two agents head-on (0.05 m
// off a common line) pass each other and reach the other's side.
TEST(CrowdCli, SocialForceModelScenario) {
  const auto dir = testing::TempDir("crowd_sfm");
  const std::string scenario = WriteScenario(dir, "headon.json", R"({
  "time_step": 0.1, "pref_speed": 0.5,
  "defaults": {"neighbor_dist": 5, "max_neighbors": 10, "time_horizon": 2,
               "time_horizon_obst": 2, "radius": 0.5, "max_speed": 0.5},
  "agents": [{"position": [-4, 0], "goal": [4, 0]}, {"position": [4, 0.05], "goal": [-4, 0.05]}]
})");
  const auto out = dir / "sfm.csv";
  const auto r =
      testing::RunCommand(std::string(SOCNAV_BINARY) + " crowd " + scenario +
                          " --steps 250 --model sfm --sfm-preset lightsfm --out " + out.string());
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("sfm, lightsfm"), std::string::npos) << r.output;
  std::ifstream in(out);
  std::string line;
  std::getline(in, line);
  double x[2] = {0, 0};
  while (std::getline(in, line)) {
    std::istringstream ss(line);
    char comma;
    int step, agent;
    double px;
    ss >> step >> comma >> agent >> comma >> px;
    x[agent] = px;
  }
  EXPECT_GT(x[0], 3.0);
  EXPECT_LT(x[1], -3.0);
  const auto bad = testing::RunCommand(std::string(SOCNAV_BINARY) + " crowd " + scenario +
                                       " --steps 5 --model boids --out " + out.string());
  EXPECT_EQ(bad.status, 2) << bad.output;
}

// Groups: two agents of one group walk 8 m together to their leader's goal, under both models,
// while a third agent walks alone the other way; a bad group id is exit 2.
TEST(CrowdCli, GroupsWalkTogetherToTheirLeadersGoal) {
  const auto dir = testing::TempDir("crowd_groups");
  const std::string scenario = WriteScenario(dir, "group.json", R"({
  "time_step": 0.1, "pref_speed": 0.5,
  "defaults": {"neighbor_dist": 5, "max_neighbors": 10, "time_horizon": 2,
               "time_horizon_obst": 2, "radius": 0.3, "max_speed": 0.5},
  "agents": [{"position": [-4, 0], "goal": [4, 0], "group": 7},
             {"position": [-5, 1.5], "group": 7},
             {"position": [4, 3], "goal": [-4, 3]}]
})");
  for (const char* model : {"orca", "sfm"}) {
    const auto out = dir / (std::string(model) + ".csv");
    const auto r = RunCommand(std::string(SOCNAV_BINARY) + " crowd " + scenario +
                              " --steps 300 --model " + model + " --out " + out.string());
    ASSERT_EQ(r.status, 0) << r.output;
    std::ifstream in(out);
    std::string line;
    std::getline(in, line);
    double x[3] = {0, 0, 0}, y[3] = {0, 0, 0}, widest = 0;
    while (std::getline(in, line)) {
      std::istringstream ss(line);
      char comma;
      int step, agent;
      ss >> step >> comma >> agent >> comma >> x[agent] >> comma >> y[agent];
      if (agent == 1 && step > 20) widest = std::max(widest, std::hypot(x[1] - x[0], y[1] - y[0]));
    }
    // Both reached the leader's goal, side by side or close behind.
    EXPECT_LT(std::hypot(x[0] - 4, y[0]), 1.5) << model;
    EXPECT_LT(std::hypot(x[1] - 4, y[1]), 1.5) << model;
    EXPECT_LT(widest, 2.0) << model;  // together all the way
    EXPECT_LT(x[2], -3.0) << model;   // and the one alone walked its own way
  }
  const std::string bad = WriteScenario(dir, "bad.json", R"({
  "time_step": 0.1, "pref_speed": 0.5,
  "defaults": {"neighbor_dist": 5, "max_neighbors": 10, "time_horizon": 2,
               "time_horizon_obst": 2, "radius": 0.3, "max_speed": 0.5},
  "agents": [{"position": [-4, 0], "goal": [4, 0], "group": 1.5}]
})");
  const auto r = RunCommand(std::string(SOCNAV_BINARY) + " crowd " + bad + " --steps 5 --out " +
                            (dir / "bad.csv").string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("group"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace socnav
