#pragma once
// The learner side of a training run: SAC updates paced against collection. Once the replay
// holds enough transitions, every collected transition allows train.updates_per_step more
// updates; the learner thread waits when it is ahead, and collection waits when the learner lags
// by more than a few batches' worth of updates, so the ratio holds whatever the relative speeds.
// With train.synchronous there is no thread: collection runs the allowed updates itself.
//
// Locks, never held while waiting for another out of order: `mu_` (counters, the hand-off
// condition variable), replay (Add vs Sample), learner (Update vs Save), policy (the collection
// policy's weights vs its use).
#include <atomic>
#include <chrono>
#include <condition_variable>
#include <cstdint>
#include <exception>
#include <mutex>
#include <thread>

#include "learner/dist.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/train.h"
#include "learner/train_metrics.h"

namespace socnav {

struct TrainLocks {
  std::mutex replay, learner, policy;
};

class PacedLearner {
 public:
  // `learn_steps`: transitions collected while learning so far (the checkpointed counter).
  // With `dist` (several ranks) every rank collects in lockstep, so the allowed update count
  // is the same on every rank at every step; each update's all-reduce keeps the learners in
  // step, and the slowest rank paces the others' collection through max_lag.
  PacedLearner(const TrainConfig& cfg, int num_envs, SacLearner& learner, ReplayBuffer& replay,
               SacPolicy& policy, TrainLocks& locks, int64_t learn_steps,
               DistGroup* dist = nullptr);
  ~PacedLearner();  // Stop()
  PacedLearner(const PacedLearner&) = delete;
  PacedLearner& operator=(const PacedLearner&) = delete;

  // After collection added `n` transitions (at `env_steps` in all): learning starts once the
  // replay holds enough, more updates are allowed, and collection waits while the learner lags
  // (or, synchronous, runs them). Returns false when the learner thread has failed.
  bool Collected(int n, int64_t env_steps, const std::atomic<bool>* stop);
  // Waits until the updates allowed so far are done, so the ratio holds at the end.
  void Finish(const std::atomic<bool>* stop);
  // The same without a way out but the learner's failure: before a checkpoint of several ranks,
  // so that they all stand at the same update.
  void Drain() { Finish(nullptr); }
  // Joins the learner thread; rethrows its error.
  void Stop();

  bool learning() const { return learning_; }
  int64_t learn_steps() const { return learn_steps_; }
  int64_t updates();
  // The losses since the last call, and the last update's alpha.
  LossSums TakeLosses(double* alpha);
  // Since learning started (the ratio holding): seconds, env steps and updates; 0 before.
  double steady_s() const;
  int64_t steady_env_steps(int64_t env_steps) const { return env_steps - steps_learn0_; }
  int64_t steady_updates() { return updates() - updates_learn0_; }

 private:
  void UpdateOnce();
  void Loop();

  const TrainConfig& cfg_;
  SacLearner& learner_;
  ReplayBuffer& replay_;
  SacPolicy& policy_;
  TrainLocks& locks_;
  DistGroup* const dist_;
  const bool sync_;
  const int64_t learn_min_, max_lag_;
  ReplayBatch batch_;
  std::mutex mu_;
  std::condition_variable cv_;
  bool quit_ = false;
  bool learning_ = false;
  int64_t learn_steps_ = 0, updates_ = 0, allowed_ = 0;
  LossSums losses_;
  double last_alpha_ = 0;
  std::exception_ptr error_;
  std::chrono::steady_clock::time_point t_learn0_;
  int64_t steps_learn0_ = 0, updates_learn0_ = 0;
  std::thread thread_;
};

}  // namespace socnav
