// `socnav train <config.yaml> [key=value ...] [--out DIR] [--budget-steps N]
// [--budget-minutes M] [--resume] [--quiet]`: SAC training (learner/train.h). Torch-free.
#include <csignal>
#include <cstdio>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "learner/train.h"

namespace socnav::cli {
namespace {

struct TrainArgs {
  std::vector<std::string> positional;  // config.yaml, then key=value overrides
  std::string out;
  int64_t budget_steps = -1;
  double budget_minutes = -1;
  bool resume = false, quiet = false;
};

int RunTrainCommand(const TrainArgs& args) {
  std::string config_path;
  std::vector<std::string> overrides;
  SplitConfigArgs("train", args.positional, &config_path, &overrides);
  if (config_path.empty())
    throw UsageError("train: expected a config file first (e.g. configs/train/quick.yaml)");
  if (!std::filesystem::is_regular_file(config_path))
    throw InputError(config_path, "no such config file");
  if (args.budget_steps < -1) throw UsageError("--budget-steps: must be at least 0");
  if (args.budget_minutes < -1) throw UsageError("--budget-minutes: must be at least 0");
  const TrainConfig config =
      ResolveTrainConfig(LoadConfig<TrainConfig>(config_path, overrides), config_path);

  TrainOptions options;
  options.out_dir = args.out.empty() ? std::filesystem::path("runs") / config.train.name
                                     : std::filesystem::path(args.out);
  options.resume = args.resume;
  options.budget_steps = args.budget_steps;
  options.budget_minutes = args.budget_minutes;
  options.progress = !args.quiet;
  const StopSignals signals;
  options.stop = signals.flag();
  const TrainResult result = RunTraining(config, options);

  std::printf("train: %s: %lld env steps, %lld updates, %lld episodes; last checkpoint %s",
              options.out_dir.string().c_str(), (long long)result.env_steps,
              (long long)result.updates, (long long)result.episodes,
              result.last_checkpoint.string().c_str());
  if (result.best_val_sr >= 0) std::printf("; best validation SR %.1f%%", result.best_val_sr);
  std::printf("\n");
  if (result.stopped) {
    std::fprintf(stderr, "train: %s; checkpoint saved; add --resume to the same command to go on\n",
                 signals.Describe());
    return signals.ExitStatus();
  }
  return 0;
}

}  // namespace

void AddTrainCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<TrainArgs>();
  CLI::App* cmd = root.add_subcommand("train", "train the SAC local planner (runs/<name>/)");
  cmd->add_option("args", args->positional,
                  "config.yaml then key.sub=value overrides (e.g. configs/train/quick.yaml "
                  "train.num_envs=16)");
  cmd->add_option("--out", args->out, "run folder (default runs/<train.name or config stem>)");
  cmd->add_option("--budget-steps", args->budget_steps,
                  "stop at this many env steps in total (overrides train.budget_steps)");
  cmd->add_option("--budget-minutes", args->budget_minutes,
                  "stop after this many minutes (overrides train.budget_minutes)");
  cmd->add_flag("--resume", args->resume,
                "continue the run in the folder from its last checkpoint");
  cmd->add_flag("--quiet", args->quiet, "no progress on stderr");
  cmd->callback([args, run] { *run = [args] { return RunTrainCommand(*args); }; });
}

}  // namespace socnav::cli
