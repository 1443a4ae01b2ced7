// Data-parallel SAC (learner/dist.h): the launch variables, two Gloo ranks in one process (as
// threads) against one process on the union of their batches, and a two-rank training run.
#include "learner/dist.h"

#include <gtest/gtest.h>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <fstream>
#include <map>
#include <thread>

#include "core/files.h"
#include "core/rng.h"
#include "learner/checkpoint_info.h"
#include "learner/sac.h"
#include "learner/train.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

namespace fs = std::filesystem;

DistEnv Rank(int rank, int world, int port) {
  DistEnv d;
  d.rank = rank;
  d.world_size = world;
  d.local_world_size = world;
  d.master_addr = "127.0.0.1";
  d.master_port = port;
  d.source = "test";
  return d;
}

// Runs fn(rank, group) on `world` threads, one joined rank each; rethrows the first failure.
void OnRanks(int world, const std::function<void(int, DistGroup&)>& fn, double timeout_s = 20) {
  const int port = FreeLoopbackPort();
  std::vector<std::thread> threads;
  std::vector<std::exception_ptr> errors(static_cast<size_t>(world));
  for (int r = 0; r < world; ++r)
    threads.emplace_back([&, r] {
      try {
        DistGroup g(Rank(r, world, port), timeout_s);
        fn(r, g);
      } catch (...) {
        errors[size_t(r)] = std::current_exception();
      }
    });
  for (auto& t : threads) t.join();
  for (auto& e : errors)
    if (e) std::rethrow_exception(e);
}

using Vars = std::map<std::string, std::string>;
DistEnv FromVars(const Vars& v) {
  return DistEnvFromEnvironment([&](const char* name) -> const char* {
    auto it = v.find(name);
    return it == v.end() ? nullptr : it->second.c_str();
  });
}

TEST(DistEnvTest, ReadsTorchrunThenSlurmVariables) {
  EXPECT_FALSE(FromVars({}).enabled());
  const DistEnv t = FromVars({{"RANK", "1"},
                              {"WORLD_SIZE", "4"},
                              {"LOCAL_RANK", "1"},
                              {"LOCAL_WORLD_SIZE", "2"},
                              {"MASTER_ADDR", "node7"},
                              {"MASTER_PORT", "1234"},
                              {"SLURM_PROCID", "3"},
                              {"SLURM_NTASKS", "8"}});
  EXPECT_EQ(t.source, "torchrun");  // torchrun's variables win over Slurm's
  EXPECT_EQ(t.rank, 1);
  EXPECT_EQ(t.world_size, 4);
  EXPECT_EQ(t.local_world_size, 2);
  EXPECT_EQ(t.master_addr, "node7");
  EXPECT_EQ(t.master_port, 1234);
  const DistEnv s = FromVars({{"SLURM_PROCID", "3"},
                              {"SLURM_NTASKS", "4"},
                              {"SLURM_LOCALID", "1"},
                              {"SLURM_NTASKS_PER_NODE", "2(x2)"},
                              {"SLURM_JOB_NODELIST", "gpu[007-008],cpu1"},
                              {"SLURM_JOB_ID", "123456"}});
  EXPECT_EQ(s.source, "slurm");
  EXPECT_EQ(s.rank, 3);
  EXPECT_EQ(s.world_size, 4);
  EXPECT_EQ(s.local_rank, 1);
  EXPECT_EQ(s.local_world_size, 2);
  EXPECT_EQ(s.master_addr, "gpu007");
  EXPECT_EQ(s.master_port, 20000 + 123456 % 10000);
  EXPECT_EQ(FromVars({{"SLURM_PROCID", "0"},
                      {"SLURM_NTASKS", "2"},
                      {"SLURM_JOB_NODELIST", "a"},
                      {"MASTER_PORT", "999"}})
                .master_port,
            999);
  EXPECT_EQ(FirstSlurmHost("host[5-9,11],other"), "host5");
  EXPECT_EQ(FirstSlurmHost("a,b"), "a");
  EXPECT_EQ(FirstSlurmHost("single"), "single");
}

TEST(DistEnvTest, RefusesInconsistentVariables) {
  EXPECT_THROW(FromVars({{"RANK", "0"}}), UsageError);
  EXPECT_THROW(FromVars({{"RANK", "2"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "x"}}), UsageError);
  EXPECT_THROW(FromVars({{"RANK", "0"}, {"WORLD_SIZE", "2"}}), UsageError);  // no MASTER_ADDR
  EXPECT_THROW(
      FromVars({{"RANK", "0"}, {"WORLD_SIZE", "2"}, {"MASTER_ADDR", "x"}, {"MASTER_PORT", "0x"}}),
      UsageError);
}

TEST(DistGroupTest, ControlCollectivesAndAChecksumMismatch) {
  OnRanks(3, [](int r, DistGroup& g) {
    double sum[2] = {double(r), 1.0};
    g.SumInPlace(sum, 2);
    EXPECT_EQ(sum[0], 3.0);
    EXPECT_EQ(sum[1], 3.0);
    int64_t mx[1] = {10 - r};
    g.MaxInPlace(mx, 1);
    EXPECT_EQ(mx[0], 10);
    const std::string big(1 << 20, char('a' + 7));
    EXPECT_EQ(g.Broadcast(r == 0 ? big : "ignored"), big);
    g.CheckSame("same", "a value");
    try {
      g.CheckSame(r == 2 ? "other" : "same", "the test value");
      ADD_FAILURE() << "a mismatch passed";
    } catch (const DistError& e) {
      EXPECT_NE(std::string(e.what()).find("disagree on the test value"), std::string::npos);
    }
    g.WaitForRoot("t");
    g.Finalize();
  });
}

TEST(DistGroupTest, AnUnreachableRankZeroFailsWithinTheTimeoutNamingItsAddress) {
  const int port = FreeLoopbackPort();  // nobody listens there
  const auto t0 = std::chrono::steady_clock::now();
  try {
    DistGroup g(Rank(1, 2, port), 2.0);
    FAIL() << "joined a group without rank 0";
  } catch (const DistError& e) {
    EXPECT_NE(std::string(e.what()).find("127.0.0.1:" + std::to_string(port)), std::string::npos)
        << e.what();
  }
  EXPECT_LT(std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count(), 15.0);
}

// ----------------------------------------------------------------------------------------------
constexpr int kVec = 6;

SacConfig SmallSac() {
  SacConfig c;
  c.encoder = "vector";
  c.hidden = {32, 32};
  c.batch_size = 16;
  c.actor_lr = c.critic_lr = c.alpha_lr = 3e-3;
  c.seed = 3;
  return c;
}

// `rows` random transitions, rows [from, from + n) of the same stream.
ReplayBatch Rows(int from, int n, uint64_t seed) {
  ReplayBatch b;
  b.Resize(n, ObsSpec{0, kVec});
  for (int i = 0; i < n; ++i) {
    Rng rng(seed, uint64_t(from + i), 7);
    for (int k = 0; k < kVec; ++k) {
      b.vector_obs[size_t(i * kVec + k)] = float(rng.Uniform(-1, 1));
      b.next_vector_obs[size_t(i * kVec + k)] = float(rng.Uniform(-1, 1));
    }
    for (int k = 0; k < 2; ++k) b.actions[size_t(2 * i + k)] = float(rng.Uniform(-1, 1));
    b.rewards[size_t(i)] = float(rng.Uniform(-1, 1));
    b.terminated[size_t(i)] = rng.Uniform(0, 1) < 0.2;
    b.kinds[size_t(i)] = 0;
    b.demos[size_t(i)] = 0;
  }
  return b;
}

std::vector<float> Probe(SacLearner& l) {
  const ReplayBatch probe = Rows(1000, 8, 99);
  std::vector<float> a(16);
  l.Act(probe.obs(), 8, true, a.data());
  return a;
}

// One data-parallel step on two half-batches equals one step of one process on the whole batch
// (the losses, then the actions of the updated actor), and after K steps the ranks' parameters
// are bit-identical.
TEST(DistGroupTest, TwoRanksOnHalfBatchesEqualOneProcessOnTheWholeBatch) {
  ApplyTorchThreads(1);
  const ObsSpec spec{0, kVec};
  constexpr int kHalf = 16, kSteps = 3;
  SacLearner whole(SmallSac(), spec);
  std::vector<SacLosses> whole_losses;
  for (int k = 0; k < kSteps; ++k)
    whole_losses.push_back(whole.Update(Rows(100 * k, 2 * kHalf, 5)));
  // The learners are built before the threads (torch's seed is global).
  SacLearner r0(SmallSac(), spec), r1(SmallSac(), spec);
  SacLearner* ranks[2] = {&r0, &r1};
  std::vector<SacLosses> losses[2];
  std::string sha[2];
  OnRanks(2, [&](int r, DistGroup& g) {
    ranks[r]->SetDataParallel(&g, r, 2);
    for (int k = 0; k < kSteps; ++k) {
      losses[r].push_back(ranks[r]->Update(Rows(100 * k + r * kHalf, kHalf, 5)));
      g.EndUpdate();
    }
    sha[r] = ranks[r]->ParamsSha256();
    EXPECT_GE(g.MedianAllreduceMs(), 0.0);
  });
  EXPECT_EQ(sha[0], sha[1]);
  EXPECT_NE(sha[0], SacLearner(SmallSac(), spec).ParamsSha256());  // they did learn
  for (int k = 0; k < kSteps; ++k) {
    // Every loss is a batch mean: the mean over the halves is the whole batch's.
    const double critic = 0.5 * (losses[0][size_t(k)].critic + losses[1][size_t(k)].critic);
    EXPECT_NEAR(critic, whole_losses[size_t(k)].critic, 1e-4 * (1 + std::abs(critic))) << k;
    const double actor = 0.5 * (losses[0][size_t(k)].actor + losses[1][size_t(k)].actor);
    EXPECT_NEAR(actor, whole_losses[size_t(k)].actor, 1e-4 * (1 + std::abs(actor))) << k;
    EXPECT_NEAR(losses[0][size_t(k)].alpha, whole_losses[size_t(k)].alpha, 1e-6) << k;
  }
  const std::vector<float> a = Probe(r0), b = Probe(whole), c = Probe(r1);
  for (size_t i = 0; i < a.size(); ++i) {
    EXPECT_NEAR(a[i], b[i], 1e-4) << i;
    EXPECT_EQ(a[i], c[i]) << i;
  }
}

// ----------------------------------------------------------------------------------------------
TrainConfig TinyRun() {
  TrainConfig c =
      LoadConfig<TrainConfig>(std::string(SOCNAV_SOURCE_DIR) + "/configs/train/quick.yaml", {});
  c.learner.encoder = "vector";
  c.learner.hidden = {32, 32};
  c.learner.batch_size = 32;
  c.replay.capacity = 4000;
  c.train.num_envs = 4;
  c.train.warmup_steps = 100;
  c.train.updates_per_step = 0.1;
  c.train.threads = 2;
  c.checkpoint.interval_steps = 0;
  c.validation.interval_steps = 0;
  c.episode.max_steps = 60;
  return c;
}

// Two ranks of a real run, as threads of this process: the same updates and parameters on both,
// env steps counted over both, metrics.jsonl and the checkpoint from rank 0 with the sums of
// both ranks' episodes, and world_size recorded.
TEST(DistTrainTest, TwoRanksTrainInLockstepAndAggregate) {
  const fs::path dir = testing::TempDir("dist_train");
  TrainConfig cfg = TinyRun();
  cfg.train.budget_steps = 800;
  cfg.train.log_interval = 800;  // one line, at the very end
  cfg.dist.save_all_ranks = true;
  const int port = FreeLoopbackPort();
  TrainResult res[2];
  int64_t local_episodes[2] = {0, 0};
  std::exception_ptr err[2];
  std::vector<std::thread> threads;
  for (int r = 0; r < 2; ++r)
    threads.emplace_back([&, r] {
      try {
        TrainOptions o;
        o.out_dir = dir / "run";
        o.progress = false;
        o.dist = Rank(r, 2, port);
        res[r] = RunTraining(cfg, o);
        local_episodes[r] = res[r].local_episodes;
      } catch (...) {
        err[r] = std::current_exception();
      }
    });
  for (auto& t : threads) t.join();
  for (auto& e : err)
    if (e) std::rethrow_exception(e);
  for (int r = 0; r < 2; ++r) {
    EXPECT_EQ(res[r].world_size, 2);
    EXPECT_EQ(res[r].env_steps, 800);
    EXPECT_GT(res[r].updates, 0);
    EXPECT_GT(local_episodes[r], 0);
  }
  EXPECT_EQ(res[0].updates, res[1].updates);
  EXPECT_EQ(res[0].params_sha256, res[1].params_sha256);
  // 0.1 updates per collected transition of each rank (400 each, 100 of them warm-up).
  EXPECT_NEAR(double(res[0].updates), 0.1 * 300, 5);
  EXPECT_EQ(res[0].episodes, local_episodes[0] + local_episodes[1]);
  std::ifstream metrics(dir / "run" / "metrics.jsonl");
  std::string line, last;
  while (std::getline(metrics, line)) last = line;
  ASSERT_FALSE(last.empty());
  const auto j = nlohmann::json::parse(last);
  EXPECT_EQ(j["world_size"], 2);
  EXPECT_EQ(j["env_steps"], 800);
  EXPECT_EQ(j["episodes"].get<int64_t>(), local_episodes[0] + local_episodes[1]);
  EXPECT_GT(j["allreduce_ms"].get<double>(), 0.0);
  // Every rank's final networks, and the run's checkpoint, carry the same hash.
  const auto i0 = CheckpointInfo(dir / "run" / "rank0.ckpt");
  const auto i1 = CheckpointInfo(dir / "run" / "rank1.ckpt");
  EXPECT_EQ(i0["params_sha256"], res[0].params_sha256);
  EXPECT_EQ(i0["params_sha256"], i1["params_sha256"]);
  EXPECT_EQ(i0["world_size"], 2);
  const std::string latest = ReadFile(dir / "run" / "checkpoints" / "latest");
  const fs::path ckpt = dir / "run" / "checkpoints" / latest.substr(0, latest.find('\n'));
  const auto ic = CheckpointInfo(ckpt / "learner.ckpt");
  EXPECT_EQ(ic["params_sha256"], res[0].params_sha256);
  EXPECT_EQ(ic["env_steps"], 800);
  EXPECT_EQ(ic["world_size"], 2);
  EXPECT_EQ(ic["kind"], "sac_learner");
  // An actor-only export: its parameters are the checkpoint's encoder and actor.
  ExportPolicy(ckpt / "learner.ckpt", dir / "policy.ckpt");
  const auto ip = CheckpointInfo(dir / "policy.ckpt");
  EXPECT_EQ(ip["kind"], "sac_policy");
  EXPECT_EQ(ip["params_sha256"], ic["policy_sha256"]);
  EXPECT_NE(ip["params_sha256"], ic["params_sha256"]);
  EXPECT_THROW(CheckpointInfo(dir / "run" / "metrics.jsonl"), InputError);
}

}  // namespace
}  // namespace socnav
