// The training engine (learner/train.h). Torch-free: it drives SacLearner and SacPolicy
// through their headers, so only the torch files (networks.cc, sac.cc, dist.cc) pay torch's
// compile time.
#include "learner/train.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <limits>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <thread>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "engine/progress.h"
#include "learner/collector.h"
#include "learner/paced_learner.h"
#include "learner/replay.h"
#include "learner/run_folder.h"
#include "learner/sac.h"
#include "learner/train_metrics.h"
#include "learner/validation.h"

namespace socnav {
namespace fs = std::filesystem;

// -----------------------------------------------------------------------------------------------
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

// One training session: the parts of learner/train.h wired together. RunTraining drives it.
class Trainer {
 public:
  Trainer(const TrainConfig& cfg, const TrainOptions& options, DistGroup* dist);
  bool Done();
  void BeginEpisodes();
  void CollectStep();
  void LogIfDue();
  void ProgressIfDue();
  void CheckpointIfDue();
  TrainResult Finish();

 private:
  bool BudgetReached() const;
  std::unique_ptr<BatchEnv> MakeEnv(int64_t at_steps);
  void JoinGroup();
  void AggregateForLog(LossSums* losses, int64_t* episodes);
  void CheckRanksAgree();
  void SaveRankCheckpoint();
  RunFolder& folder() { return *folder_; }
  const RunFolder& folder() const { return *folder_; }
  void RestartEpisodes();
  fs::path WriteCheckpoint();
  void Validate(const fs::path& ckpt);
  void ValidateBaselines();
  int64_t NextMultiple(int64_t k) const {
    return k > 0 ? (env_steps_ / k + 1) * k : std::numeric_limits<int64_t>::max();
  }
  double Eta(double steps_per_s) const;

  const TrainConfig& cfg_;
  const TrainOptions& options_;
  DistGroup* const dist_;  // null: one process
  const int rank_, ranks_;
  const int n_;
  const int64_t budget_steps_;
  const double budget_minutes_;
  std::optional<RunFolder> folder_;                   // rank 0's alone
  bool agreed_stop_ = false, agreed_budget_ = false;  // what Done() last decided
  TrainConfig world_;  // cfg_ with the episode seed of the current restart
  std::unique_ptr<BatchEnv> env_;
  std::unique_ptr<SacLearner> learner_;
  std::unique_ptr<ReplayBuffer> replay_;
  std::unique_ptr<Replanner> replanner_;
  std::unique_ptr<SacPolicy> policy_;
  TrainLocks locks_;
  std::unique_ptr<PacedLearner> paced_;
  std::unique_ptr<Collector> collector_;
  std::unique_ptr<Curriculum> curriculum_;  // train.curriculum.enabled
  std::unique_ptr<MetricsLog> metrics_;
  ProgressLine progress_;
  TrainStats stats_;
  int64_t env_steps_ = 0, episodes_ = 0, steps_at_start_ = 0, updates_at_start_ = 0;
  int64_t episodes_total_ = 0;  // over every rank, as of the last checkpoint
  double best_sr_ = -1;
  nlohmann::json last_val_;
  fs::path last_checkpoint_;
  Clock::time_point t_start_, t_log_;
  int64_t steps_at_log_ = 0, updates_at_log_ = 0;
  int64_t next_log_ = 0, next_ckpt_ = 0, next_val_ = 0;
};

Trainer::Trainer(const TrainConfig& cfg, const TrainOptions& options, DistGroup* dist)
    : cfg_(cfg),
      options_(options),
      dist_(dist),
      rank_(dist ? dist->rank() : 0),
      ranks_(dist ? dist->size() : 1),
      n_(cfg.train.num_envs),
      budget_steps_(options.budget_steps >= 0 ? options.budget_steps : cfg.train.budget_steps),
      budget_minutes_(options.budget_minutes >= 0 ? options.budget_minutes
                                                  : cfg.train.budget_minutes),
      world_(cfg),
      progress_(options.progress && (dist ? dist->rank() : 0) == 0, 1.0) {
  ApplyTorchThreads(cfg.learner.torch_threads);
  // Everything that can refuse the config comes before the run folder is written.
  env_ = MakeEnv(0);
  const ObsSpec spec = ObsSpecOf(*env_);
  learner_ = std::make_unique<SacLearner>(cfg.learner, spec);
  auto& counters = learner_->counters();
  if (rank_ == 0) folder_.emplace(options.out_dir, options.resume);
  const fs::path from = folder_ ? folder_->resume_from() : fs::path();
  if (!from.empty()) learner_->Load(from / RunFolder::kLearnerFile);
  if (dist_) JoinGroup();
  const int64_t ranks_before = counters.count("world_size") ? counters["world_size"] : 1;
  counters["world_size"] = ranks_;  // in every checkpoint (socnav checkpoint info)
  if (rank_ == 0 && options.resume && ranks_before != ranks_)
    std::fprintf(stderr,
                 "train: resuming a %lld-rank run with %d rank%s: networks, optimisers and "
                 "counters restored; the replay starts empty on every rank\n",
                 (long long)ranks_before, ranks_, ranks_ > 1 ? "s" : "");
  if (options.resume) env_ = MakeEnv(counters["env_steps"]);
  replay_ = std::make_unique<ReplayBuffer>(cfg.replay, spec, n_, learner_->replay_rays());
  if (!from.empty() && cfg.checkpoint.replay) {
    if (!fs::exists(from / RunFolder::kReplayFile))
      throw InputError((from / RunFolder::kReplayFile).string(),
                       "checkpoint.replay is true but the checkpoint holds no replay");
    replay_->Load(from / RunFolder::kReplayFile);
  }
  replanner_ = std::make_unique<Replanner>(cfg.global, *env_);
  policy_ = learner_->MakePolicy();
  // Each rank's collection samples its own noise stream (rank 0 keeps the one-process stream).
  policy_->set_noise(1 + uint64_t(rank_) * 0x10001, uint64_t(counters["noise_calls"]));
  collector_ = std::make_unique<Collector>(cfg, n_);
  if (cfg.train.curriculum.enabled) {
    curriculum_ =
        std::make_unique<Curriculum>(cfg.train.curriculum, cfg.crowd.peds_min, cfg.crowd.peds_max);
    if (counters.count("curriculum_level_e4"))
      curriculum_->set_level(double(counters["curriculum_level_e4"]) / 1e4);
    env_->set_peds_max(curriculum_->peds_max());
  }

  if (rank_ == 0) {
    fs::create_directories(folder().checkpoints());
    WriteFileAtomic(folder().dir() / "config.yaml", RunConfigYaml(cfg));
    metrics_ = std::make_unique<MetricsLog>(folder().dir());
  }
  env_steps_ = counters["env_steps"];
  episodes_ = rank_ == 0 ? counters["episodes"] : 0;  // the sum over ranks is rank 0's share
  if (counters.count("best_val_sr_e4")) best_sr_ = double(counters["best_val_sr_e4"]) / 1e4;
  if (!from.empty()) best_sr_ = std::max(best_sr_, folder().RecordedBestSr());
  steps_at_start_ = steps_at_log_ = env_steps_;
  updates_at_start_ = updates_at_log_ = learner_->updates();
  paced_ = std::make_unique<PacedLearner>(cfg, n_, *learner_, *replay_, *policy_, locks_,
                                          counters["learn_steps"], dist_);
  t_start_ = t_log_ = Clock::now();  // this session's clock (budget_minutes, wall_s)
  next_log_ = NextMultiple(cfg.train.log_interval);
  next_ckpt_ = NextMultiple(cfg.checkpoint.interval_steps);
  next_val_ = NextMultiple(cfg.validation.interval_steps);
  if (!options.progress || rank_ != 0) return;
  std::fprintf(stderr, "train: %s -> %s; %d envs on %s/train, %s global planner, encoder %s\n",
               cfg.train.name.c_str(), folder().dir().string().c_str(), n_, cfg.env.scenes.c_str(),
               cfg.global.planner.c_str(), cfg.learner.encoder.c_str());
  if (dist_)
    std::fprintf(stderr, "train: %d ranks (%s), %d envs each, effective batch %d x %d\n", ranks_,
                 dist_->env().source.c_str(), n_, ranks_, cfg.learner.batch_size);
  std::fprintf(stderr, "train: %s\n", replay_->Describe().c_str());
  if (!from.empty())
    std::fprintf(stderr, "train: resumed from %s at %lld env steps, %lld updates\n",
                 from.string().c_str(), (long long)env_steps_, (long long)learner_->updates());
}

// Rank 0's learner state (fresh, or the checkpoint it resumed) on every rank, then the gradient
// all-reduce in every update. A resume with another world size keeps networks and optimisers;
// the replay shards start empty in any case.
void Trainer::JoinGroup() {
  const std::string state = dist_->Broadcast(rank_ == 0 ? learner_->SaveToString() : "");
  if (rank_ != 0) learner_->LoadFromString(state, "rank 0's learner state");
  learner_->SetDataParallel(dist_, rank_, ranks_);
  CheckRanksAgree();
}

// Fresh episodes from a seed derived from the step count: after a resume (the episodes in
// flight were not saved), and in the synchronous mode after every checkpoint too, so that the
// uninterrupted run and a resumed one see the same episodes.
std::unique_ptr<BatchEnv> Trainer::MakeEnv(int64_t at_steps) {
  if (at_steps > 0) world_.env.seed = Mix64(cfg_.env.seed ^ uint64_t(at_steps) ^ 0x7e5u);
  auto env = std::make_unique<BatchEnv>(world_, n_);
  if (curriculum_) env->set_peds_max(curriculum_->peds_max());
  return env;
}

bool Trainer::BudgetReached() const {
  if (budget_steps_ > 0 && env_steps_ >= budget_steps_) return true;
  return budget_minutes_ > 0 && Seconds(t_start_, Clock::now()) >= budget_minutes_ * 60;
}

// With several ranks, one small all-reduce per batch step decides for all of them: a signal on
// any rank, or rank 0's budget (its clock is the one that counts), stops every rank at the same
// step, so none is left waiting in a collective.
bool Trainer::Done() {
  agreed_stop_ = options_.stop && options_.stop->load();
  agreed_budget_ = BudgetReached();
  if (dist_) {
    int64_t flags[2] = {agreed_stop_, rank_ == 0 && agreed_budget_};
    dist_->MaxInPlace(flags, 2);
    agreed_stop_ = flags[0] != 0;
    agreed_budget_ = flags[1] != 0;
  }
  return agreed_stop_ || agreed_budget_;
}

// New episodes in every env, their first observations into the replay.
void Trainer::BeginEpisodes() {
  env_->Reset();
  collector_->BeginEpisodes(*env_);
  replanner_->Update(*env_);
  std::lock_guard<std::mutex> lk(locks_.replay);
  replay_->Start(CurrentObs(*env_));
}

// What a resume starts from, done after every checkpoint in the synchronous mode: fresh
// episodes (the last transitions before it bootstrap, like a time limit) and a collection
// policy with the learner's current weights.
void Trainer::RestartEpisodes() {
  replanner_.reset();
  env_ = MakeEnv(env_steps_);
  replanner_ = std::make_unique<Replanner>(cfg_.global, *env_);
  {
    std::lock_guard<std::mutex> pk(locks_.policy);
    learner_->CopyPolicyTo(policy_.get());
  }
  BeginEpisodes();
}

// One batch step: actions, the env step, new plans (before the observation is stored, so it
// names the new waypoints), the transitions into the replay, episode counts, the learner's pace.
void Trainer::CollectStep() {
  // The warm-up and the random actions count this rank's own steps (its replay shard fills).
  collector_->ChooseActions(*env_, env_steps_ / ranks_, *policy_, locks_.policy);
  env_->Step();
  replanner_->Update(*env_);
  const float* stored = collector_->StoredRewards(*env_);
  const uint8_t* kinds = collector_->Kinds(*env_);
  {
    std::lock_guard<std::mutex> lk(locks_.replay);
    replay_->Add(collector_->actions(), stored, env_->terminated(), env_->truncated(),
                 CurrentObs(*env_), FinalObs(*env_), kinds, collector_->demos());
  }
  episodes_ += collector_->CountEpisodes(*env_, stored, &stats_);
  if (curriculum_) {
    curriculum_->Observe(env_->finished());
    env_->set_peds_max(curriculum_->peds_max());
  }
  env_steps_ += int64_t(n_) * ranks_;  // every rank steps its n_ envs in lockstep
  if (!paced_->Collected(n_, env_steps_, options_.stop)) paced_->Stop();  // rethrows its error
}

// metrics.jsonl and TensorBoard: one line per log interval.
void Trainer::LogIfDue() {
  if (env_steps_ < next_log_) return;
  next_log_ = NextMultiple(cfg_.train.log_interval);
  const auto now = Clock::now();
  const double dt = std::max(1e-9, Seconds(t_log_, now));
  double alpha = 0;
  LossSums losses = paced_->TakeLosses(&alpha);
  const int64_t updates = paced_->updates();
  const ReplanCounters rc = replanner_->counters();
  nlohmann::json j;
  int64_t episodes = episodes_;
  if (dist_) AggregateForLog(&losses, &episodes);
  if (rank_ != 0) {
    stats_.ResetInterval();
    return;
  }
  j["env_steps"] = env_steps_;
  j["updates"] = updates;
  j["episodes"] = episodes;
  j["interval_episodes"] = stats_.interval.episodes;
  stats_.interval.WriteTo(j);
  if (collector_->mean_rows() > 0) stats_.mean.WriteTo(j, "mean_action_");
  if (collector_->straight_rows() > 0) stats_.straight.WriteTo(j, "straight_");
  if (cfg_.train.collect.teacher.stall_steps > 0) {
    j["takeovers"] = collector_->takeover().takeovers();
    if (cfg_.train.collect.teacher.mode != "straight")
      j["yields"] = collector_->takeover().yields();
  }
  losses.WriteTo(j, cfg_.learner.bc.weight > 0);
  j["alpha"] = alpha;
  if (curriculum_) {
    j["curriculum_level"] = curriculum_->level();
    j["curriculum_peds_max"] = curriculum_->peds_max();
  }
  j["env_steps_per_s"] = double(env_steps_ - steps_at_log_) / dt;
  j["updates_per_s"] = double(updates - updates_at_log_) / dt;
  j["replay_size"] = replay_->size();  // rank 0's shard
  j["warmup"] = env_steps_ / ranks_ - n_ < cfg_.train.warmup_steps;
  j["world_size"] = ranks_;
  if (dist_) j["allreduce_ms"] = dist_->MedianAllreduceMs();
  j["wall_s"] = Seconds(t_start_, now);
  j["replan_requests"] = rc.requests;
  j["replan_applied"] = rc.applied;
  j["replan_fallbacks"] = rc.fallbacks;
  j["replan_dropped"] = rc.dropped;
  j["replan_latency_p50_ms"] = rc.latency_p50_ms;
  if (!last_val_.is_null()) j.update(last_val_);
  metrics_->Write(env_steps_, j);
  stats_.ResetInterval();
  t_log_ = now;
  steps_at_log_ = env_steps_;
  updates_at_log_ = updates;
}

// The log interval's episode statistics, losses and the episode count summed over the ranks
// (one all-reduce; the means and rates follow from the sums). Replanner and teacher counters
// stay rank 0's.
void Trainer::AggregateForLog(LossSums* l, int64_t* episodes) {
  auto fields = [&](auto&& visit) {
    for (EpisodeStats* e : {&stats_.interval, &stats_.mean, &stats_.straight}) {
      visit(e->episodes), visit(e->success), visit(e->collision), visit(e->timeout);
      visit(e->steps), visit(e->psv_steps), visit(e->returns), visit(e->critic_returns);
    }
    visit(l->n), visit(l->critic), visit(l->actor), visit(l->alpha_loss), visit(l->alpha);
    visit(l->entropy), visit(l->q_mean), visit(l->bc), visit(l->bc_rows), visit(l->bc_weight);
    visit(*episodes);
  };
  std::vector<double> v;
  fields([&](auto& x) { v.push_back(double(x)); });
  dist_->SumInPlace(v.data(), int(v.size()));
  size_t i = 0;
  fields([&](auto& x) { x = static_cast<std::remove_reference_t<decltype(x)>>(v[i++]); });
}

double Trainer::Eta(double sps) const {
  double e = std::numeric_limits<double>::infinity();
  if (budget_steps_ > 0 && sps > 0) e = double(budget_steps_ - env_steps_) / sps;
  if (budget_minutes_ > 0) e = std::min(e, budget_minutes_ * 60 - Seconds(t_start_, Clock::now()));
  return e;
}

void Trainer::ProgressIfDue() {
  if (!progress_.Due()) return;
  const double el = std::max(1e-9, Seconds(t_start_, Clock::now()));
  const double sps = double(env_steps_ - steps_at_start_) / el;
  const int64_t upd = paced_->updates();
  char buf[256];
  std::snprintf(buf, sizeof buf,
                "train: %s env steps  %.0f steps/s  %.1f upd/s  %s updates  %lld episodes"
                "  SR %.1f%%  ETA %s",
                FormatCount(double(env_steps_)).c_str(), sps, double(upd - updates_at_start_) / el,
                FormatCount(double(upd)).c_str(), (long long)episodes_,
                stats_.recent.Pct(stats_.recent.success), FormatDuration(Eta(sps)).c_str());
  progress_.Print(buf);
  if (stats_.recent.episodes > 200) stats_.recent = EpisodeStats();
}

void Trainer::CheckpointIfDue() {
  const bool val_due = env_steps_ >= next_val_;
  if (env_steps_ < next_ckpt_ && !val_due) return;
  next_ckpt_ = NextMultiple(cfg_.checkpoint.interval_steps);
  const fs::path c = WriteCheckpoint();
  if (cfg_.train.synchronous) RestartEpisodes();
  if (val_due) {
    next_val_ = NextMultiple(cfg_.validation.interval_steps);
    if (rank_ == 0) Validate(c);
  }
  // The other ranks wait for rank 0's checkpoint and validation, however long they take,
  // rather than time out in their next collective.
  if (dist_) dist_->WaitForRoot(RunFolder::CheckpointName(env_steps_));
}

// At a checkpoint every rank has done the same updates (the learners drain to the allowed
// count, which is the same everywhere): their parameters must be bit-identical.
void Trainer::CheckRanksAgree() {
  std::string sha;
  {
    std::lock_guard<std::mutex> lk(locks_.learner);
    sha = learner_->ParamsSha256();
  }
  dist_->CheckSame(sha, "params_sha256 after " + std::to_string(learner_->updates()) +
                            " updates at " + std::to_string(env_steps_) + " env steps");
}

// dist.save_all_ranks: this rank's final networks beside the run's checkpoints.
void Trainer::SaveRankCheckpoint() {
  fs::create_directories(options_.out_dir);
  std::lock_guard<std::mutex> lk(locks_.learner);
  auto& counters = learner_->counters();
  counters["env_steps"] = env_steps_;
  counters["episodes"] = episodes_total_;
  counters["learn_steps"] = paced_->learn_steps();
  learner_->Save(options_.out_dir / ("rank" + std::to_string(rank_) + ".ckpt"));
}

fs::path Trainer::WriteCheckpoint() {
  episodes_total_ = episodes_;
  if (dist_) {
    paced_->Drain();
    CheckRanksAgree();
    double e = double(episodes_);
    dist_->SumInPlace(&e, 1);
    episodes_total_ = int64_t(e);
    if (rank_ != 0) return {};
  }
  last_checkpoint_ =
      folder().WriteCheckpoint(env_steps_, cfg_.checkpoint.keep_last, [&](const fs::path& tmp) {
        nlohmann::json state;
        {
          std::lock_guard<std::mutex> lk(locks_.learner);
          auto& counters = learner_->counters();
          counters["env_steps"] = env_steps_;
          counters["episodes"] = episodes_total_;
          counters["learn_steps"] = paced_->learn_steps();
          {
            std::lock_guard<std::mutex> pk(locks_.policy);
            counters["noise_calls"] = int64_t(policy_->noise_calls());
          }
          if (best_sr_ >= 0) counters["best_val_sr_e4"] = int64_t(std::llround(best_sr_ * 1e4));
          if (curriculum_)
            counters["curriculum_level_e4"] = int64_t(std::llround(curriculum_->level() * 1e4));
          learner_->Save(tmp / RunFolder::kLearnerFile);
          state["updates"] = learner_->updates();
          for (const auto& [k, v] : counters) state[k] = v;
        }
        if (cfg_.checkpoint.replay) {
          std::lock_guard<std::mutex> lk(locks_.replay);
          replay_->Save(tmp / RunFolder::kReplayFile);
          state["replay_size"] = replay_->size();
        }
        WriteFileAtomic(tmp / RunFolder::kStateFile, state.dump(1) + "\n");
      });
  return last_checkpoint_;
}

// The baselines' validation SR, once per run folder: the reference lines of the curve.
void Trainer::ValidateBaselines() {
  for (const std::string& b : cfg_.validation.baselines) {
    const fs::path out = folder().ValidationDir("baseline-" + b);
    if (fs::exists(out / "summary.json")) continue;
    const nlohmann::json summary = ValidateLocalPlanner(cfg_, b, out);
    const double sr = summary.at("pooled").at("sr").get<double>();
    folder().AppendValidation({{"baseline", b}, {"sr", sr}, {"pooled", summary.at("pooled")}});
    char buf[160];
    std::snprintf(buf, sizeof buf, "train: validation of the %s baseline: SR %.1f%%", b.c_str(),
                  sr);
    progress_.Note(buf);
  }
}

// A validation of checkpoint `ckpt`: validation.jsonl, TensorBoard, best.ckpt when it is best.
void Trainer::Validate(const fs::path& ckpt) {
  ValidateBaselines();
  const auto t0 = Clock::now();
  const fs::path out = folder().ValidationDir(RunFolder::CheckpointName(env_steps_));
  const nlohmann::json summary = ValidateCheckpoint(cfg_, ckpt / RunFolder::kLearnerFile, out);
  const double sr = summary.at("pooled").at("sr").get<double>();
  const bool best = sr > best_sr_;
  if (best) {
    best_sr_ = sr;
    folder().WriteBest(ckpt, env_steps_, sr);
  }
  last_val_ = {{"val_sr", sr}, {"val_env_steps", env_steps_}, {"val_s", Seconds(t0, Clock::now())}};
  metrics_->Scalar("val/sr", env_steps_, sr);
  folder().AppendValidation({{"env_steps", env_steps_},
                             {"checkpoint", ckpt.filename().string()},
                             {"best", best},
                             {"wall_s", Seconds(t_start_, Clock::now())},
                             {"updates", learner_->updates()},
                             {"pooled", summary.at("pooled")}});
  char buf[160];
  std::snprintf(buf, sizeof buf, "train: validation at %s env steps: SR %.1f%%%s (%.1f s)",
                FormatCount(double(env_steps_)).c_str(), sr, best ? " (best)" : "",
                Seconds(t0, Clock::now()));
  progress_.Note(buf);
}

// The end of the session: the learner finishes the updates the collected steps allow, then a
// final checkpoint and validation (unless the run is resumed at its budget already).
TrainResult Trainer::Finish() {
  // Several ranks finish every allowed update, signal or not: the counts must agree.
  paced_->Finish(dist_ ? nullptr : options_.stop);
  paced_->Stop();
  TrainResult result;
  result.steady_s = paced_->steady_s();
  if (paced_->learning()) {
    const double dt = std::max(1e-9, result.steady_s);
    result.steady_env_steps_per_s = double(paced_->steady_env_steps(env_steps_)) / dt;
    result.steady_updates_per_s = double(paced_->steady_updates()) / dt;
  }
  result.stopped = agreed_stop_ && !agreed_budget_;
  episodes_total_ = episodes_;
  if (env_steps_ > steps_at_start_ || !options_.resume) {
    const fs::path c = WriteCheckpoint();
    // A final validation (unless one ran at this very step) so best.ckpt always exists.
    if (rank_ == 0 && cfg_.validation.interval_steps > 0 && !result.stopped &&
        !(last_val_.contains("val_env_steps") && last_val_["val_env_steps"] == env_steps_))
      Validate(c);
  } else {
    if (rank_ == 0) last_checkpoint_ = folder().resume_from();
    progress_.Note("train: the budget (" + std::to_string(budget_steps_) +
                   " env steps) is reached already");
  }
  if (cfg_.dist.save_all_ranks) SaveRankCheckpoint();
  if (dist_) dist_->WaitForRoot("final");
  progress_.Note("train: " + std::to_string(env_steps_) + " env steps, " +
                 std::to_string(learner_->updates()) + " updates, " +
                 std::to_string(episodes_total_) + " episodes; checkpoint " +
                 last_checkpoint_.string());
  result.last_checkpoint = last_checkpoint_;
  result.env_steps = env_steps_;
  result.updates = learner_->updates();
  result.episodes = episodes_total_;
  result.best_val_sr = best_sr_;
  result.world_size = ranks_;
  result.rank = rank_;
  result.local_episodes = episodes_;
  if (dist_) result.allreduce_ms = dist_->MedianAllreduceMs();
  result.params_sha256 = learner_->ParamsSha256();
  return result;
}

}  // namespace

// -----------------------------------------------------------------------------------------------
TrainResult RunTraining(const TrainConfig& input, const TrainOptions& options) {
  TrainConfig cfg = ResolveTrainConfig(input, "");
  std::unique_ptr<DistGroup> dist;
  if (options.dist.enabled()) {
    if (cfg.checkpoint.replay)
      throw ConfigError(
          "config: checkpoint.replay is not supported with several ranks (each rank's replay "
          "shard starts empty on resume); set checkpoint.replay=false");
    // Other ranks collect other episodes and sample other batches.
    const int r = options.dist.rank;
    if (r > 0) {
      cfg.env.seed = Mix64(cfg.env.seed ^ (0x9e3779b97f4a7c15ULL * uint64_t(r)));
      cfg.train.seed = Mix64(cfg.train.seed ^ (0xc2b2ae3d27d4eb4fULL * uint64_t(r)));
      cfg.replay.seed = Mix64(cfg.replay.seed ^ (0x165667b19e3779f9ULL * uint64_t(r)));
    }
    dist = std::make_unique<DistGroup>(options.dist, cfg.dist.timeout_s);
  }
  try {
    Trainer trainer(cfg, options, dist.get());
    trainer.BeginEpisodes();
    while (!trainer.Done()) {
      trainer.CollectStep();
      trainer.LogIfDue();
      trainer.ProgressIfDue();
      trainer.CheckpointIfDue();
    }
    TrainResult result = trainer.Finish();
    if (dist) dist->Finalize();
    return result;
  } catch (const std::exception& e) {
    // The others name this rank and its reason instead of a bare lost connection.
    if (dist) dist->ReportFailure(std::string(e.what()).substr(0, 300));
    throw;
  }
}

}  // namespace socnav
