#pragma once
// What a training run logs: episode statistics over a log interval, the learner's losses, and
// the writers of metrics.jsonl (one JSON object per log interval, appended on resume) and of the
// TensorBoard event file (the same scalars against env steps).
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "envs/batch_env.h"
#include "envs/outcomes.h"
#include "learner/sac.h"
#include "learner/tb_writer.h"

namespace socnav {

// Counts over finished episodes. `returns` is the env's reward; `critic_returns` the rewards
// the replay stores (the takeover penalty included), which the critic learns from.
struct EpisodeStats : OutcomeCounts {
  double returns = 0, critic_returns = 0;
  void Add(const EpisodeRecord& r, double ret, double critic_ret);
  // sr, co, to, psv and the mean returns; with `prefix` ("mean_action_"), episodes and the rates.
  void WriteTo(nlohmann::json& j, const std::string& prefix = "") const;
};

// Sums of the losses of the updates in a log interval.
struct LossSums {
  int64_t n = 0;
  double critic = 0, actor = 0, alpha_loss = 0, alpha = 0, entropy = 0, q_mean = 0;
  double bc = 0, bc_rows = 0, bc_weight = 0;
  void Add(const SacLosses& l);
  // Their means (null when no update ran); the cloning terms only with `bc`.
  void WriteTo(nlohmann::json& j, bool bc) const;
};

// metrics.jsonl and the TensorBoard scalars of one training session.
class MetricsLog {
 public:
  explicit MetricsLog(const std::filesystem::path& run_dir);
  ~MetricsLog();
  MetricsLog(const MetricsLog&) = delete;
  MetricsLog& operator=(const MetricsLog&) = delete;
  // One line (flushed) and every number in it as train/<key> in TensorBoard.
  void Write(int64_t env_steps, const nlohmann::json& line);
  // One TensorBoard scalar (e.g. val/sr).
  void Scalar(const std::string& tag, int64_t env_steps, double value);

 private:
  std::FILE* file_ = nullptr;
  TensorBoardWriter tb_;
};

}  // namespace socnav
