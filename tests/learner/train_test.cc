#include "learner/train.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "engine/hdf5.h"
#include "engine/local_policy.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/sac_planner.h"
#include "learner/tb_writer.h"
#include "tests/test_util.h"

namespace socnav {
namespace {
namespace fs = std::filesystem;

// A tiny, fast run: the vector encoder, small networks, short episodes, 4 envs.
TrainConfig SmallConfig() {
  const std::vector<std::string> overrides = {"learner.encoder=vector",
                                              "learner.hidden=[32,32]",
                                              "learner.batch_size=32",
                                              "replay.capacity=4000",
                                              "train.num_envs=4",
                                              "train.warmup_steps=200",
                                              "train.updates_per_step=0.05",
                                              "train.log_interval=200",
                                              "train.policy_sync_updates=5",
                                              "checkpoint.interval_steps=400",
                                              "checkpoint.keep_last=2",
                                              "validation.interval_steps=400",
                                              "validation.episodes=1",
                                              "validation.num_envs=4",
                                              "episode.max_steps=60",
                                              "env.threads=1"};
  return ResolveTrainConfig(LoadConfig<TrainConfig>("", overrides), "");
}

std::vector<nlohmann::json> ReadMetrics(const fs::path& dir) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(dir / "metrics.jsonl");
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

fs::path Latest(const fs::path& dir) {
  std::string name = ReadFile(dir / "checkpoints" / "latest");
  return dir / "checkpoints" / name.substr(0, name.find('\n'));
}

class TrainTest : public ::testing::Test {
 protected:
  // One short run shared by the tests (each run costs seconds).
  static void SetUpTestSuite() {
    dir_ = new fs::path(socnav::testing::TempDir("train_run"));
    TrainOptions options;
    options.out_dir = *dir_;
    options.budget_steps = 800;
    options.progress = false;
    first_ = new TrainResult(RunTraining(SmallConfig(), options));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete first_;
  }
  static fs::path* dir_;
  static TrainResult* first_;
};
fs::path* TrainTest::dir_ = nullptr;
TrainResult* TrainTest::first_ = nullptr;

TEST_F(TrainTest, ShortRunWritesConfigMetricsAndCheckpoints) {
  const fs::path& dir = *dir_;
  EXPECT_EQ(first_->env_steps, 800);
  EXPECT_FALSE(first_->stopped);
  // The ratio: 0.05 updates per transition collected once the replay held the 200 warm-up
  // transitions (from the batch step that reached them: 604 transitions).
  EXPECT_EQ(first_->updates, int64_t(0.05 * 604));
  // The resolved config reads back as the same config.
  const TrainConfig back = LoadConfig<TrainConfig>(dir / "config.yaml");
  EXPECT_EQ(ConfigToYaml(back), ConfigToYaml(SmallConfig()));
  // One metrics line per 200 env steps, with the documented keys.
  const auto lines = ReadMetrics(dir);
  ASSERT_EQ(lines.size(), 4u);
  for (const char* k :
       {"env_steps", "updates", "episodes", "sr", "co", "to", "psv", "mean_return", "critic_loss",
        "actor_loss", "alpha", "entropy", "env_steps_per_s", "updates_per_s", "replan_requests",
        "replan_applied", "replan_fallbacks", "replan_dropped"})
    EXPECT_TRUE(lines.back().contains(k)) << k;
  EXPECT_EQ(lines.back()["env_steps"].get<int64_t>(), 800);
  EXPECT_TRUE(lines.front()["warmup"].get<bool>());
  EXPECT_TRUE(lines.back()["critic_loss"].is_number());
  // Checkpoints: the last 2 kept, the latest at 800 steps, the best by validation SR.
  const fs::path latest = Latest(dir);
  EXPECT_EQ(latest.filename().string(), "ckpt-000000000800");
  EXPECT_TRUE(fs::exists(latest / "learner.ckpt"));
  const auto state = nlohmann::json::parse(ReadFile(latest / "state.json"));
  EXPECT_EQ(state["env_steps"].get<int64_t>(), 800);
  EXPECT_TRUE(fs::exists(dir / "checkpoints" / "ckpt-000000000400"));
  EXPECT_TRUE(fs::exists(dir / "checkpoints" / "best.ckpt"));
  EXPECT_TRUE(fs::exists(dir / "val" / "ckpt-000000000400" / "summary.json"));
  // validation.jsonl: the straight baseline once, then one line per validation.
  std::ifstream in(dir / "validation.jsonl");
  std::vector<nlohmann::json> val;
  for (std::string line; std::getline(in, line);) val.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(val.size(), 3u);
  EXPECT_EQ(val[0]["baseline"], "straight");
  // The baseline line is its evaluation's SR; the best SR is the best validation line's.
  const auto baseline =
      nlohmann::json::parse(ReadFile(dir / "val" / "baseline-straight" / "summary.json"));
  EXPECT_EQ(val[0]["sr"].get<double>(), baseline["pooled"]["sr"].get<double>());
  EXPECT_NEAR(first_->best_val_sr,
              std::max(val[1]["pooled"]["sr"].get<double>(), val[2]["pooled"]["sr"].get<double>()),
              1e-3);
  EXPECT_EQ(val[1]["env_steps"].get<int64_t>(), 400);
  EXPECT_EQ(val[2]["env_steps"].get<int64_t>(), 800);
  EXPECT_GE(val[2]["wall_s"].get<double>(), val[1]["wall_s"].get<double>());
  EXPECT_TRUE(val[2]["pooled"].contains("sr"));
}

// train.mean_action_fraction and train.straight_fraction: of 4 slots, 2 act with the mean and
// 1 follows `straight`; their episodes are counted apart in metrics.jsonl.
TEST(TrainSlotsTest, MeanAndStraightSlotsAreCountedApart) {
  const fs::path dir = socnav::testing::TempDir("train_slots");
  TrainConfig cfg = SmallConfig();
  cfg.train.mean_action_fraction = 0.5;
  cfg.train.straight_fraction = 0.25;
  TrainOptions options;
  options.out_dir = dir;
  options.budget_steps = 800;
  options.progress = false;
  RunTraining(cfg, options);
  int64_t all = 0, mean = 0, straight = 0;
  for (const auto& line : ReadMetrics(dir)) {
    ASSERT_TRUE(line.contains("mean_action_episodes"));
    ASSERT_TRUE(line.contains("straight_sr"));
    all += line["interval_episodes"].get<int64_t>();
    mean += line["mean_action_episodes"].get<int64_t>();
    straight += line["straight_episodes"].get<int64_t>();
  }
  EXPECT_GT(mean, 0);
  EXPECT_GT(straight, 0);
  EXPECT_LT(mean + straight, all);
  fs::remove_all(dir);
  // A robot that never moves (max speed 0) stalls in every mean-action episode after 20 steps:
  // 2 mean slots, 60-step episodes, 150 steps each after the 200 warm-up steps.
  cfg.train.teacher.stall_steps = 20;
  cfg.robot.max_speed_mps = 0.0;
  RunTraining(cfg, options);
  const auto lines = ReadMetrics(dir);
  const int64_t taken = lines.back()["takeovers"].get<int64_t>();
  EXPECT_GE(taken, 2 * 2);
  EXPECT_LE(taken, 2 * 3);
  EXPECT_FALSE(lines.back().contains("yields"));
  fs::remove_all(dir);
  // The yielding teacher with every pedestrian counted near: every stall yields, none goes to
  // `straight`; the still robot cannot back off, so each yield ends at its 20-step limit and the
  // slot stalls again 20 steps later.
  cfg.train.teacher.mode = "yield";
  cfg.train.teacher.yield_radius_m = 100.0;
  cfg.train.teacher.yield_max_steps = 20;
  cfg.crowd.peds_min = 1;
  RunTraining(cfg, options);
  const auto yl = ReadMetrics(dir);
  EXPECT_EQ(yl.back()["takeovers"].get<int64_t>(), 0);
  EXPECT_GE(yl.back()["yields"].get<int64_t>(), 2 * 2 * 2);
  fs::remove_all(dir);
  // train.takeover_penalty lands on the transitions where the teacher takes over, in the replay
  // (read back from the checkpoint), and nowhere else: no reward of the env is below -20.
  cfg.train.teacher.mode = "straight";
  cfg.checkpoint.replay = true;
  // The steps the teacher drove are the replay's demonstrations (flag bit 4); the penalised
  // step is the policy's own. With learner.bc.demos=teachers the straight slot's steps are too.
  int64_t takeover_demos = 0;
  for (double penalty : {0.0, -100.0}) {
    cfg.train.takeover_penalty = penalty;
    cfg.learner.bc.weight = penalty != 0 ? 1.0 : 0.0;
    RunTraining(cfg, options);
    const auto metrics = ReadMetrics(dir);
    const int64_t takeovers = metrics.back()["takeovers"].get<int64_t>();
    EXPECT_EQ(metrics.back().contains("bc_rows"), penalty != 0);
    const h5::File replay = h5::File::Open(Latest(dir) / "replay.h5");
    const std::vector<float> rewards = replay.Read<float>("rewards");
    const std::vector<uint8_t> flags = replay.Read<uint8_t>("flags");
    ASSERT_EQ(rewards.size(), flags.size());
    int64_t penalised = 0, demos = 0;
    for (size_t i = 0; i < rewards.size(); ++i) {
      penalised += rewards[i] < -50.0f;
      demos += (flags[i] & 4) != 0;
      if (rewards[i] < -50.0f) {
        EXPECT_EQ(flags[i] & 4, 0);
      }
    }
    EXPECT_EQ(penalised, penalty != 0 ? takeovers : 0) << "penalty " << penalty;
    EXPECT_GT(takeovers, 0);
    EXPECT_GE(demos, takeovers);
    takeover_demos = demos;
    fs::remove_all(dir);
  }
  cfg.learner.bc.demos = "teachers";
  RunTraining(cfg, options);
  {
    const std::vector<uint8_t> flags =
        h5::File::Open(Latest(dir) / "replay.h5").Read<uint8_t>("flags");
    const auto demos = std::count_if(flags.begin(), flags.end(), [](uint8_t f) { return f & 4; });
    // One straight slot, 150 steps after the warm-up.
    EXPECT_GE(demos, takeover_demos + 140);
    fs::remove_all(dir);
  }
  cfg.learner.bc.demos = "takeovers";
  cfg.checkpoint.replay = false;
  cfg.train.takeover_penalty = 0;
  // Cloning with no teacher to clone is refused.
  cfg.train.teacher.stall_steps = 0;
  EXPECT_THROW(ResolveTrainConfig(cfg, ""), ConfigError);
  cfg.train.teacher.stall_steps = 20;
  cfg.learner.bc.weight = 0;
  cfg.train.teacher.mode = "push";
  EXPECT_THROW(ResolveTrainConfig(cfg, ""), ConfigError);
  cfg.train.teacher.mode = "straight";
  cfg.robot.max_speed_mps = 0.5;
  cfg.train.teacher.stall_steps = 0;
  cfg.train.straight_fraction = 0.75;
  EXPECT_THROW(ResolveTrainConfig(cfg, ""), ConfigError);
}

// Reads TFRecords back, checking every length and CRC; returns the payloads.
std::vector<std::string> ReadRecords(const std::string& data) {
  std::vector<std::string> out;
  size_t p = 0;
  auto u32 = [&](size_t at) {
    uint32_t v;
    std::memcpy(&v, data.data() + at, 4);
    return v;
  };
  while (p < data.size()) {
    EXPECT_LE(p + 12, data.size());
    if (p + 12 > data.size()) break;
    uint64_t len;
    std::memcpy(&len, data.data() + p, 8);
    EXPECT_EQ(u32(p + 8), MaskedCrc32c(std::string_view(data.data() + p, 8)));
    EXPECT_LE(p + 12 + len + 4, data.size());
    if (p + 12 + len + 4 > data.size()) break;
    const std::string payload = data.substr(p + 12, len);
    EXPECT_EQ(u32(p + 12 + len), MaskedCrc32c(payload));
    out.push_back(payload);
    p += 12 + len + 4;
  }
  return out;
}

TEST(TensorBoardTest, Crc32cKnownValue) {
  // The CRC-32C check value of "123456789" (RFC 3720, iSCSI).
  EXPECT_EQ(Crc32c("123456789"), 0xe3069283u);
}

TEST_F(TrainTest, TensorBoardEventFileHasValidFraming) {
  fs::path events;
  for (const auto& e : fs::directory_iterator(*dir_))
    if (e.path().filename().string().rfind("events.out.tfevents.", 0) == 0) events = e.path();
  ASSERT_FALSE(events.empty());
  const auto records = ReadRecords(ReadFile(events));
  ASSERT_GT(records.size(), 10u);
  EXPECT_NE(records[0].find("brain.Event:2"), std::string::npos);
  bool sr = false, val = false;
  for (const auto& r : records) {
    sr |= r.find("train/sr") != std::string::npos;
    val |= r.find("val/sr") != std::string::npos;
  }
  EXPECT_TRUE(sr);
  EXPECT_TRUE(val);
  // A scalar event decodes to the value written.
  const std::string e = EncodeScalarEvent(1.5, 7, "x", 0.25f);
  float v;
  std::memcpy(&v, e.data() + e.size() - 4, 4);
  EXPECT_EQ(v, 0.25f);
}

TEST_F(TrainTest, SacLocalPolicyActsFromTheBestCheckpoint) {
  RegisterSacLocalPolicy();
  const TrainConfig cfg = SmallConfig();
  auto policy =
      MakeLocalPolicy("sac:" + (*dir_ / "checkpoints" / "best.ckpt").string(), cfg, DwaConfig{}, 0);
  BatchEnv env(cfg, 3);
  env.Reset();
  policy->Act(env, 0);
  for (int i = 0; i < 6; ++i) {
    EXPECT_GE(env.actions()[i], -1.0f);
    EXPECT_LE(env.actions()[i], 1.0f);
  }
  EXPECT_THROW(MakeLocalPolicy("sac:/no/such.ckpt", cfg, DwaConfig{}, 0), InputError);
}

// The checkpoint records the sensor settings it was trained with; an env with others (the same
// sizes but another field of view, or the memory slots appended) is refused, naming them.
TEST_F(TrainTest, SacLocalPolicyRefusesAnotherObservation) {
  RegisterSacLocalPolicy();
  const std::string ckpt = "sac:" + (*dir_ / "checkpoints" / "best.ckpt").string();
  const auto refusal = [&](const std::string& key, const std::string& value) -> std::string {
    TrainConfig cfg = SmallConfig();
    if (key == "fov_deg") cfg.sensor.fov_deg = std::stod(value);
    if (key == "memory.steps") cfg.sensor.memory.steps = std::stoi(value);
    BatchEnv env(cfg, 2);
    env.Reset();
    try {
      MakeLocalPolicy(ckpt, cfg, DwaConfig{}, 0)->Act(env, 0);
    } catch (const ConfigError& e) {
      return e.what();
    }
    return "";
  };
  EXPECT_EQ(refusal("", ""), "");
  EXPECT_NE(refusal("fov_deg", "180").find("sensor.fov_deg is 90 in the checkpoint, 180 here"),
            std::string::npos)
      << refusal("fov_deg", "180");
  const std::string memory = refusal("memory.steps", "50");
  EXPECT_NE(memory.find("vector_size is 26 in the checkpoint, 38 here"), std::string::npos)
      << memory;
  EXPECT_NE(memory.find("sensor.memory.steps is 0 in the checkpoint, 50 here"), std::string::npos);
  // A checkpoint written before the settings were recorded is compared by its sizes only.
  BatchEnv env(SmallConfig(), 1);
  ObsSpec old = ObsSpecOf(env);
  EXPECT_EQ(ObservationMismatch(old, old), "");
  old.sensor.clear();
  EXPECT_EQ(ObservationMismatch(old, ObsSpecOf(env)), "");
  old.vector_size = 30;
  EXPECT_EQ(ObservationMismatch(old, ObsSpecOf(env)),
            "vector_size is 30 in the checkpoint, 26 here");
}

// sac-sample: draws actions (not the mean), reproducibly for one seed.
TEST_F(TrainTest, SacSamplePolicyDrawsActionsKeyedByTheSeed) {
  RegisterSacLocalPolicy();
  const TrainConfig cfg = SmallConfig();
  const std::string ckpt = (*dir_ / "checkpoints" / "best.ckpt").string();
  BatchEnv env(cfg, 8);
  env.Reset();
  const auto actions_of = [&](const std::string& spec, uint64_t seed) {
    MakeLocalPolicy(spec, cfg, DwaConfig{}, seed)->Act(env, 0);
    return std::vector<float>(env.actions(), env.actions() + 16);
  };
  const std::vector<float> mean = actions_of("sac:" + ckpt, 1);
  EXPECT_EQ(actions_of("sac:" + ckpt, 2), mean);  // the seed does not matter to the mean
  const std::vector<float> a = actions_of("sac-sample:" + ckpt, 1);
  EXPECT_NE(a, mean);
  EXPECT_EQ(actions_of("sac-sample:" + ckpt, 1), a);
  EXPECT_NE(actions_of("sac-sample:" + ckpt, 2), a);
  for (float x : a) {
    EXPECT_GE(x, -1.0f);
    EXPECT_LE(x, 1.0f);
  }
  EXPECT_THROW(MakeLocalPolicy("sac-sample:", cfg, DwaConfig{}, 0), UsageError);
}

TEST_F(TrainTest, RefusesAnExistingRunWithoutResume) {
  TrainOptions options;
  options.out_dir = *dir_;
  options.progress = false;
  options.budget_steps = 900;
  EXPECT_THROW(RunTraining(SmallConfig(), options), UsageError);
  options.out_dir = *dir_ / "fresh";
  options.resume = true;
  EXPECT_THROW(RunTraining(SmallConfig(), options), UsageError);
}

TEST(TrainResumeTest, ResumeContinuesTheCounters) {
  const fs::path dir = socnav::testing::TempDir("train_resume");
  TrainConfig cfg = SmallConfig();
  cfg.validation.interval_steps = 0;
  TrainOptions options;
  options.out_dir = dir;
  options.budget_steps = 400;
  options.progress = false;
  const TrainResult a = RunTraining(cfg, options);
  options.resume = true;
  options.budget_steps = 800;
  const TrainResult b = RunTraining(cfg, options);
  EXPECT_EQ(b.env_steps, 800);
  EXPECT_GT(b.updates, a.updates);
  EXPECT_GE(b.episodes, a.episodes);
  // The ratio carries over; without checkpoint.replay the replay refills to warmup_steps
  // before updates resume, so at most as many updates as an unbroken run.
  EXPECT_LE(b.updates, int64_t(0.05 * 600) + 1);
  const auto lines = ReadMetrics(dir);
  ASSERT_EQ(lines.size(), 4u);
  EXPECT_EQ(lines[1]["env_steps"].get<int64_t>(), 400);
  EXPECT_EQ(lines[2]["env_steps"].get<int64_t>(), 600);
  EXPECT_GE(lines[2]["updates"].get<int64_t>(), a.updates);
  EXPECT_GE(lines[2]["episodes"].get<int64_t>(), a.episodes);
  fs::remove_all(dir);
}

TEST(TrainResumeTest, ResumeWithReplayRestoresIt) {
  const fs::path dir = socnav::testing::TempDir("train_resume_replay");
  TrainConfig cfg = SmallConfig();
  cfg.validation.interval_steps = 0;
  cfg.checkpoint.replay = true;
  TrainOptions options;
  options.out_dir = dir;
  options.budget_steps = 400;
  options.progress = false;
  const TrainResult a = RunTraining(cfg, options);
  EXPECT_TRUE(fs::exists(Latest(dir) / "replay.h5"));
  options.resume = true;
  options.budget_steps = 600;
  const TrainResult b = RunTraining(cfg, options);
  // The replay was full enough already: updates go on at once, at the ratio.
  EXPECT_EQ(b.env_steps, 600);
  EXPECT_EQ(b.updates, int64_t(0.05 * 404));
  EXPECT_GT(b.updates, a.updates);
  fs::remove_all(dir);
}

// What a run's latest checkpoint does next: its deterministic actions and the losses of three
// more updates on batches drawn from its saved replay. (Checkpoint bytes cannot be compared:
// torch keys the optimiser state by parameter addresses.)
struct NextSteps {
  int64_t updates = 0;
  std::vector<float> actions;
  std::vector<double> losses;
};
NextSteps Probe(const TrainConfig& cfg, const fs::path& run) {
  const fs::path c = Latest(run);
  const ObsSpec spec;
  SacLearner learner(cfg.learner, spec);
  learner.Load(c / "learner.ckpt");
  ReplayBuffer replay(cfg.replay, spec, cfg.train.num_envs);
  replay.Load(c / "replay.h5");
  NextSteps out;
  out.updates = learner.updates();
  std::vector<ReplayBatch> batches(3);
  for (auto& b : batches) replay.Sample(16, &b, learner.uses_maps());
  out.actions.resize(32);
  learner.Act(batches[0].obs(), 16, true, out.actions.data());
  for (const auto& b : batches) {
    const SacLosses l = learner.Update(b);
    out.losses.insert(out.losses.end(), {l.critic, l.actor, l.alpha_loss});
  }
  return out;
}

// The synchronous mode: a run stopped at a checkpoint and resumed (with its replay) continues
// exactly as the uninterrupted run: the same learner and replay at the end, so the same
// actions and the same next losses, bit for bit.
TEST(TrainResumeTest, SynchronousResumeContinuesExactly) {
  const fs::path dir = socnav::testing::TempDir("train_sync");
  TrainConfig cfg = SmallConfig();
  cfg.validation.interval_steps = 0;
  cfg.checkpoint.replay = true;
  cfg.train.synchronous = true;
  cfg.train.updates_per_step = 0.2;
  cfg.global.planner = "ppp";  // replanning too (fixed latency in this mode)
  cfg = ResolveTrainConfig(cfg, "");
  TrainOptions options;
  options.progress = false;
  options.out_dir = dir / "whole";
  options.budget_steps = 800;
  const TrainResult whole = RunTraining(cfg, options);
  options.out_dir = dir / "split";
  options.budget_steps = 400;
  RunTraining(cfg, options);
  options.resume = true;
  options.budget_steps = 800;
  const TrainResult resumed = RunTraining(cfg, options);
  EXPECT_EQ(resumed.env_steps, whole.env_steps);
  EXPECT_EQ(resumed.updates, whole.updates);
  EXPECT_EQ(resumed.episodes, whole.episodes);
  EXPECT_GT(whole.updates, 100);
  const NextSteps a = Probe(cfg, dir / "whole"), b = Probe(cfg, dir / "split");
  EXPECT_EQ(a.updates, b.updates);
  EXPECT_EQ(a.actions, b.actions);
  EXPECT_EQ(a.losses, b.losses);
  // The comparison can fail: another seed for the random warm-up gives another learner.
  cfg.train.seed = 1;
  options.out_dir = dir / "other";
  options.resume = false;
  RunTraining(cfg, options);
  EXPECT_NE(Probe(cfg, dir / "other").losses, a.losses);
  fs::remove_all(dir);
}

TEST(TrainConfigTest, OneThreadBudgetSharedByNeed) {
  // Collection and the learner each get the whole budget: each sleeps while it waits.
  for (bool synchronous : {false, true}) {
    TrainConfig c = LoadConfig<TrainConfig>("", {"train.threads=4"});
    c.train.synchronous = synchronous;
    const TrainConfig r = ResolveTrainConfig(c, "");
    EXPECT_EQ(r.learner.torch_threads, 4);
    EXPECT_EQ(r.env.threads, 4);
  }
  // Explicit values win, but not past the budget.
  TrainConfig c = LoadConfig<TrainConfig>("", {"train.threads=4", "env.threads=3"});
  TrainConfig r = ResolveTrainConfig(c, "");
  EXPECT_EQ(r.env.threads, 3);
  EXPECT_EQ(r.learner.torch_threads, 4);
  c = LoadConfig<TrainConfig>("", {"train.threads=2", "learner.torch_threads=1"});
  r = ResolveTrainConfig(c, "");
  EXPECT_EQ(r.env.threads, 2);
  EXPECT_EQ(r.learner.torch_threads, 1);
  c = LoadConfig<TrainConfig>("", {"train.threads=4", "env.threads=5"});
  try {
    ResolveTrainConfig(c, "");
    FAIL();
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("train.threads"), std::string::npos) << e.what();
  }
}

TEST(TrainConfigTest, AutoScenesPickTheMapsOrGeneratedPlans) {
  TrainConfig c = LoadConfig<TrainConfig>("", {"env.scenes=auto", "maps.dir=/no/such/dir"});
  const char* saved = std::getenv("SOCNAV_MAPS");
  const std::string keep = saved ? saved : "";
  ::unsetenv("SOCNAV_MAPS");
  EXPECT_EQ(ResolveTrainConfig(c, "").env.scenes, "proc");
  const fs::path maps = socnav::testing::IgibsonMapsDir();
  if (!maps.empty()) {
    c.maps.dir = maps.string();
    EXPECT_EQ(ResolveTrainConfig(c, "").env.scenes, "igibson");
  }
  if (saved) ::setenv("SOCNAV_MAPS", keep.c_str(), 1);
}

TEST(TrainResumeTest, StopFlagCheckpointsAndReturns) {
  const fs::path dir = socnav::testing::TempDir("train_stop");
  TrainConfig cfg = SmallConfig();
  std::atomic<bool> stop{true};
  TrainOptions options;
  options.out_dir = dir;
  options.budget_steps = 100000;
  options.progress = false;
  options.stop = &stop;
  const TrainResult r = RunTraining(cfg, options);
  EXPECT_TRUE(r.stopped);
  EXPECT_TRUE(fs::exists(Latest(dir) / "learner.ckpt"));
  fs::remove_all(dir);
}

TEST(TrainConfigTest, BadKeyIsAClearError) {
  try {
    LoadConfig<TrainConfig>("", {"train.num_env=8"});
    FAIL() << "no error";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("num_envs"), std::string::npos) << e.what();
  }
  EXPECT_THROW(LoadConfig<TrainConfig>("", {"train.updates_per_step=-1"}), ConfigError);
  EXPECT_THROW(LoadConfig<TrainConfig>("", {"checkpoint.replays=true"}), ConfigError);
}

TEST(TrainConfigTest, PresetsLoad) {
  for (const char* p :
       {"rrl", "rrl_astar", "rrl_ppp", "rl_baseline", "quick", "rrl_memory", "rrl_memory_tuned"}) {
    const fs::path path =
        fs::path(SOCNAV_SOURCE_DIR) / "configs" / "train" / (std::string(p) + ".yaml");
    SCOPED_TRACE(path.string());
    const TrainConfig c = ResolveTrainConfig(LoadConfig<TrainConfig>(path), path.string());
    EXPECT_EQ(c.train.name, p);
    EXPECT_EQ(c.global.mode, "train");
  }
  const fs::path dir = fs::path(SOCNAV_SOURCE_DIR) / "configs" / "train";
  EXPECT_EQ(LoadConfig<TrainConfig>(dir / "rrl_ppp.yaml").global.planner, "ppp");
  EXPECT_EQ(LoadConfig<TrainConfig>(dir / "rrl_astar.yaml").global.planner, "astar");
  EXPECT_EQ(LoadConfig<TrainConfig>(dir / "rl_baseline.yaml").reward.preset, "rl_baseline");
  // rrl_memory is rrl with the command-line options of the README's rrl-bc-memx runs.
  TrainConfig memory = LoadConfig<TrainConfig>(dir / "rrl_memory.yaml");
  TrainConfig rrl = LoadConfig<TrainConfig>(
      dir / "rrl.yaml",
      {"train.mean_action_fraction=0.25", "train.straight_fraction=0.5", "learner.actor_lr=1e-4",
       "learner.critic_lr=1e-4", "learner.alpha_lr=1e-4", "train.teacher.stall_steps=50",
       "train.teacher.mode=yield", "train.takeover_penalty=-10", "learner.bc.weight=1",
       "learner.bc.demos=teachers", "sensor.memory.steps=50", "train.budget_minutes=60"});
  EXPECT_EQ(ConfigToYaml(memory), ConfigToYaml(rrl));
  // rrl_memory_tuned is rrl_memory with the sweep's best values and a budget in env steps.
  TrainConfig tuned = LoadConfig<TrainConfig>(dir / "rrl_memory_tuned.yaml");
  memory = LoadConfig<TrainConfig>(
      dir / "rrl_memory.yaml",
      {"learner.actor_lr=6.6e-4", "learner.critic_lr=6.6e-4", "learner.alpha_lr=6.6e-4",
       "learner.batch_size=384", "train.updates_per_step=0.05", "train.budget_steps=1300000",
       "train.budget_minutes=0", "validation.interval_steps=250000"});
  EXPECT_EQ(ConfigToYaml(tuned), ConfigToYaml(memory));
}

// A 200-step run without validation in a fresh folder; `options` is set up to resume it.
fs::path ShortRun(const std::string& name, const TrainConfig& cfg, TrainOptions* options) {
  const fs::path dir = socnav::testing::TempDir(name);
  options->out_dir = dir;
  options->budget_steps = 200;
  options->progress = false;
  RunTraining(cfg, *options);
  options->resume = true;
  options->budget_steps = 400;
  return dir;
}

TEST(TrainResumeTest, CorruptCheckpointIsRefused) {
  TrainConfig cfg = SmallConfig();
  cfg.validation.interval_steps = 0;
  TrainOptions options;
  const fs::path dir = ShortRun("train_corrupt", cfg, &options);
  const fs::path ckpt = Latest(dir) / "learner.ckpt";
  std::string data = ReadFile(ckpt);
  data[data.size() / 2] ^= 0x5a;
  WriteFileAtomic(ckpt, data);
  try {
    RunTraining(cfg, options);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("learner.ckpt"), std::string::npos) << e.what();
  }
  // A truncated one too.
  WriteFileAtomic(ckpt, ReadFile(ckpt).substr(0, 10));
  EXPECT_THROW(RunTraining(cfg, options), InputError);
  fs::remove_all(dir);
}

TEST(TrainResumeTest, MismatchedArchitectureIsRefused) {
  TrainConfig cfg = SmallConfig();
  cfg.validation.interval_steps = 0;
  TrainOptions options;
  const fs::path dir = ShortRun("train_mismatch", cfg, &options);
  cfg.learner.hidden = {64, 64};
  try {
    RunTraining(cfg, options);
    FAIL() << "no error";
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("does not match"), std::string::npos) << e.what();
  }
  fs::remove_all(dir);
}

}  // namespace
}  // namespace socnav
