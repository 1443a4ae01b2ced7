// Resuming a training run: counters, replay, the synchronous mode, and what is refused.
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
#include "learner/train.h"
#include "tests/learner/train_fixture.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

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
