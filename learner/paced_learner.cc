#include "learner/paced_learner.h"

#include <algorithm>
#include <cmath>

namespace socnav {

PacedLearner::PacedLearner(const TrainConfig& cfg, int num_envs, SacLearner& learner,
                           ReplayBuffer& replay, SacPolicy& policy, TrainLocks& locks,
                           int64_t learn_steps, DistGroup* dist)
    : cfg_(cfg),
      learner_(learner),
      replay_(replay),
      policy_(policy),
      locks_(locks),
      dist_(dist),
      sync_(cfg.train.synchronous),
      learn_min_(std::max<int64_t>(cfg.learner.batch_size,
                                   std::min<int64_t>(cfg.train.warmup_steps, cfg.replay.capacity))),
      max_lag_(std::max<int64_t>(4, int64_t(std::ceil(cfg.train.updates_per_step * num_envs * 8)))),
      learn_steps_(learn_steps),
      updates_(learner.updates()),
      allowed_(int64_t(cfg.train.updates_per_step * double(learn_steps))),
      last_alpha_(learner.alpha()) {
  if (!sync_) thread_ = std::thread([this] { Loop(); });
}

PacedLearner::~PacedLearner() {
  try {
    Stop();
  } catch (...) {
  }
}

// One update: sample, update, count (and copy the weights to the collection policy).
void PacedLearner::UpdateOnce() {
  {
    std::lock_guard<std::mutex> lk(locks_.replay);
    replay_.Sample(cfg_.learner.batch_size, &batch_, learner_.uses_maps(), learner_.pool());
  }
  SacLosses l;
  {
    std::lock_guard<std::mutex> lk(locks_.learner);
    l = learner_.Update(batch_);
    if (dist_) dist_->EndUpdate();
    if (learner_.updates() % cfg_.train.policy_sync_updates == 0) {
      std::lock_guard<std::mutex> pk(locks_.policy);
      learner_.CopyPolicyTo(&policy_);
    }
  }
  std::lock_guard<std::mutex> lk(mu_);
  ++updates_;
  losses_.Add(l);
  last_alpha_ = l.alpha;
  cv_.notify_all();
}

void PacedLearner::Loop() {
  try {
    for (;;) {
      {
        std::unique_lock<std::mutex> lk(mu_);
        cv_.wait(lk, [&] { return quit_ || (learning_ && updates_ < allowed_); });
        if (quit_) return;
      }
      UpdateOnce();
    }
  } catch (...) {
    std::lock_guard<std::mutex> lk(mu_);
    error_ = std::current_exception();
    quit_ = true;
    cv_.notify_all();
  }
}

bool PacedLearner::Collected(int n, int64_t env_steps, const std::atomic<bool>* stop) {
  {
    std::unique_lock<std::mutex> lk(mu_);
    if (error_) return false;
    if (learning_ || replay_.size() >= learn_min_) {
      if (!learning_) {
        t_learn0_ = std::chrono::steady_clock::now();
        steps_learn0_ = env_steps;
        updates_learn0_ = updates_;
      }
      learning_ = true;
      learn_steps_ += n;
      allowed_ = int64_t(cfg_.train.updates_per_step * double(learn_steps_));
      cv_.notify_all();
    }
    // Keep the ratio: wait while the learner lags too far behind. Not before learning starts:
    // a run stopped by a signal may resume further behind than max_lag, with a replay that
    // must fill again before the learner can run.
    while (!sync_ && !quit_ && learning_ && allowed_ - updates_ > max_lag_ &&
           !(stop && stop->load()))
      cv_.wait_for(lk, std::chrono::milliseconds(50));
  }
  if (sync_)
    while (learning_ && updates_ < allowed_) UpdateOnce();
  return true;
}

void PacedLearner::Finish(const std::atomic<bool>* stop) {
  std::unique_lock<std::mutex> lk(mu_);
  while (!quit_ && learning_ && updates_ < allowed_ && !(stop && stop->load()))
    cv_.wait_for(lk, std::chrono::milliseconds(50));
}

void PacedLearner::Stop() {
  {
    std::lock_guard<std::mutex> lk(mu_);
    quit_ = true;
  }
  cv_.notify_all();
  if (thread_.joinable()) thread_.join();
  if (error_) {
    auto e = error_;
    error_ = nullptr;
    std::rethrow_exception(e);
  }
}

int64_t PacedLearner::updates() {
  std::lock_guard<std::mutex> lk(mu_);
  return updates_;
}

LossSums PacedLearner::TakeLosses(double* alpha) {
  std::lock_guard<std::mutex> lk(mu_);
  LossSums out = losses_;
  losses_ = LossSums();
  *alpha = last_alpha_;
  return out;
}

double PacedLearner::steady_s() const {
  if (!learning_) return 0;
  return std::chrono::duration<double>(std::chrono::steady_clock::now() - t_learn0_).count();
}

}  // namespace socnav
