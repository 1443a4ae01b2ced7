#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/files.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
const std::string kBin = SOCNAV_BINARY;
const std::string kQuick = std::string(SOCNAV_SOURCE_DIR) + "/configs/train/quick.yaml";

// The quick preset made tiny: the vector encoder, small networks, short episodes.
std::string Small(const fs::path& out) {
  return kBin + " train " + kQuick + testing::kTinyLearner +
         " replay.capacity=4000 train.warmup_steps=200 train.log_interval=200"
         " checkpoint.interval_steps=400 validation.interval_steps=400 validation.episodes=1"
         " validation.num_envs=2 --out " +
         out.string();
}

TEST(TrainCli, TrainsThenEvalsTheCheckpoint) {
  const fs::path dir = testing::TempDir("train_cli_run");
  const auto r = RunCommand(Small(dir / "run") + " --budget-steps 400");
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find("400 env steps"), std::string::npos) << r.output;
  EXPECT_NE(r.output.find("best validation SR"), std::string::npos) << r.output;
  for (const char* f :
       {"config.yaml", "metrics.jsonl", "checkpoints/latest", "checkpoints/best.ckpt"})
    EXPECT_TRUE(fs::exists(dir / "run" / f)) << f;
  // The same run folder again without --resume is refused.
  const auto again = RunCommand(Small(dir / "run") + " --budget-steps 400");
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  // `socnav eval sac:<checkpoint>`.
  const auto e = RunCommand(kBin + " eval " + std::string(SOCNAV_SOURCE_DIR) +
                            "/configs/eval/quick.yaml episode.max_steps=60 --episodes 1 --peds 3"
                            " --modes coop --quiet --local sac:" +
                            (dir / "run" / "checkpoints" / "best.ckpt").string() + " --out " +
                            (dir / "eval").string());
  ASSERT_EQ(e.status, 0) << e.output;
  EXPECT_TRUE(fs::exists(dir / "eval" / "summary.json"));
}

TEST(TrainCli, BenchTrainReportsRatesAtTheConfiguredRatio) {
  const auto r = RunCommand(kBin + " bench train " + kQuick + testing::kTinyLearner +
                            " train.updates_per_step=0.1 --seconds 4 --warmup 200 --replay 4000"
                            " --json");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["bench"], "train");
  const double sps = j["env_steps_per_s"].get<double>(), ups = j["updates_per_s"].get<double>();
  EXPECT_GT(sps, 0);
  EXPECT_GT(ups, 0);
  // The learner keeps to its ratio (within the few batches the collection may lead by).
  EXPECT_NEAR(ups / sps, 0.1, 0.03) << r.output;
  EXPECT_EQ(j["updates_per_step"].get<double>(), 0.1);
  const auto bad = RunCommand(kBin + " bench train " + kQuick + " train.num_env=3 --seconds 1");
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("num_envs"), std::string::npos) << bad.output;
}

TEST(TrainCli, BadKeyAndMissingConfig) {
  const fs::path dir = testing::TempDir("train_cli_bad");
  const auto r = RunCommand(Small(dir / "run") + " train.num_env=3");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("num_envs"), std::string::npos) << r.output;
  const auto m = RunCommand(kBin + " train /no/such.yaml");
  EXPECT_EQ(m.status, 2) << m.output;
  EXPECT_NE(m.output.find("no such config file"), std::string::npos) << m.output;
  EXPECT_FALSE(fs::exists(dir / "run"));
}

// SIGKILL (no chance to save) while checkpoints are being written: the run folder still names a
// complete checkpoint, and --resume goes on from it.
TEST(TrainCli, ResumesAfterAKill) {
  const fs::path dir = testing::TempDir("train_cli_kill");
  const fs::path out = dir / "run";
  const std::string cmd = Small(out) +
                          " validation.interval_steps=0 checkpoint.interval_steps=200"
                          " checkpoint.replay=true --budget-steps 1000000";
  const pid_t pid = testing::Spawn(cmd, dir / "log");
  ASSERT_GT(pid, 0);
  // Kill it a little after its third checkpoint (the next one is then often being written).
  const fs::path latest = out / "checkpoints" / "latest";
  ASSERT_TRUE(testing::WaitUntil(
      [&] {
        std::error_code ec;
        return fs::exists(latest, ec) && ReadFile(latest).find("600") != std::string::npos;
      },
      60))
      << ReadFile(dir / "log");
  std::this_thread::sleep_for(std::chrono::milliseconds(30));
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFSIGNALED(status));
  const std::string name = ReadFile(latest);
  const fs::path ckpt = out / "checkpoints" / name.substr(0, name.find('\n'));
  ASSERT_TRUE(fs::exists(ckpt / "learner.ckpt")) << ckpt;
  ASSERT_TRUE(fs::exists(ckpt / "replay.h5")) << ckpt;
  const int64_t steps =
      nlohmann::json::parse(ReadFile(ckpt / "state.json"))["env_steps"].get<int64_t>();
  EXPECT_GE(steps, 600);
  const auto r = RunCommand(Small(out) +
                            " validation.interval_steps=0 checkpoint.interval_steps=200"
                            " checkpoint.replay=true --quiet --resume --budget-steps " +
                            std::to_string(steps + 200));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(steps + 200) + " env steps"), std::string::npos)
      << r.output;
}

TEST(TrainCli, SigintCheckpointsAndResumeContinues) {
  const fs::path dir = testing::TempDir("train_cli_sigint");
  const fs::path out = dir / "run";
  const pid_t pid = testing::Spawn(
      Small(out) + " validation.interval_steps=0 --budget-steps 1000000", dir / "log");
  ASSERT_GT(pid, 0);
  // Interrupt once collection is under way (the first metrics line).
  ASSERT_TRUE(testing::WaitForFile(out / "metrics.jsonl", 60)) << ReadFile(dir / "log");
  kill(pid, SIGINT);
  int status = 0;
  waitpid(pid, &status, 0);
  ASSERT_TRUE(WIFEXITED(status));
  const std::string log = ReadFile(dir / "log");
  EXPECT_EQ(WEXITSTATUS(status), 130) << log;
  EXPECT_NE(log.find("checkpoint saved"), std::string::npos) << log;
  const std::string latest = ReadFile(out / "checkpoints" / "latest");
  const auto state = nlohmann::json::parse(
      ReadFile(out / "checkpoints" / latest.substr(0, latest.find('\n')) / "state.json"));
  const int64_t steps = state["env_steps"].get<int64_t>();
  EXPECT_GT(steps, 0);
  // Resume with a budget just past where it stopped.
  const auto r = RunCommand(Small(out) +
                            " validation.interval_steps=0 --quiet --resume "
                            "--budget-steps " +
                            std::to_string(steps + 200));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(steps + 200) + " env steps"), std::string::npos)
      << r.output;
}

// A run folder belongs to one process: a second train or eval on it refuses at once, naming the
// holder; once the holder is killed (-9), the folder is taken over without a manual step.
TEST(TrainCli, AFolderInUseRefusesASecondTrainOrEval) {
  const fs::path dir = testing::TempDir("train_cli_lock");
  const fs::path out = dir / "run";
  const pid_t pid = testing::Spawn(
      Small(out) + " validation.interval_steps=0 --budget-steps 1000000", dir / "log");
  ASSERT_GT(pid, 0);
  ASSERT_TRUE(testing::WaitForFile(out / "metrics.jsonl", 60)) << ReadFile(dir / "log");
  const std::string holder = "in use by process " + std::to_string(pid) + " on host";
  const auto second = RunCommand(Small(out) + " --quiet --budget-steps 400");
  EXPECT_EQ(second.status, 2) << second.output;
  EXPECT_NE(second.output.find(holder), std::string::npos) << second.output;
  const auto resumed = RunCommand(Small(out) + " --quiet --resume --budget-steps 400");
  EXPECT_EQ(resumed.status, 2) << resumed.output;
  const std::string eval_cmd = kBin + " eval " + SOCNAV_SOURCE_DIR +
                               "/configs/eval/quick.yaml --local straight --quiet --out ";
  const auto eval = RunCommand(eval_cmd + out.string());
  EXPECT_EQ(eval.status, 2) << eval.output;
  EXPECT_NE(eval.output.find(holder), std::string::npos) << eval.output;
  kill(pid, SIGKILL);
  int status = 0;
  waitpid(pid, &status, 0);
  // The kernel dropped the dead holder's lock: the folder resumes (or starts) at once.
  std::error_code ec;
  const bool have = fs::exists(out / "checkpoints" / "latest", ec);
  const auto after = RunCommand(Small(out) + " validation.interval_steps=0 --quiet" +
                                (have ? " --resume" : "") + " --budget-steps 1200");
  EXPECT_EQ(after.status, 0) << after.output;

  // The same for an evaluation holding its folder.
  const fs::path eval_out = dir / "eval";
  const pid_t epid = testing::Spawn(
      eval_cmd + eval_out.string() + " eval.episodes=400 eval.num_envs=2", dir / "eval.log");
  ASSERT_TRUE(testing::WaitForFile(eval_out / "episodes.partial.jsonl", 60))
      << ReadFile(dir / "eval.log");
  const auto eval2 =
      RunCommand(eval_cmd + eval_out.string() + " eval.episodes=400 eval.num_envs=2");
  EXPECT_EQ(eval2.status, 2) << eval2.output;
  EXPECT_NE(eval2.output.find("in use by process " + std::to_string(epid)), std::string::npos)
      << eval2.output;
  kill(epid, SIGKILL);
  waitpid(epid, &status, 0);
}

}  // namespace
}  // namespace socnav

namespace socnav {
namespace {

// `--config FILE` works for train and eval as it does for maps, plan and bench (issue 29): the
// same resolved config as the file given first; both at once is a usage error.
TEST(ConfigFlag, TrainAndEvalTakeTheConfigAsAnOptionToo) {
  const std::string src = SOCNAV_SOURCE_DIR;
  const auto positional =
      testing::RunCommand(kBin + " train " + kQuick + " train.num_envs=3 --print-config");
  const auto option =
      testing::RunCommand(kBin + " train --config " + kQuick + " train.num_envs=3 --print-config");
  ASSERT_EQ(positional.status, 0) << positional.output;
  ASSERT_EQ(option.status, 0) << option.output;
  EXPECT_EQ(option.output, positional.output);
  EXPECT_NE(option.output.find("num_envs: 3"), std::string::npos) << option.output;
  const auto twice =
      testing::RunCommand(kBin + " train --config " + kQuick + " " + kQuick + " --print-config");
  EXPECT_EQ(twice.status, 2) << twice.output;
  EXPECT_NE(twice.output.find("given twice"), std::string::npos) << twice.output;

  const fs::path dir = testing::TempDir("config_flag_eval");
  const auto e = testing::RunCommand(kBin + " eval --config " + src +
                                     "/configs/eval/quick.yaml episode.max_steps=30 --episodes 1"
                                     " --peds 3 --modes coop --quiet --local straight --out " +
                                     (dir / "eval").string());
  ASSERT_EQ(e.status, 0) << e.output;
  EXPECT_TRUE(fs::exists(dir / "eval" / "summary.json"));
}

}  // namespace
}  // namespace socnav
