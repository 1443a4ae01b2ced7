// `socnav train <config.yaml> [key=value ...] [--out DIR] [--budget-steps N]
// [--budget-minutes M] [--resume] [--quiet] [--nprocs N]`: SAC training (learner/train.h), on
// N local ranks with --nprocs, or as one rank of a torchrun/Slurm launch (learner/dist.h), and
// `socnav average CKPT... --out FILE`: weight averaging over checkpoints. Torch-free.
#include <csignal>
#include <cstdio>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "learner/run_folder.h"
#include "learner/sac.h"
#include "learner/train.h"

namespace socnav::cli {
namespace {

struct TrainArgs {
  std::string config_path;              // --config
  std::vector<std::string> positional;  // config.yaml, then key=value overrides
  std::string out;
  int64_t budget_steps = -1;
  double budget_minutes = -1;
  bool resume = false, quiet = false;
  bool print_config = false;  // print the resolved config on stdout and run nothing
  int nprocs = 0;             // > 0: start this many local ranks
};

int RunTrainCommand(const TrainArgs& args) {
  std::string config_path = args.config_path;
  std::vector<std::string> overrides;
  SplitConfigArgs("train", args.positional, &config_path, &overrides);
  if (config_path.empty())
    throw UsageError("train: expected a config file first (e.g. configs/train/quick.yaml)");
  if (!std::filesystem::is_regular_file(config_path))
    throw MissingFileError(config_path, "no such config file");
  if (args.budget_steps < -1) throw UsageError("--budget-steps: must be at least 0");
  if (args.budget_minutes < -1) throw UsageError("--budget-minutes: must be at least 0");
  const TrainConfig config =
      ResolveTrainConfig(LoadConfig<TrainConfig>(config_path, overrides), config_path);
  if (args.print_config) {
    std::fputs(ConfigToYaml(config).c_str(), stdout);
    return 0;
  }
  TrainOptions options;
  options.out_dir = args.out.empty() ? std::filesystem::path("runs") / config.train.name
                                     : std::filesystem::path(args.out);
  const DistEnv dist = DistEnvFromEnvironment();
  if (args.nprocs > 0) {
    // The config and the run folder are checked once, here, before any rank starts.
    if (dist.enabled())
      throw UsageError("train: --nprocs inside a launched rank (RANK/WORLD_SIZE or SLURM_* set)");
    RunFolder::CheckResume(options.out_dir, args.resume);
    return LaunchLocalRanks(args.nprocs, config.dist.timeout_s + 15);
  }

  options.resume = args.resume;
  options.budget_steps = args.budget_steps;
  options.budget_minutes = args.budget_minutes;
  options.progress = !args.quiet;
  options.dist = dist;
  const StopSignals signals;
  options.stop = signals.flag();
  const TrainResult result = RunTraining(config, options);
  if (result.rank != 0) {
    if (result.stopped)
      std::fprintf(stderr, "train: rank %d: %s; rank 0 saved the checkpoint\n", result.rank,
                   signals.Describe());
    return result.stopped ? signals.ExitStatus() : 0;
  }

  std::printf("train: %s: %lld env steps, %lld updates, %lld episodes; last checkpoint %s",
              options.out_dir.string().c_str(), (long long)result.env_steps,
              (long long)result.updates, (long long)result.episodes,
              result.last_checkpoint.string().c_str());
  if (result.best_val_sr >= 0) std::printf("; best validation SR %.1f%%", result.best_val_sr);
  if (result.world_size > 1) std::printf("; %d ranks", result.world_size);
  std::printf("\n");
  if (result.stopped) {
    std::fprintf(stderr, "train: %s; checkpoint saved; add --resume to the same command to go on\n",
                 signals.Describe());
    return signals.ExitStatus();
  }
  return 0;
}

struct AverageArgs {
  std::vector<std::string> inputs;  // learner.ckpt files, or checkpoint folders holding one
  std::string out;
};

int RunAverageCommand(const AverageArgs& args) {
  std::vector<std::filesystem::path> inputs;
  for (const auto& in : args.inputs) {
    std::filesystem::path p(in);
    if (std::filesystem::is_directory(p)) p /= "learner.ckpt";
    if (!std::filesystem::is_regular_file(p))
      throw MissingFileError(p.string(), "no such checkpoint");
    inputs.push_back(p);
  }
  AverageCheckpoints(inputs, args.out);
  std::printf("average: %zu checkpoints -> %s\n", inputs.size(), args.out.c_str());
  return 0;
}

}  // namespace

void AddTrainCommand(CLI::App& root, Runner* run) {
  {
    auto avg = std::make_shared<AverageArgs>();
    CLI::App* cmd = root.add_subcommand(
        "average", "average the weights of checkpoints of one run into one (sac:<out> reads it)");
    cmd->add_option("checkpoints", avg->inputs,
                    "learner checkpoints (files, or run checkpoint folders)")
        ->required();
    cmd->add_option("--out", avg->out, "the averaged checkpoint")->required();
    cmd->callback([avg, run] { *run = [avg] { return RunAverageCommand(*avg); }; });
  }
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd = root.add_subcommand("train", "train the SAC local planner (runs/<name>/)");
  cmd->add_option("args", args->positional,
                  "config.yaml then key.sub=value overrides (e.g. configs/train/quick.yaml "
                  "train.num_envs=16)");
  AddConfigFileOption(cmd, &args->config_path);
  cmd->add_option("--out", args->out, "run folder (default runs/<train.name or config stem>)");
  cmd->add_option("--budget-steps", args->budget_steps,
                  "stop at this many env steps in total (overrides train.budget_steps)");
  cmd->add_option("--budget-minutes", args->budget_minutes,
                  "stop after this many minutes (overrides train.budget_minutes)");
  cmd->add_flag("--resume", args->resume,
                "continue the run in the folder from its last checkpoint");
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  cmd->add_option("--nprocs", args->nprocs,
                  "data-parallel: start this many ranks on this machine (127.0.0.1), each with "
                  "its share of train.threads")
      ->check(CLI::Range(1, 256));
  cmd->add_flag("--print-config", args->print_config,
                "load and resolve the config, print it as YAML and run nothing (socnav sweep "
                "checks its keys with it)");
  cmd->callback([args, run] { *run = [args] { return RunTrainCommand(*args); }; });
}

}  // namespace socnav::cli
