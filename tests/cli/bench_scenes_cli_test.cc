// Every benchmark takes the one scene argument (--scenes SPEC): an iGibson name, a ROS
// map_server map at a resolution other than the iGibson maps' 0.1 m/px, and generated plans.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>

#include "tests/test_util.h"

namespace socnav {
namespace {

using testing::RunCommand;
const std::string kBin = SOCNAV_BINARY;

std::vector<std::string> Scenes() {
  static const std::string ros =
      testing::WriteRosRoom(testing::TempDir("bench_scenes"), 0.05).string();
  std::vector<std::string> s = {ros, "proc:7:18"};
  if (!testing::IgibsonMapsDir().empty()) s.push_back("Beechwood_0");
  return s;
}

nlohmann::json Bench(const std::string& args) {
  const auto r = RunCommand(kBin + " bench " + args + " --json");
  EXPECT_EQ(r.status, 0) << args << "\n" << r.output;
  return r.status == 0 ? nlohmann::json::parse(r.output) : nlohmann::json();
}

TEST(BenchScenesCli, EnvDwaAndPlanRunOnEveryKindOfScene) {
  for (const std::string& scenes : Scenes()) {
    const auto env = Bench("env --envs 4 --threads 1 --peds 3 --steps 30 --scenes " + scenes);
    EXPECT_GT(env.value("env_steps_per_s", 0.0), 0) << scenes;
    EXPECT_EQ(env.value("maps", ""), scenes);
    const auto dwa = Bench("dwa --envs 2 --threads 1 --peds 2 --steps 10 --scenes " + scenes);
    EXPECT_GT(dwa.value("decisions_per_s", 0.0), 0) << scenes;
    const auto plan = Bench("plan --plans 5 --scenes " + scenes);
    EXPECT_EQ(plan.value("plans", 0), 5) << scenes;
    ASSERT_TRUE(plan.contains("maps")) << scenes;
    EXPECT_EQ(plan["maps"], nlohmann::json::array({scenes}));
  }
}

TEST(BenchScenesCli, TrainRunsOnARosMapAtFiveCentimetres) {
  const std::string ros = Scenes().front();
  const auto j = Bench("train --seconds 4 --warmup 200 --replay 2000 --scenes " + ros +
                       " learner.encoder=vector learner.hidden=[32,32] learner.batch_size=32"
                       " train.num_envs=4 validation.interval_steps=0");
  EXPECT_GT(j.value("env_steps_per_s", 0.0), 0) << j.dump();
  EXPECT_EQ(j.value("scenes", ""), ros);
}

TEST(BenchScenesCli, UnlimitedScenesBuildTheirLayoutsAheadOfTheResets) {
  const auto set = testing::TempDir("bench_unlimited") / "set.yaml";
  std::ofstream(set) << "name: u\nsplits:\n  train: [\"gen:caves:*\", proc:7:18]\n"
                        "  test: [\"gen:caves:*\"]\n";
  const auto env = Bench("env --envs 4 --threads 1 --peds 3 --steps 200 --scenes " + set.string() +
                         " episode.max_steps=20");
  EXPECT_GT(env.value("episodes_finished", 0), 20) << env.dump();
  EXPECT_GT(env.value("layouts_prefetched", 0), 10) << env.dump();
  // A planner benchmark plans on fixed maps: an unlimited entry is one clear message.
  const auto r = RunCommand(kBin + " bench plan --plans 5 --scenes " + set.string());
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("new layout every episode"), std::string::npos) << r.output;
}

TEST(BenchScenesCli, AMissingMapIsOneMessage) {
  const auto r = RunCommand(kBin + " bench env --steps 5 --scenes /no/such/map.yaml");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("/no/such/map.yaml"), std::string::npos) << r.output;
}

}  // namespace
}  // namespace socnav
