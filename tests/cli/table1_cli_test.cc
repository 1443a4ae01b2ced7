// experiments/table1/run.sh end to end at a tiny budget: the plumbing (training, export,
// evaluation of every row, the table), not the numbers.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "core/files.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
const std::string kBin = SOCNAV_BINARY;
const std::string kSrc = SOCNAV_SOURCE_DIR;

nlohmann::json ReadJson(const fs::path& p) { return nlohmann::json::parse(ReadFile(p)); }

TEST(Table1Cli, RegeneratesEveryRowAndEachPolicyReproducesItsRow) {
  if (!fs::is_directory(testing::IgibsonMapsDir())) GTEST_SKIP() << "no iGibson maps";
  const fs::path out = testing::TempDir("table1_cli");
  // Tiny networks and budgets; evaluations of 3 pedestrians, both modes, short episodes.
  const std::string eval_set = " --eval-set episode.max_steps=40 --eval-set eval.peds=[3]";
  const std::string command =
      "bash " + kSrc + "/experiments/table1/run.sh --seeds 1 --budget-steps 600 --episodes 1" +
      " --socnav " + kBin + " --out " + out.string() + eval_set +
      " learner.encoder=vector learner.hidden=[16,16] learner.batch_size=16"
      " replay.capacity=2000 train.num_envs=4 train.warmup_steps=200 train.log_interval=200"
      " checkpoint.interval_steps=300 validation.interval_steps=300 validation.episodes=1"
      " validation.num_envs=2 validation.baselines=[] episode.max_steps=60";
  const auto r = RunCommand(command);
  ASSERT_EQ(r.status, 0) << r.output;

  const nlohmann::json table = ReadJson(out / "results" / "table1.json");
  EXPECT_TRUE(table["missing"].empty()) << table["missing"];
  ASSERT_EQ(table["rows"].size(), 14u);
  const std::string md = ReadFile(out / "results" / "table1.md");
  for (const char* label : {"| RRL+PPP |", "| RRL′+A* |", "| RL baseline+PPP |", "| DWA |"})
    EXPECT_NE(md.find(label), std::string::npos) << label << "\n" << md;
  for (const auto& [row, entry] : table["rows"].items()) {
    ASSERT_EQ(entry["runs"].size(), 1u) << row;
    EXPECT_EQ(entry["runs"][0]["episodes"], 6 * 2) << row;  // 6 test scenes x 2 modes
  }
  for (const char* p : {"rrl", "rrl-astar", "rrl-ppp", "rl-baseline", "memory"}) {
    const fs::path policy = out / "results" / "policies" / (std::string(p) + "-s0.ckpt");
    ASSERT_TRUE(fs::is_regular_file(policy)) << policy;
    EXPECT_LT(fs::file_size(policy), fs::file_size(out / "train" / (std::string(p) + "-s0") /
                                                   "checkpoints" / "best.ckpt"));
    const fs::path record = out / "results" / "runs" / (std::string(p) + "-s0");
    for (const char* f : {"config.yaml", "validation.jsonl", "version", "train.json"})
      EXPECT_TRUE(fs::is_regular_file(record / f)) << record / f;
  }

  // Each run records the binary that trained it (socnav --version: socnav <commit>[-dirty]).
  const std::string version = ReadFile(out / "train" / "rrl-s0" / "version");
  EXPECT_EQ(version.rfind("socnav ", 0), 0u) << version;
  EXPECT_EQ(version, RunCommand(kBin + " --version").output);

  // The evaluations are kept with the results, one summary per row and seed.
  EXPECT_TRUE(fs::is_regular_file(out / "results" / "eval" / "memory-ppp-s0" / "summary.json"));
  EXPECT_TRUE(fs::is_regular_file(out / "results" / "eval" / "dwa" / "summary.json"));

  // A committed policy reproduces its row: the memory policy needs no sensor override.
  const auto again = RunCommand(kBin + " eval " + kSrc + "/configs/eval/table1.yaml" +
                                " eval.episodes=1 episode.max_steps=40 eval.peds=[3] --local sac:" +
                                (out / "results" / "policies" / "memory-s0.ckpt").string() +
                                " --global ppp --quiet --out " + (out / "again").string());
  ASSERT_EQ(again.status, 0) << again.output;
  const nlohmann::json summary = ReadJson(out / "again" / "summary.json");
  const nlohmann::json& row = table["rows"]["memory-ppp"]["runs"][0];
  for (const char* m : {"sr", "ts", "psv", "co", "to"})
    EXPECT_EQ(summary["pooled"][m], row[m]) << m;

  // Run again: everything is done, nothing is redone, the table is the same.
  const auto resumed = RunCommand(command);
  ASSERT_EQ(resumed.status, 0) << resumed.output;
  EXPECT_EQ(resumed.output.find("table1: train"), std::string::npos) << resumed.output;
  EXPECT_EQ(resumed.output.find("table1: eval"), std::string::npos) << resumed.output;
  EXPECT_EQ(ReadJson(out / "results" / "table1.json"), table);

  // A run whose folder is gone (an earlier machine's) but whose policy is committed is not
  // trained again; its rows are evaluated from the policy, to the same figures and wall time.
  fs::remove_all(out / "train" / "rrl-s0");
  fs::remove_all(out / "eval" / "rrl-s0");
  fs::remove_all(out / "results" / "eval" / "rrl-s0");
  const auto from_policy = RunCommand(command);
  ASSERT_EQ(from_policy.status, 0) << from_policy.output;
  EXPECT_EQ(from_policy.output.find("table1: train"), std::string::npos) << from_policy.output;
  EXPECT_NE(from_policy.output.find("table1: eval rrl-s0 "), std::string::npos)
      << from_policy.output;
  EXPECT_EQ(ReadJson(out / "results" / "table1.json"), table);
}

}  // namespace
}  // namespace socnav
