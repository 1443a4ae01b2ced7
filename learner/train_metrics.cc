#include "learner/train_metrics.h"

#include "core/error.h"

namespace socnav {
namespace {

nlohmann::json NumOrNull(double sum, int64_t n) {
  return n ? nlohmann::json(sum / double(n)) : nlohmann::json();
}

}  // namespace

void EpisodeStats::Add(const EpisodeRecord& r, double ret, double critic_ret) {
  AddOutcome(r.success, r.ped_collision, r.timeout, r.steps, r.psv_steps);
  returns += ret;
  critic_returns += critic_ret;
}

void EpisodeStats::WriteTo(nlohmann::json& j, const std::string& prefix) const {
  if (!prefix.empty()) j[prefix + "episodes"] = episodes;
  j[prefix + "sr"] = Pct(success);
  j[prefix + "co"] = Pct(collision);
  j[prefix + "to"] = Pct(timeout);
  if (!prefix.empty()) return;
  j["psv"] = PsvPct();
  j["mean_return"] = NumOrNull(returns, episodes);
  j["mean_critic_return"] = NumOrNull(critic_returns, episodes);
}

void LossSums::Add(const SacLosses& l) {
  ++n;
  bc += l.bc;
  bc_weight += l.bc_weight;
  bc_rows += l.bc_rows;
  critic += l.critic;
  actor += l.actor;
  alpha_loss += l.alpha_loss;
  alpha += l.alpha;
  entropy += l.entropy;
  q_mean += l.q_mean;
}

void LossSums::WriteTo(nlohmann::json& j, bool with_bc) const {
  j["critic_loss"] = NumOrNull(critic, n);
  j["actor_loss"] = NumOrNull(actor, n);
  j["alpha_loss"] = NumOrNull(alpha_loss, n);
  j["q_mean"] = NumOrNull(q_mean, n);
  j["entropy"] = NumOrNull(entropy, n);
  if (!with_bc) return;
  j["bc_loss"] = NumOrNull(bc, n);
  j["bc_rows"] = NumOrNull(bc_rows, n);
  j["bc_weight"] = NumOrNull(bc_weight, n);
}

MetricsLog::MetricsLog(const std::filesystem::path& run_dir) : tb_(run_dir) {
  file_ = std::fopen((run_dir / "metrics.jsonl").c_str(), "ab");
  if (!file_) throw InputError((run_dir / "metrics.jsonl").string(), "cannot append");
}

MetricsLog::~MetricsLog() {
  if (file_) std::fclose(file_);
}

void MetricsLog::Write(int64_t env_steps, const nlohmann::json& line) {
  const std::string text = line.dump() + "\n";
  std::fwrite(text.data(), 1, text.size(), file_);
  std::fflush(file_);
  for (const auto& [k, v] : line.items())
    if (v.is_number() && k != "env_steps") tb_.Scalar("train/" + k, env_steps, v.get<double>());
  tb_.Flush();
}

void MetricsLog::Scalar(const std::string& tag, int64_t env_steps, double value) {
  tb_.Scalar(tag, env_steps, value);
  tb_.Flush();
}

}  // namespace socnav
