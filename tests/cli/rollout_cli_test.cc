#include <gtest/gtest.h>

#include <nlohmann/json.hpp>

#include "tests/test_util.h"

namespace socnav {
namespace {

using testing::RunCommand;
const std::string kBin = SOCNAV_BINARY;

TEST(RolloutCli, JsonRecordsForEachEpisode) {
  const auto r = RunCommand(
      kBin +
      " rollout proc:4:16 --policy straight --episodes 4 --seed 3 --peds 2 --json 2>/dev/null");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  ASSERT_EQ(j.size(), 4u);
  for (const auto& e : j) {
    EXPECT_EQ(e["scene"], "proc:4:16");
    EXPECT_EQ(e["peds"], 2);
    EXPECT_EQ(int(e["success"].get<bool>()) + int(e["collision"].get<bool>()) +
                  int(e["timeout"].get<bool>()),
              1);
    EXPECT_GT(e["steps"].get<int>(), 0);
  }
  // Same seed, same records; another seed, other records.
  EXPECT_EQ(
      RunCommand(
          kBin +
          " rollout proc:4:16 --policy straight --episodes 4 --seed 3 --peds 2 --json 2>/dev/null")
          .output,
      r.output);
  EXPECT_NE(
      RunCommand(
          kBin +
          " rollout proc:4:16 --policy straight --episodes 4 --seed 4 --peds 2 --json 2>/dev/null")
          .output,
      r.output);
}

TEST(RolloutCli, StraightBeatsRandomOnAnEmptyPlan) {
  const auto s = nlohmann::json::parse(
      RunCommand(kBin + " rollout proc:4:16 --policy straight --episodes 6 --peds 0 --json")
          .output);
  const auto r = nlohmann::json::parse(
      RunCommand(kBin + " rollout proc:4:16 --policy random --episodes 6 --peds 0 --json").output);
  int s_ok = 0, r_ok = 0;
  for (const auto& e : s) s_ok += e["success"].get<bool>();
  for (const auto& e : r) r_ok += e["success"].get<bool>();
  EXPECT_GE(s_ok, 4);  // following the waypoints mostly arrives (walls corners may block a few)
  EXPECT_GT(s_ok, r_ok);
}

TEST(RolloutCli, BadInputExitsTwo) {
  auto r = RunCommand(kBin + " rollout no_such_scene_xyz --episodes 1");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("socnav: error:"), std::string::npos) << r.output;
  r = RunCommand(kBin + " rollout proc:1 --episodes 1 crowd.peds_mx=3");
  EXPECT_EQ(r.status, 2);
  EXPECT_NE(r.output.find("did you mean 'crowd.peds_max'"), std::string::npos) << r.output;
}

TEST(BenchEnvCli, JsonHasTheKeys) {
  const auto r =
      RunCommand(kBin + " bench env --envs 4 --threads 1 --peds 3 --steps 20 --maps proc --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output);
  for (const char* k : {"env_steps_per_s", "envs", "threads", "peds", "steps"})
    EXPECT_TRUE(j.contains(k)) << k;
  EXPECT_GT(j["env_steps_per_s"].get<double>(), 0);
  EXPECT_EQ(j["envs"], 4);
}

}  // namespace
}  // namespace socnav
