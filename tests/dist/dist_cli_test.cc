// Data-parallel training from the command line (learner/dist.h): --nprocs, the torchrun and
// Slurm variables, a killed rank, SIGTERM, resume with the same and another world size,
// `socnav checkpoint info` and `bench train --nprocs`. Tiny runs: a few seconds each.
#include <gtest/gtest.h>
#include <signal.h>
#include <sys/wait.h>
#include <unistd.h>

#include <chrono>
#include <fstream>
#include <map>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/files.h"
#include "learner/dist.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;
using testing::RunCommand;
using testing::Spawn;
using testing::WaitFor;
using testing::WaitForFile;
const std::string kBin = SOCNAV_BINARY;
const std::string kQuick = std::string(SOCNAV_SOURCE_DIR) + "/configs/train/quick.yaml";

std::string Tiny(const fs::path& out) {
  return kBin + " train " + kQuick + testing::kTinyLearner +
         " replay.capacity=4000 train.warmup_steps=100 train.log_interval=200"
         " train.threads=2 checkpoint.interval_steps=400 validation.interval_steps=0"
         " dist.timeout_s=10 --out " +
         out.string();
}

int64_t LatestSteps(const fs::path& run) {
  const std::string name = ReadFile(run / "checkpoints" / "latest");
  const fs::path ckpt = run / "checkpoints" / name.substr(0, name.find('\n'));
  return nlohmann::json::parse(ReadFile(ckpt / "state.json"))["env_steps"].get<int64_t>();
}

nlohmann::json Info(const fs::path& ckpt) {
  const auto r = RunCommand(kBin + " checkpoint info --json " + ckpt.string());
  EXPECT_EQ(r.status, 0) << r.output;
  if (r.output.find('{') == std::string::npos) return nlohmann::json::object();
  return nlohmann::json::parse(r.output.substr(r.output.find('{')));
}

// True once a line of metrics.jsonl reports updates > 0; false after `seconds`.
bool WaitForUpdates(const fs::path& metrics, double seconds) {
  const auto end = std::chrono::steady_clock::now() + std::chrono::duration<double>(seconds);
  while (std::chrono::steady_clock::now() < end) {
    std::ifstream in(metrics);
    for (std::string line; std::getline(in, line);) {
      try {
        if (nlohmann::json::parse(line).value("updates", int64_t(0)) > 0) return true;
      } catch (const nlohmann::json::exception&) {  // a line still being written
      }
    }
    std::this_thread::sleep_for(std::chrono::milliseconds(50));
  }
  return false;
}

// --nprocs 2: SIGTERM to the launcher checkpoints once (rank 0) and stops both ranks, whose
// final networks agree; --resume continues with 2 ranks, and with 1 (saying so).
TEST(DistCli, NprocsSigtermCheckpointsAndResumeContinues) {
  const fs::path dir = testing::TempDir("dist_nprocs");
  const fs::path out = dir / "run";
  const pid_t pid = Spawn(
      Tiny(out) + " dist.save_all_ranks=true --nprocs 2 --budget-steps 100000000", dir / "log");
  ASSERT_TRUE(WaitForFile(out / "metrics.jsonl", 90)) << ReadFile(dir / "log");
  // Signal once the ranks have made updates (a metrics line says so), not after a fixed sleep.
  ASSERT_TRUE(WaitForUpdates(out / "metrics.jsonl", 90)) << ReadFile(dir / "log");
  kill(pid, SIGTERM);
  const int status = WaitFor(pid, 60);
  const std::string log = ReadFile(dir / "log");
  ASSERT_EQ(status, 128 + SIGTERM) << log;
  EXPECT_NE(log.find("checkpoint saved"), std::string::npos) << log;
  const auto a = Info(out / "rank0.ckpt"), b = Info(out / "rank1.ckpt");
  EXPECT_EQ(a["params_sha256"], b["params_sha256"]);
  EXPECT_EQ(a["world_size"], 2);
  EXPECT_GT(a["updates"].get<int64_t>(), 0);
  const int64_t steps = LatestSteps(out);
  EXPECT_EQ(steps % 8, 0);  // 2 ranks x 4 envs per batch step
  // Without --resume: refused once, before any rank starts.
  const auto again = RunCommand(Tiny(out) + " --nprocs 2 --budget-steps 800");
  EXPECT_EQ(again.status, 2) << again.output;
  EXPECT_NE(again.output.find("--resume"), std::string::npos) << again.output;
  EXPECT_EQ(again.output.find("rank"), std::string::npos) << again.output;
  const auto r = RunCommand(Tiny(out) + " --nprocs 2 --quiet --resume --budget-steps " +
                            std::to_string(steps + 400));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(steps + 400) + " env steps"), std::string::npos)
      << r.output;
  EXPECT_NE(r.output.find("2 ranks"), std::string::npos) << r.output;
  const auto one =
      RunCommand(Tiny(out) + " --resume --budget-steps " + std::to_string(steps + 800));
  ASSERT_EQ(one.status, 0) << one.output;
  EXPECT_NE(one.output.find("resuming a 2-rank run with 1 rank"), std::string::npos) << one.output;
  const std::string latest = ReadFile(out / "checkpoints" / "latest");
  const auto last = Info(out / "checkpoints" / latest.substr(0, latest.find('\n')));
  EXPECT_EQ(last["world_size"], 1);
  EXPECT_EQ(last["env_steps"], steps + 800);
}

// torchrun's variables, set by the test: kill -9 of rank 1 makes rank 0 stop within the
// timeout, naming rank 1, with a non-zero status; --resume goes on from the last checkpoint.
TEST(DistCli, EnvLaunchedRanksAKilledRankStopsTheOtherThenResume) {
  const fs::path dir = testing::TempDir("dist_kill");
  const fs::path out = dir / "run";
  const std::string port = std::to_string(FreeLoopbackPort());
  std::map<std::string, std::string> vars = {{"WORLD_SIZE", "2"},
                                             {"LOCAL_WORLD_SIZE", "2"},
                                             {"MASTER_ADDR", "127.0.0.1"},
                                             {"MASTER_PORT", port}};
  pid_t pids[2];
  for (int r = 0; r < 2; ++r) {
    vars["RANK"] = vars["LOCAL_RANK"] = std::to_string(r);
    pids[r] =
        Spawn(Tiny(out) + " --budget-steps 100000000", dir / ("log" + std::to_string(r)), vars);
  }
  ASSERT_TRUE(WaitForFile(out / "checkpoints" / "latest", 90)) << ReadFile(dir / "log0");
  kill(pids[1], SIGKILL);
  const auto t0 = std::chrono::steady_clock::now();
  const int status = WaitFor(pids[0], 40);
  const double took = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  WaitFor(pids[1], 5);
  const std::string log = ReadFile(dir / "log0");
  ASSERT_NE(status, -1) << "rank 0 did not stop; " << log;
  EXPECT_NE(status, 0) << log;
  EXPECT_LT(took, 10 + 15.0) << log;  // dist.timeout_s=10
  EXPECT_NE(log.find("rank 1"), std::string::npos) << log;
  EXPECT_NE(log.find("dist: rank 0 of 2"), std::string::npos) << log;
  const int64_t steps = LatestSteps(out);
  const auto r = RunCommand(Tiny(out) + " --nprocs 2 --quiet --resume --budget-steps " +
                            std::to_string(steps + 400));
  ASSERT_EQ(r.status, 0) << r.output;
  EXPECT_NE(r.output.find(std::to_string(steps + 400) + " env steps"), std::string::npos)
      << r.output;
}

// Rank 0 (the store's host) killed: the other rank says so in one line and exits 2 (c10d's
// store clients would otherwise end it with std::terminate).
TEST(DistCli, AKilledRankZeroStopsTheOtherWithAMessage) {
  const fs::path dir = testing::TempDir("dist_kill0");
  std::map<std::string, std::string> vars = {{"WORLD_SIZE", "2"},
                                             {"LOCAL_WORLD_SIZE", "2"},
                                             {"MASTER_ADDR", "127.0.0.1"},
                                             {"MASTER_PORT", std::to_string(FreeLoopbackPort())}};
  pid_t pids[2];
  for (int r = 0; r < 2; ++r) {
    vars["RANK"] = std::to_string(r);
    pids[r] = Spawn(Tiny(dir / "run") + " --budget-steps 100000000",
                    dir / ("log" + std::to_string(r)), vars);
  }
  ASSERT_TRUE(WaitForFile(dir / "run" / "metrics.jsonl", 90)) << ReadFile(dir / "log0");
  kill(pids[0], SIGKILL);
  WaitFor(pids[0], 5);
  const int status = WaitFor(pids[1], 30);
  const std::string log = ReadFile(dir / "log1");
  EXPECT_EQ(status, 2) << log;
  EXPECT_NE(log.find("dist: rank 1 of 2: lost rank 0"), std::string::npos) << log;
  EXPECT_EQ(log.find("terminate called"), std::string::npos) << log;
}

// Slurm's variables (as srun sets them), the port derived from SLURM_JOB_ID.
TEST(DistCli, SlurmVariablesLaunch) {
  const fs::path dir = testing::TempDir("dist_slurm");
  const std::string job = std::to_string(1000 + getpid() % 8000);
  std::map<std::string, std::string> vars = {{"SLURM_NTASKS", "2"},
                                             {"SLURM_NTASKS_PER_NODE", "2"},
                                             {"SLURM_JOB_NODELIST", "localhost"},
                                             {"SLURM_JOB_ID", job}};
  pid_t pids[2];
  for (int r = 0; r < 2; ++r) {
    vars["SLURM_PROCID"] = vars["SLURM_LOCALID"] = std::to_string(r);
    pids[r] =
        Spawn(Tiny(dir / "run") + " --budget-steps 400", dir / ("log" + std::to_string(r)), vars);
  }
  for (int r = 0; r < 2; ++r) EXPECT_EQ(WaitFor(pids[r], 90), 0) << ReadFile(dir / "log0");
  const std::string log = ReadFile(dir / "log0");
  EXPECT_NE(log.find("2 ranks (slurm)"), std::string::npos) << log;
  EXPECT_NE(log.find("400 env steps"), std::string::npos) << log;
  EXPECT_EQ(ReadFile(dir / "log1").find("error"), std::string::npos) << ReadFile(dir / "log1");
}

TEST(DistCli, AnUnreachableRankZeroAndBadVariables) {
  const fs::path dir = testing::TempDir("dist_unreachable");
  const std::string port = std::to_string(FreeLoopbackPort());
  const auto r = RunCommand("RANK=1 WORLD_SIZE=2 MASTER_ADDR=127.0.0.1 MASTER_PORT=" + port + " " +
                            Tiny(dir / "run") + " dist.timeout_s=2 --budget-steps 400");
  EXPECT_EQ(r.status, 2) << r.output;
  EXPECT_NE(r.output.find("127.0.0.1:" + port), std::string::npos) << r.output;
  const auto bad = RunCommand("RANK=0 " + Tiny(dir / "run2"));
  EXPECT_EQ(bad.status, 2) << bad.output;
  EXPECT_NE(bad.output.find("WORLD_SIZE"), std::string::npos) << bad.output;
  const auto info = RunCommand(kBin + " checkpoint info " + (dir / "none.ckpt").string());
  EXPECT_EQ(info.status, 2) << info.output;
  EXPECT_NE(info.output.find("no such checkpoint"), std::string::npos) << info.output;
}

TEST(DistCli, BenchTrainWithTwoRanks) {
  const auto r = RunCommand(kBin + " bench train " + kQuick + testing::kTinyLearner +
                            " train.updates_per_step=0.1 train.threads=2 --seconds 5"
                            " --warmup 200 --replay 4000 --json --nprocs 2");
  ASSERT_EQ(r.status, 0) << r.output;
  const auto j = nlohmann::json::parse(r.output.substr(r.output.find('{')));
  EXPECT_EQ(j["world_size"], 2);
  EXPECT_GT(j["env_steps_per_s"].get<double>(), 0);
  EXPECT_GT(j["allreduce_ms"].get<double>(), 0);
  EXPECT_NEAR(j["samples_per_s"].get<double>(), j["updates_per_s"].get<double>() * 32 * 2, 1e-6);
  // One JSON line: the other rank prints nothing.
  EXPECT_EQ(r.output.find('{', r.output.find('}')), std::string::npos) << r.output;
}

}  // namespace
}  // namespace socnav
