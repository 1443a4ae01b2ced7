// The training engine (learner/train.h). Torch-free: it drives SacLearner and SacPolicy
// through their headers, so only sac.cc pays torch's compile time.
#include "learner/train.h"

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <limits>
#include <mutex>
#include <nlohmann/json.hpp>
#include <thread>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "engine/eval.h"
#include "engine/policies.h"
#include "engine/policy_registry.h"
#include "engine/takeover.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/tb_writer.h"

namespace socnav {
namespace fs = std::filesystem;
namespace {

using Clock = std::chrono::steady_clock;
double Seconds(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double>(b - a).count();
}

constexpr const char* kCheckpointDir = "checkpoints";
constexpr const char* kLatestFile = "latest";
constexpr const char* kLearnerFile = "learner.ckpt";
constexpr const char* kReplayFile = "replay.h5";
constexpr const char* kStateFile = "state.json";

// ---------------------------------------------------------------------------------------------
// `sac:<checkpoint>` for MakeLocalPolicy: deterministic actions (tanh of the mean), as the
// protocol evaluates. `sac-sample:<checkpoint>` samples the policy instead, with noise keyed by
// the evaluation seed (reproducible for one configuration; which env draws which noise depends
// on the batch): a diagnostic of what the mean action loses, e.g. where it stalls.
class SacLocalPolicy : public LocalPolicy {
 public:
  SacLocalPolicy(const std::string& path, bool sample, uint64_t seed)
      : name_((sample ? "sac-sample:" : "sac:") + path),
        policy_(SacPolicy::FromCheckpoint(path)),
        sample_(sample) {
    if (sample_) policy_->set_noise(seed, 0);
  }
  void Act(BatchEnv& env, int64_t /*step*/) override {
    if (!checked_) {
      const std::string diff = ObservationMismatch(policy_->spec(), ObsSpecOf(env));
      if (!diff.empty())
        throw ConfigError(name_ + ": the checkpoint was trained on another observation (" + diff +
                          "); pass the sensor.* settings it was trained with");
      checked_ = true;
    }
    policy_->Act(CurrentObs(env), env.num_envs(), /*deterministic=*/!sample_, env.actions());
  }
  std::string name() const override { return name_; }

 private:
  std::string name_;
  std::unique_ptr<SacPolicy> policy_;
  bool sample_ = false;
  bool checked_ = false;
};

// ---------------------------------------------------------------------------------------------
// Episode statistics over a log interval.
struct EpisodeStats {
  int64_t episodes = 0, success = 0, collision = 0, timeout = 0, steps = 0, psv_steps = 0;
  double returns = 0;
  void Add(const EpisodeRecord& r, double ret) {
    ++episodes;
    success += r.success;
    collision += r.ped_collision;
    timeout += r.timeout;
    steps += r.steps;
    psv_steps += r.psv_steps;
    returns += ret;
  }
  double Pct(int64_t k) const { return episodes ? 100.0 * double(k) / double(episodes) : 0.0; }
};

struct LossSums {
  int64_t n = 0;
  double critic = 0, actor = 0, alpha_loss = 0, alpha = 0, entropy = 0, q_mean = 0;
  double bc = 0, bc_rows = 0, bc_weight = 0;
  void Add(const SacLosses& l) {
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
};

nlohmann::json NumOrNull(double sum, int64_t n) {
  return n ? nlohmann::json(sum / double(n)) : nlohmann::json();
}

// Appends `line` to the run's validation.jsonl with the pooled summary of the eval written to
// `eval_dir`, or with `fallback`'s entries when that summary cannot be read.
void AppendValidationLine(const fs::path& run_dir, const fs::path& eval_dir, nlohmann::json line,
                          const nlohmann::json& fallback) {
  try {
    line["pooled"] = nlohmann::json::parse(ReadFile(eval_dir / "summary.json"))["pooled"];
  } catch (const std::exception&) {
    line.update(fallback);
  }
  std::ofstream(run_dir / "validation.jsonl", std::ios::app) << line.dump() << "\n";
}

// Checkpoint folders, oldest first.
std::vector<fs::path> CheckpointFolders(const fs::path& dir) {
  std::vector<fs::path> out;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) return out;
  for (const auto& e : fs::directory_iterator(dir)) {
    const std::string n = e.path().filename().string();
    if (e.is_directory() && n.rfind("ckpt-", 0) == 0) out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

std::string StepName(int64_t steps) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "ckpt-%012lld", (long long)steps);
  return buf;
}

std::string FormatCount(double v) {
  char buf[32];
  if (v >= 1e6) std::snprintf(buf, sizeof buf, "%.2fM", v / 1e6);
  else if (v >= 1e4) std::snprintf(buf, sizeof buf, "%.1fk", v / 1e3);
  else std::snprintf(buf, sizeof buf, "%.0f", v);
  return buf;
}

std::string FormatDuration(double s) {
  if (!std::isfinite(s) || s < 0) return "?";
  char buf[32];
  const long t = long(s + 0.5);
  if (t >= 3600) std::snprintf(buf, sizeof buf, "%ldh%02ldm", t / 3600, (t / 60) % 60);
  else std::snprintf(buf, sizeof buf, "%ldm%02lds", t / 60, t % 60);
  return buf;
}

}  // namespace

// -----------------------------------------------------------------------------------------------
void RegisterSacLocalPolicy() {
  for (const bool sample : {false, true}) {
    const std::string prefix = sample ? "sac-sample" : "sac";
    RegisterLocalPolicyFactory(
        prefix, [prefix, sample](const std::string& arg, const WorldConfig& /*config*/,
                                 uint64_t seed) -> std::unique_ptr<LocalPolicy> {
          if (arg.empty())
            throw UsageError("local planner '" + prefix + ":': expected " + prefix + ":<checkpoint>");
          return std::make_unique<SacLocalPolicy>(arg, sample, seed);
        });
  }
}

TrainConfig ResolveTrainConfig(const TrainConfig& input, const std::string& config_path) {
  TrainConfig c = input;
  if (c.train.name.empty())
    c.train.name = config_path.empty() ? "train" : fs::path(config_path).stem().string();
  // Plans apply as soon as they are ready and collection never waits; the synchronous mode
  // uses the fixed latency of evaluation instead, so that the run is reproducible.
  c.global.mode = c.train.synchronous ? "eval" : "train";
  c.env.split = "train";
  if (c.env.scenes == "auto") c.env.scenes = ResolveAutoSceneSet("train", ResolveMapsDir(c.maps.dir));
  // One thread budget (train.threads) for collection and the learner: half each unless one is
  // set explicitly (then the other gets the rest); both all of it when they take turns.
  const int budget = c.train.threads > 0
                         ? c.train.threads
                         : std::max(1, int(std::thread::hardware_concurrency()));
  if (c.learner.torch_threads == 0)
    c.learner.torch_threads =
        c.train.synchronous ? budget
                            : std::max(1, c.env.threads > 0 ? budget - c.env.threads : budget / 2);
  if (c.env.threads == 0)
    c.env.threads = c.train.synchronous ? budget
                                        : std::max(1, budget - c.learner.torch_threads);
  const int used = c.train.synchronous ? std::max(c.env.threads, c.learner.torch_threads)
                                       : c.env.threads + c.learner.torch_threads;
  if (c.train.threads > 0 && used > c.train.threads)
    throw ConfigError("config: env.threads (" + std::to_string(c.env.threads) +
                      ") and learner.torch_threads (" + std::to_string(c.learner.torch_threads) +
                      ") need " + std::to_string(used) + " threads, more than train.threads (" +
                      std::to_string(c.train.threads) + ")");
  if (c.crowd.peds_min > c.crowd.peds_max)
    throw ConfigError("config: crowd.peds_min (" + std::to_string(c.crowd.peds_min) +
                      ") is above crowd.peds_max (" + std::to_string(c.crowd.peds_max) + ")");
  if (c.train.mean_action_fraction + c.train.straight_fraction > 1.0)
    throw ConfigError("config: train.mean_action_fraction + train.straight_fraction is above 1");
  ParseTakeoverMode(c.train.takeover, "train.takeover");
  const bool takeover_demos = c.train.takeover_steps > 0 && c.train.mean_action_fraction > 0;
  const bool straight_demos = c.train.bc_demos == "teachers" && c.train.straight_fraction > 0;
  if (c.learner.bc_weight > 0 && !takeover_demos && !straight_demos)
    throw ConfigError(
        "config: learner.bc_weight needs demonstrations: train.takeover_steps with "
        "train.mean_action_fraction, or train.bc_demos=teachers with train.straight_fraction");
  if (c.validation.peds.empty()) throw ConfigError("config: validation.peds is empty");
  if (c.validation.modes.empty()) throw ConfigError("config: validation.modes is empty");
  return c;
}

double ValidateCheckpoint(const TrainConfig& config, const fs::path& checkpoint,
                          const fs::path& out_dir) {
  return ValidateLocalPlanner(config, "sac:" + checkpoint.string(), out_dir);
}

double ValidateLocalPlanner(const TrainConfig& config, const std::string& local,
                            const fs::path& out_dir) {
  RegisterSacLocalPolicy();
  EvalRunConfig ev;
  static_cast<WorldConfig&>(ev) = static_cast<const WorldConfig&>(config);
  ev.eval.scene_set = config.env.scenes;
  ev.eval.split = "val";
  ev.eval.peds = config.validation.peds;
  ev.eval.modes = config.validation.modes;
  ev.eval.episodes = config.validation.episodes;
  ev.eval.seed = config.validation.seed;
  ev.eval.local = local;
  ev.eval.num_envs = config.validation.num_envs;
  ev.eval.threads = config.env.threads;
  ev.global = config.global;  // ResolveEvalConfig switches it to eval mode
  EvalOptions options;
  options.out_dir = out_dir;
  options.force = true;
  options.progress = false;
  const EvalResult r = RunEval(ev, options);
  if (!r.complete) throw Error("validation stopped before its end");
  const nlohmann::json summary = nlohmann::json::parse(ReadFile(out_dir / "summary.json"));
  return summary.at("pooled").at("sr").get<double>();
}

// -----------------------------------------------------------------------------------------------
TrainResult RunTraining(const TrainConfig& input, const TrainOptions& options) {
  const TrainConfig cfg = ResolveTrainConfig(input, "");
  const fs::path dir = options.out_dir;
  if (dir.empty()) throw UsageError("train: no output folder given");
  const fs::path ckpt_dir = dir / kCheckpointDir;
  const bool have_ckpt = fs::exists(ckpt_dir / kLatestFile);
  if (have_ckpt && !options.resume)
    throw UsageError(dir.string() + ": holds a training run (checkpoints/latest); use --resume "
                     "to continue it, or another --out");
  if (options.resume && !have_ckpt)
    throw UsageError(dir.string() + ": nothing to resume (no checkpoints/latest)");
  const int64_t budget_steps =
      options.budget_steps >= 0 ? options.budget_steps : cfg.train.budget_steps;
  const double budget_minutes =
      options.budget_minutes >= 0 ? options.budget_minutes : cfg.train.budget_minutes;

  ApplyTorchThreads(cfg.learner.torch_threads);
  const int n = cfg.train.num_envs;

  // Everything that can refuse the config comes before the run folder is touched.
  TrainConfig world = cfg;
  fs::path resume_from;
  if (options.resume) {
    const std::string name = ReadFile(ckpt_dir / kLatestFile);
    resume_from = ckpt_dir / name.substr(0, name.find_first_of("\r\n"));
    if (!fs::is_directory(resume_from))
      throw InputError((ckpt_dir / kLatestFile).string(),
                       "names " + resume_from.string() + ", which does not exist");
  }
  // Fresh episodes from a seed derived from the step count: after a resume (the episodes in
  // flight were not saved), and in the synchronous mode after every checkpoint too, so that
  // the uninterrupted run and a resumed one see the same episodes.
  auto make_env = [&](int64_t at_steps) {
    if (at_steps > 0) world.env.seed = Mix64(cfg.env.seed ^ uint64_t(at_steps) ^ 0x7e5u);
    return std::make_unique<BatchEnv>(world, n);
  };
  auto env = make_env(0);
  const ObsSpec spec = ObsSpecOf(*env);
  SacLearner learner(cfg.learner, spec);
  auto& counters = learner.counters();
  if (options.resume) {
    learner.Load(resume_from / kLearnerFile);
    env = make_env(counters["env_steps"]);
  }
  ReplayBuffer replay(cfg.replay, spec, n);
  if (options.resume && cfg.checkpoint.replay) {
    if (!fs::exists(resume_from / kReplayFile))
      throw InputError((resume_from / kReplayFile).string(),
                       "checkpoint.replay is true but the checkpoint holds no replay");
    replay.Load(resume_from / kReplayFile);
  }
  auto replanner = std::make_unique<Replanner>(cfg.global, *env);
  std::unique_ptr<SacPolicy> policy = learner.MakePolicy();
  policy->set_noise(1, uint64_t(counters["noise_calls"]));

  fs::create_directories(ckpt_dir);
  WriteFileAtomic(dir / "config.yaml", ConfigToYaml(cfg));
  TensorBoardWriter tb(dir);  // a new event file per session; TensorBoard reads them all
  std::FILE* metrics = std::fopen((dir / "metrics.jsonl").c_str(), "ab");
  if (!metrics) throw InputError((dir / "metrics.jsonl").string(), "cannot append");

  int64_t env_steps = counters["env_steps"];
  int64_t episodes = counters["episodes"];
  int64_t learn_steps = counters["learn_steps"];  // transitions collected while learning
  double best_sr = counters.count("best_val_sr_e4") ? double(counters["best_val_sr_e4"]) / 1e4
                                                    : -1.0;
  // best.json is written after the checkpoint it names, so it may be newer than the counters.
  if (options.resume && fs::exists(ckpt_dir / "best.json")) {
    try {
      best_sr = std::max(best_sr, nlohmann::json::parse(ReadFile(ckpt_dir / "best.json"))
                                      .at("val_sr")
                                      .get<double>());
    } catch (const std::exception&) {
    }
  }
  const int64_t steps_at_start = env_steps;
  const int64_t updates_at_start = learner.updates();
  const auto t_start = Clock::now();  // this session's clock (budget_minutes, wall_s)
  if (options.progress) {
    std::fprintf(stderr, "train: %s -> %s; %d envs on %s/train, %s global planner, encoder %s\n",
                 cfg.train.name.c_str(), dir.string().c_str(), n, cfg.env.scenes.c_str(),
                 cfg.global.planner.c_str(), cfg.learner.encoder.c_str());
    std::fprintf(stderr, "train: %s\n", replay.Describe().c_str());
    if (options.resume)
      std::fprintf(stderr, "train: resumed from %s at %lld env steps, %lld updates\n",
                   resume_from.string().c_str(), (long long)env_steps,
                   (long long)learner.updates());
  }

  // Shared between collection and the learner thread.
  std::mutex mu, replay_mu, learner_mu, policy_mu;
  std::condition_variable cv;
  bool quit = false;
  bool learning = false;  // the replay holds enough transitions to sample
  int64_t updates = learner.updates();
  int64_t allowed = int64_t(cfg.train.updates_per_step * double(learn_steps));
  LossSums loss_sums;
  double last_alpha = learner.alpha();
  const int64_t max_lag =
      std::max<int64_t>(4, int64_t(std::ceil(cfg.train.updates_per_step * n * 8)));
  const bool maps = learner.uses_maps();
  std::exception_ptr learner_error;

  const bool sync = cfg.train.synchronous;
  // One update: sample, update, count (and copy the weights to the collection policy).
  ReplayBatch batch;
  auto update_once = [&] {
    {
      std::lock_guard<std::mutex> lk(replay_mu);
      replay.Sample(cfg.learner.batch_size, &batch, maps);
    }
    SacLosses l;
    {
      std::lock_guard<std::mutex> lk(learner_mu);
      l = learner.Update(batch);
      if (learner.updates() % cfg.train.policy_sync_updates == 0) {
        std::lock_guard<std::mutex> pk(policy_mu);
        learner.CopyPolicyTo(policy.get());
      }
    }
    std::lock_guard<std::mutex> lk(mu);
    ++updates;
    loss_sums.Add(l);
    last_alpha = l.alpha;
    cv.notify_all();
  };
  // The learner thread (not in the synchronous mode, where collection runs the updates).
  std::thread learner_thread;
  if (!sync) learner_thread = std::thread([&] {
    try {
      for (;;) {
        {
          std::unique_lock<std::mutex> lk(mu);
          cv.wait(lk, [&] { return quit || (learning && updates < allowed); });
          if (quit) return;
        }
        update_once();
      }
    } catch (...) {
      std::lock_guard<std::mutex> lk(mu);
      learner_error = std::current_exception();
      quit = true;
      cv.notify_all();
    }
  });
  auto stop_learner = [&] {
    {
      std::lock_guard<std::mutex> lk(mu);
      quit = true;
    }
    cv.notify_all();
    if (learner_thread.joinable()) learner_thread.join();
  };

  TrainResult result;
  const bool tty = options.progress && ::isatty(2);
  auto write_checkpoint = [&]() -> fs::path {
    const std::string name = StepName(env_steps);
    const fs::path tmp = ckpt_dir / (".tmp-" + name + "." + std::to_string(::getpid()));
    const fs::path final_dir = ckpt_dir / name;
    fs::remove_all(tmp);
    fs::create_directories(tmp);
    nlohmann::json state;
    {
      std::lock_guard<std::mutex> lk(learner_mu);
      counters["env_steps"] = env_steps;
      counters["episodes"] = episodes;
      counters["learn_steps"] = learn_steps;
      {
        std::lock_guard<std::mutex> pk(policy_mu);
        counters["noise_calls"] = int64_t(policy->noise_calls());
      }
      if (best_sr >= 0) counters["best_val_sr_e4"] = int64_t(std::llround(best_sr * 1e4));
      learner.Save(tmp / kLearnerFile);
      state["updates"] = learner.updates();
      for (const auto& [k, v] : counters) state[k] = v;
    }
    if (cfg.checkpoint.replay) {
      std::lock_guard<std::mutex> lk(replay_mu);
      replay.Save(tmp / kReplayFile);
      state["replay_size"] = replay.size();
    }
    WriteFileAtomic(tmp / kStateFile, state.dump(1) + "\n");
    // The same step again (the final checkpoint right after a periodic one): move the old
    // folder aside first, so `latest` names a complete folder but for one rename's moment.
    const fs::path old = ckpt_dir / (".old-" + name + "." + std::to_string(::getpid()));
    fs::remove_all(old);
    if (fs::exists(final_dir)) fs::rename(final_dir, old);
    fs::rename(tmp, final_dir);
    fs::remove_all(old);
    WriteFileAtomic(ckpt_dir / kLatestFile, name + "\n");
    std::vector<fs::path> all = CheckpointFolders(ckpt_dir);
    for (size_t i = 0; i + size_t(cfg.checkpoint.keep_last) < all.size(); ++i)
      fs::remove_all(all[i]);
    result.last_checkpoint = final_dir;
    return final_dir;
  };
  nlohmann::json last_val;
  // The baselines' validation SR, once per run folder: the reference lines of the curve.
  auto validate_baselines = [&] {
    for (const std::string& b : cfg.validation.baselines) {
      const fs::path out = dir / "val" / ("baseline-" + b);
      if (fs::exists(out / "summary.json")) continue;
      const double sr = ValidateLocalPlanner(cfg, b, out);
      AppendValidationLine(dir, out, {{"baseline", b}, {"sr", sr}}, nlohmann::json::object());
      if (options.progress)
        std::fprintf(stderr, "%strain: validation of the %s baseline: SR %.1f%%\n",
                     tty ? "\n" : "", b.c_str(), sr);
    }
  };
  auto validate = [&](const fs::path& ckpt) {
    validate_baselines();
    const auto t0 = Clock::now();
    const fs::path out = dir / "val" / StepName(env_steps);
    const double sr = ValidateCheckpoint(cfg, ckpt / kLearnerFile, out);
    const bool best = sr > best_sr;
    if (best) {
      best_sr = sr;
      WriteFileAtomic(ckpt_dir / "best.ckpt", ReadFile(ckpt / kLearnerFile));
      nlohmann::json b = {{"env_steps", env_steps}, {"val_sr", sr},
                          {"checkpoint", ckpt.filename().string()}};
      WriteFileAtomic(ckpt_dir / "best.json", b.dump(1) + "\n");
    }
    last_val = {{"val_sr", sr}, {"val_env_steps", env_steps},
                {"val_s", Seconds(t0, Clock::now())}};
    tb.Scalar("val/sr", env_steps, sr);
    tb.Flush();
    // validation.jsonl: one line per validation with the pooled summary of the eval.
    AppendValidationLine(dir, out,
                         {{"env_steps", env_steps}, {"checkpoint", ckpt.filename().string()},
                          {"best", best}, {"wall_s", Seconds(t_start, Clock::now())},
                          {"updates", learner.updates()}},
                         {{"sr", sr}});
    if (options.progress)
      std::fprintf(stderr, "%strain: validation at %s env steps: SR %.1f%%%s (%.1f s)\n",
                   tty ? "\n" : "", FormatCount(double(env_steps)).c_str(), sr,
                   best ? " (best)" : "",
                   Seconds(t0, Clock::now()));
  };

  // Collection.
  // Slots [0, sampled) sample the policy, [sampled, n - mean_rows) follow `straight`, the last
  // mean_rows act with the policy's mean.
  const int mean_rows = int(std::lround(cfg.train.mean_action_fraction * n));
  const int straight_rows =
      std::min(n - mean_rows, int(std::lround(cfg.train.straight_fraction * n)));
  const int sampled = n - mean_rows - straight_rows;
  auto is_mean = [&](int e) { return e >= n - mean_rows; };
  auto is_straight = [&](int e) { return e >= sampled && !is_mean(e); };
  // The teacher of stalled mean-action slots (train.takeover_steps).
  TakeoverConfig tc;
  tc.stall_steps = cfg.train.takeover_steps;
  tc.mode = ParseTakeoverMode(cfg.train.takeover, "train.takeover");
  tc.yield_radius_m = cfg.train.yield_radius_m;
  tc.yield_back_m = cfg.train.yield_back_m;
  tc.yield_clear_m = cfg.train.yield_clear_m;
  tc.yield_max_steps = cfg.train.yield_max_steps;
  tc.yield_aside_clear_m = cfg.train.yield_aside_clear_m;
  Takeover takeover(tc, n);
  std::vector<float> penalised;  // the step's rewards with train.takeover_penalty added
  std::vector<float> actions(size_t(n) * 2);
  std::vector<uint8_t> kinds(static_cast<size_t>(n));
  // Which of the step's actions a teacher chose (replay demonstrations, learner.bc_weight).
  std::vector<uint8_t> demos(static_cast<size_t>(n), 0);
  const bool straight_demos = cfg.train.bc_demos == "teachers";
  std::vector<double> returns(size_t(n), 0.0);
  const bool prioritised = cfg.replay.sampling == "reward_type";
  const int64_t learn_min =
      std::max<int64_t>(cfg.learner.batch_size,
                        std::min<int64_t>(cfg.train.warmup_steps, cfg.replay.capacity));
  EpisodeStats interval_stats, recent;
  EpisodeStats interval_mean, interval_straight;  // the mean-action and straight slots
  // The steady state for the result's rates: from the first step that allowed updates.
  auto t_learn0 = t_start;
  int64_t steps_learn0 = env_steps, updates_learn0 = updates;
  auto t_log = t_start, t_progress = t_start;
  int64_t steps_at_log = env_steps, updates_at_log = updates;
  int64_t next_log = (env_steps / cfg.train.log_interval + 1) * cfg.train.log_interval;
  auto next_multiple = [&](int64_t k) {
    return k > 0 ? (env_steps / k + 1) * k : std::numeric_limits<int64_t>::max();
  };
  int64_t next_ckpt = next_multiple(cfg.checkpoint.interval_steps);
  int64_t next_val = next_multiple(cfg.validation.interval_steps);

  auto budget_reached = [&] {
    if (budget_steps > 0 && env_steps >= budget_steps) return true;
    if (budget_minutes > 0 && Seconds(t_start, Clock::now()) >= budget_minutes * 60) return true;
    return false;
  };
  auto eta = [&](double sps) {
    double e = std::numeric_limits<double>::infinity();
    if (budget_steps > 0 && sps > 0) e = double(budget_steps - env_steps) / sps;
    if (budget_minutes > 0)
      e = std::min(e, budget_minutes * 60 - Seconds(t_start, Clock::now()));
    return e;
  };

  // New episodes in every env, their first observations into the replay.
  auto begin_episodes = [&] {
    env->Reset();
    for (int e = 0; e < n; ++e) takeover.Reset(e, env->robot(e));
    replanner->Update(*env);
    std::lock_guard<std::mutex> lk(replay_mu);
    replay.Start(CurrentObs(*env));
  };
  // What a resume starts from, done after every checkpoint in the synchronous mode: fresh
  // episodes (the last transitions before it bootstrap, like a time limit) and a collection
  // policy with the learner's current weights.
  auto restart_episodes = [&] {
    replanner.reset();
    env = make_env(env_steps);
    replanner = std::make_unique<Replanner>(cfg.global, *env);
    std::fill(returns.begin(), returns.end(), 0.0);
    {
      std::lock_guard<std::mutex> pk(policy_mu);
      learner.CopyPolicyTo(policy.get());
    }
    begin_episodes();
  };

  try {
    begin_episodes();
    while (!budget_reached() && !(options.stop && options.stop->load())) {
      // Actions: uniform random during warm-up, else the stochastic policy (epsilon-random),
      // `straight` and the policy's mean in their slots.
      const bool warm = env_steps < cfg.train.warmup_steps;
      if (warm) {
        Rng rng(cfg.train.seed, uint64_t(env_steps), 0x3a7);
        for (auto& a : actions) a = float(rng.Uniform(-1, 1));
      } else {
        {
          std::lock_guard<std::mutex> pk(policy_mu);
          policy->Act(CurrentObs(*env), n, false, actions.data(), mean_rows);
        }
        if (cfg.train.epsilon_random > 0) {
          Rng rng(cfg.train.seed, uint64_t(env_steps), 0xe95);
          for (int e = 0; e < sampled; ++e)
            if (rng.Uniform() < cfg.train.epsilon_random) {
              actions[2 * size_t(e)] = float(rng.Uniform(-1, 1));
              actions[2 * size_t(e) + 1] = float(rng.Uniform(-1, 1));
            }
        }
        const float* vec = CurrentObs(*env).vector_obs;
        for (int e = sampled; e < n; ++e)
          if (is_straight(e)) {
            StraightAction(vec + size_t(e) * env->vector_size(), &actions[2 * size_t(e)]);
            demos[size_t(e)] = straight_demos;
          } else {
            demos[size_t(e)] = takeover.Act(e, env->robot(e), vec + size_t(e) * env->vector_size(),
                                            &actions[2 * size_t(e)]);
          }
      }
      std::copy(actions.begin(), actions.end(), env->actions());
      env->Step();
      // New plans first: the observation stored (and acted on next) names the new waypoints.
      replanner->Update(*env);
      const float* rw = env->rewards();
      const uint8_t* term = env->terminated();
      const uint8_t* trunc = env->truncated();
      // The stall detector, before the transitions go in: the step a teacher takes a slot over
      // carries train.takeover_penalty, so needing the teacher costs the policy something.
      const float* stored_rw = rw;
      if (tc.stall_steps > 0) {
        for (int e = sampled; e < n; ++e) {
          if (!is_mean(e)) continue;
          const bool taken =
              takeover.Observe(e, env->robot(e), env->NearestPedestrianDistance(e),
                               term[e] || trunc[e], !warm,
                               [&env, e] { return YieldSceneOf(*env, e); });
          if (taken && cfg.train.takeover_penalty != 0) {
            if (stored_rw == rw) {
              penalised.assign(rw, rw + n);
              stored_rw = penalised.data();
            }
            penalised[size_t(e)] += float(cfg.train.takeover_penalty);
          }
        }
      }
      if (prioritised)
        ClassifyTransitions(*env, cfg.replay, cfg.sensor.ped_dist_scale_m, kinds.data());
      {
        std::lock_guard<std::mutex> lk(replay_mu);
        replay.Add(actions.data(), stored_rw, term, trunc, CurrentObs(*env), FinalObs(*env),
                   prioritised ? kinds.data() : nullptr, demos.data());
      }
      size_t fin = 0;
      const auto& finished = env->finished();
      for (int e = 0; e < n; ++e) {
        returns[size_t(e)] += rw[e];
        if (term[e] || trunc[e]) {
          if (fin < finished.size()) {
            interval_stats.Add(finished[fin], returns[size_t(e)]);
            if (!warm && is_mean(e)) interval_mean.Add(finished[fin], returns[size_t(e)]);
            if (!warm && is_straight(e)) interval_straight.Add(finished[fin], returns[size_t(e)]);
            recent.Add(finished[fin], returns[size_t(e)]);
            ++fin;
          }
          ++episodes;
          returns[size_t(e)] = 0;
        }
      }
      env_steps += n;
      {
        std::unique_lock<std::mutex> lk(mu);
        if (learner_error) break;
        if (learning || replay.size() >= learn_min) {
          if (!learning) {
            t_learn0 = Clock::now();
            steps_learn0 = env_steps;
            updates_learn0 = updates;
          }
          learning = true;
          learn_steps += n;
          allowed = int64_t(cfg.train.updates_per_step * double(learn_steps));
          cv.notify_all();
        }
        // Keep the ratio: wait while the learner lags too far behind.
        while (!sync && !quit && allowed - updates > max_lag &&
               !(options.stop && options.stop->load()))
          cv.wait_for(lk, std::chrono::milliseconds(50));
      }
      if (sync)
        while (learning && updates < allowed) update_once();

      const auto now = Clock::now();
      if (env_steps >= next_log) {
        next_log = next_multiple(cfg.train.log_interval);
        const double dt = std::max(1e-9, Seconds(t_log, now));
        nlohmann::json j;
        LossSums ls;
        int64_t upd;
        double alpha;
        {
          std::lock_guard<std::mutex> lk(mu);
          ls = loss_sums;
          loss_sums = LossSums();
          upd = updates;
          alpha = last_alpha;
        }
        const ReplanCounters rc = replanner->counters();
        j["env_steps"] = env_steps;
        j["updates"] = upd;
        j["episodes"] = episodes;
        j["interval_episodes"] = interval_stats.episodes;
        j["sr"] = interval_stats.Pct(interval_stats.success);
        j["co"] = interval_stats.Pct(interval_stats.collision);
        j["to"] = interval_stats.Pct(interval_stats.timeout);
        j["psv"] = interval_stats.steps
                       ? 100.0 * double(interval_stats.psv_steps) / double(interval_stats.steps)
                       : 0.0;
        j["mean_return"] = NumOrNull(interval_stats.returns, interval_stats.episodes);
        auto slots = [&](const char* name, const EpisodeStats& st) {
          j[std::string(name) + "_episodes"] = st.episodes;
          j[std::string(name) + "_sr"] = st.Pct(st.success);
          j[std::string(name) + "_co"] = st.Pct(st.collision);
          j[std::string(name) + "_to"] = st.Pct(st.timeout);
        };
        if (mean_rows > 0) slots("mean_action", interval_mean);
        if (straight_rows > 0) slots("straight", interval_straight);
        if (cfg.train.takeover_steps > 0) {
          j["takeovers"] = takeover.takeovers();
          if (tc.mode != TakeoverMode::kStraight) j["yields"] = takeover.yields();
        }
        j["critic_loss"] = NumOrNull(ls.critic, ls.n);
        j["actor_loss"] = NumOrNull(ls.actor, ls.n);
        j["alpha_loss"] = NumOrNull(ls.alpha_loss, ls.n);
        j["q_mean"] = NumOrNull(ls.q_mean, ls.n);
        j["entropy"] = NumOrNull(ls.entropy, ls.n);
        if (cfg.learner.bc_weight > 0) {
          j["bc_loss"] = NumOrNull(ls.bc, ls.n);
          j["bc_rows"] = NumOrNull(ls.bc_rows, ls.n);
          j["bc_weight"] = NumOrNull(ls.bc_weight, ls.n);
        }
        j["alpha"] = alpha;
        j["env_steps_per_s"] = double(env_steps - steps_at_log) / dt;
        j["updates_per_s"] = double(upd - updates_at_log) / dt;
        j["replay_size"] = replay.size();
        j["warmup"] = warm;
        j["wall_s"] = Seconds(t_start, now);
        j["replan_requests"] = rc.requests;
        j["replan_applied"] = rc.applied;
        j["replan_fallbacks"] = rc.fallbacks;
        j["replan_dropped"] = rc.dropped;
        j["replan_latency_p50_ms"] = rc.latency_p50_ms;
        if (!last_val.is_null()) j.update(last_val);
        const std::string line = j.dump() + "\n";
        std::fwrite(line.data(), 1, line.size(), metrics);
        std::fflush(metrics);
        // The same scalars for TensorBoard, against env steps.
        for (const auto& [k, v] : j.items())
          if (v.is_number() && k != "env_steps")
            tb.Scalar("train/" + k, env_steps, v.get<double>());
        tb.Flush();
        interval_stats = EpisodeStats();
        interval_mean = EpisodeStats();
        interval_straight = EpisodeStats();
        t_log = now;
        steps_at_log = env_steps;
        updates_at_log = upd;
      }
      if (options.progress && Seconds(t_progress, now) >= (tty ? 1.0 : 10.0)) {
        const double el = std::max(1e-9, Seconds(t_start, now));
        const double sps = double(env_steps - steps_at_start) / el;
        int64_t upd;
        {
          std::lock_guard<std::mutex> lk(mu);
          upd = updates;
        }
        std::fprintf(stderr,
                     "%strain: %s env steps  %.0f steps/s  %.1f upd/s  %s updates  %lld episodes"
                     "  SR %.1f%%  ETA %s%s",
                     tty ? "\r" : "", FormatCount(double(env_steps)).c_str(), sps,
                     double(upd - updates_at_start) / el,
                     FormatCount(double(upd)).c_str(), (long long)episodes,
                     recent.Pct(recent.success), FormatDuration(eta(sps)).c_str(),
                     tty ? "   " : "\n");
        if (recent.episodes > 200) recent = EpisodeStats();
        t_progress = now;
      }
      const bool val_due = env_steps >= next_val;
      if (env_steps >= next_ckpt || val_due) {
        next_ckpt = next_multiple(cfg.checkpoint.interval_steps);
        const fs::path c = write_checkpoint();
        if (sync) restart_episodes();
        if (val_due) {
          next_val = next_multiple(cfg.validation.interval_steps);
          validate(c);
        }
      }
    }
    {
      // Let the learner finish the updates the collected steps allow, so the ratio holds.
      std::unique_lock<std::mutex> lk(mu);
      while (!quit && learning && updates < allowed && !(options.stop && options.stop->load()))
        cv.wait_for(lk, std::chrono::milliseconds(50));
    }
    stop_learner();
    if (learner_error) std::rethrow_exception(learner_error);
    if (learning) {
      result.steady_s = Seconds(t_learn0, Clock::now());
      const double dt = std::max(1e-9, result.steady_s);
      result.steady_env_steps_per_s = double(env_steps - steps_learn0) / dt;
      result.steady_updates_per_s = double(updates - updates_learn0) / dt;
    }
    result.stopped = options.stop && options.stop->load() && !budget_reached();
    // A resume already at its budget collected nothing: keep its checkpoint as it is.
    if (env_steps > steps_at_start || !options.resume) {
      const fs::path c = write_checkpoint();
      // A final validation (unless one ran at this very step) so best.ckpt always exists.
      if (cfg.validation.interval_steps > 0 && !result.stopped &&
          !(last_val.contains("val_env_steps") && last_val["val_env_steps"] == env_steps))
        validate(c);
    } else {
      result.last_checkpoint = resume_from;
      if (options.progress)
        std::fprintf(stderr, "train: the budget (%lld env steps) is reached already\n",
                     (long long)budget_steps);
    }
  } catch (...) {
    stop_learner();
    std::fclose(metrics);
    throw;
  }
  std::fclose(metrics);
  if (options.progress)
    std::fprintf(stderr, "%strain: %lld env steps, %lld updates, %lld episodes; checkpoint %s\n",
                 tty ? "\n" : "", (long long)env_steps, (long long)learner.updates(),
                 (long long)episodes, result.last_checkpoint.string().c_str());
  result.env_steps = env_steps;
  result.updates = learner.updates();
  result.episodes = episodes;
  result.best_val_sr = best_sr;
  return result;
}

}  // namespace socnav
