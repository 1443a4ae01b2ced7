#include "learner/collector.h"

#include <algorithm>
#include <cmath>

#include "core/rng.h"
#include "engine/policies.h"
#include "learner/replay.h"

namespace socnav {

Collector::Collector(const TrainConfig& cfg, int num_envs)
    : cfg_(cfg),
      n_(num_envs),
      prioritised_(cfg.replay.sampling == "reward_type"),
      straight_demos_(cfg.train.collect.demos == "teachers"),
      takeover_(cfg.train.collect.teacher, num_envs),
      actions_(size_t(num_envs) * 2),
      kinds_(size_t(num_envs)),
      demos_(size_t(num_envs), 0),
      returns_(size_t(num_envs), 0.0),
      critic_returns_(size_t(num_envs), 0.0) {
  mean_rows_ = int(std::lround(cfg.train.collect.mean_action_fraction * n_));
  straight_rows_ =
      std::min(n_ - mean_rows_, int(std::lround(cfg.train.collect.straight_fraction * n_)));
  sampled_ = n_ - mean_rows_ - straight_rows_;
}

void Collector::BeginEpisodes(const BatchEnv& env) {
  for (int e = 0; e < n_; ++e) takeover_.Reset(e, env.robot(e));
  std::fill(returns_.begin(), returns_.end(), 0.0);
  std::fill(critic_returns_.begin(), critic_returns_.end(), 0.0);
}

void Collector::ChooseActions(BatchEnv& env, int64_t env_steps, SacPolicy& policy,
                              std::mutex& policy_mu) {
  warm_ = env_steps < cfg_.train.warmup_steps;
  if (warm_) {
    Rng rng(cfg_.train.seed, uint64_t(env_steps), 0x3a7);
    for (auto& a : actions_) a = float(rng.Uniform(-1, 1));
  } else {
    {
      std::lock_guard<std::mutex> pk(policy_mu);
      policy.Act(CurrentObs(env), n_, false, actions_.data(), mean_rows_);
    }
    if (cfg_.train.collect.epsilon_random > 0) {
      Rng rng(cfg_.train.seed, uint64_t(env_steps), 0xe95);
      for (int e = 0; e < sampled_; ++e)
        if (rng.Uniform() < cfg_.train.collect.epsilon_random) {
          actions_[2 * size_t(e)] = float(rng.Uniform(-1, 1));
          actions_[2 * size_t(e) + 1] = float(rng.Uniform(-1, 1));
        }
    }
    // The teachers: `straight` in its slots, the takeover teacher where it drives.
    const float* vec = CurrentObs(env).vector_obs;
    for (int e = sampled_; e < n_; ++e) {
      const float* v = vec + size_t(e) * env.vector_size();
      if (is_straight(e)) {
        StraightAction(v, &actions_[2 * size_t(e)]);
        demos_[size_t(e)] = straight_demos_;
      } else {
        demos_[size_t(e)] = takeover_.Act(e, env.robot(e), v, &actions_[2 * size_t(e)]);
      }
    }
  }
  std::copy(actions_.begin(), actions_.end(), env.actions());
}

const float* Collector::StoredRewards(const BatchEnv& env) {
  const float* rw = env.rewards();
  if (cfg_.train.collect.teacher.stall_steps <= 0) return rw;
  const uint8_t* term = env.terminated();
  const uint8_t* trunc = env.truncated();
  const float* stored = rw;
  for (int e = sampled_; e < n_; ++e) {
    if (!is_mean(e)) continue;
    const bool taken =
        takeover_.Observe(e, env.robot(e), env.NearestPedestrianDistance(e), term[e] || trunc[e],
                          !warm_, [&env, e] { return YieldSceneOf(env, e); });
    if (taken && cfg_.train.collect.takeover_penalty != 0) {
      if (stored == rw) {
        penalised_.assign(rw, rw + n_);
        stored = penalised_.data();
      }
      penalised_[size_t(e)] += float(cfg_.train.collect.takeover_penalty);
    }
  }
  return stored;
}

const uint8_t* Collector::Kinds(const BatchEnv& env) {
  if (!prioritised_) return nullptr;
  ClassifyTransitions(env, cfg_.replay, kinds_.data());
  return kinds_.data();
}

int Collector::CountEpisodes(const BatchEnv& env, const float* stored_rewards, TrainStats* stats) {
  const float* rw = env.rewards();
  const uint8_t* term = env.terminated();
  const uint8_t* trunc = env.truncated();
  const auto& finished = env.finished();
  size_t fin = 0;
  int ended = 0;
  for (int e = 0; e < n_; ++e) {
    returns_[size_t(e)] += rw[e];
    critic_returns_[size_t(e)] += stored_rewards[e];
    if (!(term[e] || trunc[e])) continue;
    ++ended;
    if (fin < finished.size()) {
      const EpisodeRecord& r = finished[fin++];
      const double ret = returns_[size_t(e)], critic = critic_returns_[size_t(e)];
      stats->interval.Add(r, ret, critic);
      if (!warm_ && is_mean(e)) stats->mean.Add(r, ret, critic);
      if (!warm_ && is_straight(e)) stats->straight.Add(r, ret, critic);
      stats->recent.Add(r, ret, critic);
    }
    returns_[size_t(e)] = 0;
    critic_returns_[size_t(e)] = 0;
  }
  return ended;
}

}  // namespace socnav
