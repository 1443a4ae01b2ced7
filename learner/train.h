#pragma once
// The training engine behind `socnav train` (issue 5, "The training engine"); torch-free header.
//
//   TrainConfig config = LoadConfig<TrainConfig>("configs/train/quick.yaml", overrides);
//   (the config: learner/train_config.h; validation: learner/validation.h; the sac: local
//   planner: learner/sac_planner.h)
//   TrainOptions options;  options.out_dir = "runs/quick";
//   TrainResult result = RunTraining(config, options);
//
// Threads. The calling thread collects: a BatchEnv (auto-reset, the training schedule) with a
// Replanner in train mode, batched stochastic inference with a SacPolicy copy (random actions
// during warm-up, the paper's epsilon-random option after it), transitions into the replay.
// One learner thread samples the replay and updates the SacLearner, copying its weights into
// the collection policy every train.policy_sync_updates updates. Three mutexes, never held
// while waiting for another out of order: `mu` (counters, the hand-off condition variable),
// `replay_mu` (Add vs Sample) and `learner_mu` (Update vs Save); `policy_mu` guards the copy.
// The ratio: once the replay holds train.warmup_steps transitions, every collected transition
// allows train.updates_per_step more updates; the learner waits when it is ahead, and
// collection waits when the learner lags by more than a few batches' worth of updates, so the
// ratio holds whatever the relative speeds.
//
// Run folder (options.out_dir): config.yaml (resolved), metrics.jsonl (one object per log
// interval, appended on resume), checkpoints/ckpt-<env steps>/ {learner.ckpt, state.json,
// replay.h5 when checkpoint.replay}, checkpoints/latest (the newest folder's name),
// checkpoints/best.ckpt + best.json (highest validation SR), val/<ckpt name>/ (the eval
// outputs) and validation.jsonl (one line per validation with the pooled summary), and a
// TensorBoard event file per session with the metrics' scalars (learner/tb_writer.h). A
// checkpoint folder is written under a temporary name and renamed, so a crash
// leaves either the old or the new one. Resume restores the networks, optimisers, alpha and
// counters (and the replay with checkpoint.replay); envs restart fresh episodes on a seed
// derived from the step count, and updates run asynchronously, so a resumed run continues the
// counters and the learning, not bit-for-bit the same trajectory. With train.synchronous the
// updates run on the collecting thread and every checkpoint restarts the episodes the way a
// resume does, so a resumed run (with its replay) continues exactly.
//
// Data parallelism (options.dist with world_size > 1, learner/dist.h): every rank runs this loop
// on its own envs and replay shard and averages the gradients of every update with the others.
// One all-reduce per batch step agrees on stopping; env steps, the budget and the intervals
// count all ranks' steps; rank 0 alone owns the run folder; train.warmup_steps counts a rank's
// own steps; checkpoint.replay is refused.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

#include "learner/dist.h"
#include "learner/train_config.h"

namespace socnav {

struct TrainOptions {
  std::filesystem::path out_dir;            // required
  bool resume = false;                      // continue from checkpoints/latest
  int64_t budget_steps = -1;                // >= 0: overrides train.budget_steps
  double budget_minutes = -1;               // >= 0: overrides train.budget_minutes
  bool progress = true;                     // the progress line on stderr
  const std::atomic<bool>* stop = nullptr;  // set by a signal handler: checkpoint and return
  // This process's rank in a data-parallel run (DistEnvFromEnvironment); world_size 1: alone.
  DistEnv dist;
};

struct TrainResult {
  int64_t env_steps = 0, updates = 0, episodes = 0;
  bool stopped = false;     // options.stop ended it (not the budget)
  double best_val_sr = -1;  // -1: no validation ran
  std::filesystem::path last_checkpoint;
  // Rates once learning had started (the ratio holding), before the final checkpoint; 0 when
  // the run ended inside the warm-up.
  double steady_s = 0, steady_env_steps_per_s = 0, steady_updates_per_s = 0;
  int world_size = 1, rank = 0;
  int64_t local_episodes = 0;  // this rank's share of `episodes` (this session's, plus the
                               // resumed count on rank 0)
  double allreduce_ms = 0;     // median per update of the gradient all-reduces (0: one rank)
  std::string params_sha256;   // of the final networks
};

// UsageError for a run folder that already holds checkpoints without options.resume, or
// nothing to resume with it; ConfigError/InputError from the config, maps and checkpoints.
TrainResult RunTraining(const TrainConfig& config, const TrainOptions& options);

}  // namespace socnav
