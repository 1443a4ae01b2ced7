// `socnav bench train [config.yaml] [key=value ...] [--seconds S] [--warmup N] [--json]`: the
// end-to-end rates of a training run (learner/train.h): env steps collected per second while the
// learner runs at the config's train.updates_per_step, and updates per second, measured from
// the end of the warm-up. No validation, no periodic checkpoints, a temporary run folder.
// With --nprocs N (or under torchrun/Slurm variables) the run is data-parallel (learner/dist.h):
// rank 0 reports the run's rates, samples_per_s (updates x batch x ranks) and allreduce_ms.
#include <unistd.h>

#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "learner/train.h"

namespace socnav::cli {
namespace {

struct BenchTrainArgs {
  std::string config_path;              // --config
  std::vector<std::string> positional;  // [config.yaml] then key=value overrides
  double seconds = 60;
  int64_t warmup = 5000;
  int64_t replay = 200000;
  bool json = false;
  std::string scenes;  // any scene argument; "" keeps the config's env.scenes
  int nprocs = 0;      // > 0: this many local ranks
};

int RunBenchTrain(const BenchTrainArgs& args) {
  std::string config_path = args.config_path;
  std::vector<std::string> overrides;
  SplitConfigArgs("bench train", args.positional, &config_path, &overrides);
  if (config_path.empty()) config_path = SOCNAV_SOURCE_DIR "/configs/train/rrl.yaml";
  if (!std::filesystem::is_regular_file(config_path))
    throw MissingFileError(config_path, "no such config file");
  if (!(args.seconds > 0)) throw UsageError("--seconds: must be positive");
  if (args.warmup < 0) throw UsageError("--warmup: must be at least 0");
  if (args.replay < 1) throw UsageError("--replay: must be at least 1");
  TrainConfig config = LoadConfig<TrainConfig>(config_path, overrides);
  if (!args.scenes.empty()) config.env.scenes = args.scenes;
  config.validation.interval_steps = 0;
  config.checkpoint.interval_steps = 0;
  config.train.warmup_steps = args.warmup;
  config.train.budget_steps = 0;
  config.train.budget_minutes = args.seconds / 60.0;
  // A smaller replay than a real run's: the rates do not depend on it, the start-up time does.
  config.replay.capacity = std::min(config.replay.capacity, args.replay);
  const DistEnv dist = DistEnvFromEnvironment();
  if (args.nprocs > 0) {
    if (dist.enabled()) throw UsageError("bench train: --nprocs inside a launched rank");
    ResolveTrainConfig(config, config_path);  // refuse a bad config once, before the ranks
    return LaunchLocalRanks(args.nprocs, config.dist.timeout_s + 15);
  }
  config = ResolveTrainConfig(config, config_path);

  const std::filesystem::path dir =
      std::filesystem::temp_directory_path() / ("socnav-bench-train." + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  TrainOptions options;
  options.out_dir = dir;
  options.progress = !args.json;
  options.dist = dist;
  const StopSignals signals;
  options.stop = signals.flag();
  TrainResult r;
  try {
    r = RunTraining(config, options);
  } catch (...) {
    std::filesystem::remove_all(dir);
    throw;
  }
  std::filesystem::remove_all(dir);
  if (r.rank != 0) return r.stopped ? signals.ExitStatus() : 0;
  if (r.steady_s <= 0)
    throw UsageError("bench train: the run ended inside its warm-up; give more --seconds");
  nlohmann::json j;
  j["bench"] = "train";
  j["env_steps_per_s"] = r.steady_env_steps_per_s;
  j["updates_per_s"] = r.steady_updates_per_s;
  j["samples_per_s"] = r.steady_updates_per_s * config.learner.batch_size * r.world_size;
  j["world_size"] = r.world_size;
  j["allreduce_ms"] = r.allreduce_ms;
  j["updates_per_step"] = config.train.updates_per_step;
  j["seconds"] = r.steady_s;
  j["env_steps"] = r.env_steps;
  j["updates"] = r.updates;
  j["envs"] = config.train.num_envs;
  j["encoder"] = config.learner.encoder;
  j["batch"] = config.learner.batch_size;
  j["scenes"] = config.env.scenes;
  j["global_planner"] = config.global.planner;
  j["synchronous"] = config.train.synchronous;
  j["env_threads"] = config.env.threads;
  j["torch_threads"] = config.learner.torch_threads;
  if (args.json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "bench train: %.0f env steps/s and %.1f updates/s over %.1f s after the warm-up "
        "(ratio %.3g, %d envs on %s, encoder %s, batch %d, %d env + %d torch threads%s; %d "
        "rank%s)\n",
        r.steady_env_steps_per_s, r.steady_updates_per_s, r.steady_s, config.train.updates_per_step,
        config.train.num_envs, config.env.scenes.c_str(), config.learner.encoder.c_str(),
        config.learner.batch_size, config.env.threads, config.learner.torch_threads,
        config.train.synchronous ? ", synchronous" : "", r.world_size, r.world_size > 1 ? "s" : "");
  }
  return r.stopped ? signals.ExitStatus() : 0;
}

}  // namespace

void AddBenchTrainCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchTrainArgs>();
  CLI::App* cmd = bench->add_subcommand(
      "train", "env steps/s and updates/s of a training run at its configured update ratio");
  cmd->add_option("args", args->positional,
                  "[config.yaml (default configs/train/rrl.yaml)] then key.sub=value overrides");
  AddConfigFileOption(cmd, &args->config_path);
  cmd->add_option("--seconds", args->seconds, "run time, warm-up included (default 60)");
  cmd->add_option("--warmup", args->warmup, "random warm-up env steps (default 5000)");
  cmd->add_option("--replay", args->replay,
                  "replay capacity, at most the config's (default 200000)");
  cmd->add_flag("--json", args->json, "one JSON object (env_steps_per_s, updates_per_s, ...)");
  cmd->add_option("--nprocs", args->nprocs, "data-parallel: this many local ranks")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--scenes", args->scenes,
                  "scenes (as env.scenes: an iGibson name or PNG, a ROS map_server YAML, "
                  "proc:<seed>[:<size_m>], or a scene set); default the config's");
  cmd->callback([args, run] { *run = [args] { return RunBenchTrain(*args); }; });
}

}  // namespace socnav::cli
