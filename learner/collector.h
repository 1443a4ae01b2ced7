#pragma once
// The collection side of a training run: who acts in each env slot and how, and what of each
// step goes into the replay.
//
// Slot roles (after warm-up): [0, sampled) sample the policy (with train.collect.epsilon_random),
// [sampled, n - mean_rows) follow `straight`, the last mean_rows act with the policy's mean
// action, and a stalled mean-action slot is driven by the takeover teacher (engine/takeover.h)
// until it hands back. During warm-up every slot acts uniformly at random. The steps a teacher
// drove are marked as demonstrations (train.collect.demos), and the step a teacher takes a slot
// over carries train.collect.takeover_penalty in the stored reward.
#include <cstdint>
#include <mutex>
#include <vector>

#include "engine/takeover.h"
#include "envs/batch_env.h"
#include "learner/sac.h"
#include "learner/train.h"
#include "learner/train_metrics.h"

namespace socnav {

// Episode statistics of a log interval: all slots, the mean-action and `straight` slots (after
// warm-up), and the progress line's recent episodes.
struct TrainStats {
  EpisodeStats interval, mean, straight, recent;
  void ResetInterval() { interval = mean = straight = EpisodeStats(); }
};

class Collector {
 public:
  Collector(const TrainConfig& cfg, int num_envs);

  int mean_rows() const { return mean_rows_; }
  int straight_rows() const { return straight_rows_; }
  // Every slot starts an episode: forget its stall state and its returns.
  void BeginEpisodes(const BatchEnv& env);
  // The step's actions into env.actions(), for the step at `env_steps` collected so far.
  void ChooseActions(BatchEnv& env, int64_t env_steps, SacPolicy& policy, std::mutex& policy_mu);
  // After env.Step(): the stall detector hands stalled slots to the teacher. Returns the rewards
  // to store (the env's, with the takeover penalty added where a teacher took over).
  const float* StoredRewards(const BatchEnv& env);
  // Replay priorities of the step (replay.sampling=reward_type), else null.
  const uint8_t* Kinds(const BatchEnv& env);
  const float* actions() const { return actions_.data(); }
  const uint8_t* demos() const { return demos_.data(); }
  // Adds the step's rewards to the episode returns and the ended episodes to `stats`; returns
  // how many ended.
  int CountEpisodes(const BatchEnv& env, const float* stored_rewards, TrainStats* stats);
  const Takeover& takeover() const { return takeover_; }

 private:
  bool is_mean(int e) const { return e >= n_ - mean_rows_; }
  bool is_straight(int e) const { return e >= sampled_ && !is_mean(e); }

  const TrainConfig& cfg_;
  const int n_;
  int mean_rows_ = 0, straight_rows_ = 0, sampled_ = 0;
  bool warm_ = true;
  const bool prioritised_, straight_demos_;
  Takeover takeover_;
  std::vector<float> actions_, penalised_;
  std::vector<uint8_t> kinds_, demos_;
  std::vector<double> returns_, critic_returns_;
};

}  // namespace socnav
