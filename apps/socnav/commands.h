#pragma once
// Shared pieces of the `socnav` subcommands. Each cmd_*.cc adds its subcommands to the root app
// and, in the subcommand's callback, stores what to run in `*run`; main() runs it and turns
// socnav::Error into one line on stderr and exit status 2.
#include <signal.h>

#include <CLI/CLI.hpp>
#include <atomic>
#include <functional>
#include <string>
#include <vector>

#include "envs/batch_env.h"

namespace socnav::cli {

using Runner = std::function<int()>;

// `--config FILE` and trailing `key.sub=value` overrides for the world config.
struct ConfigArgs {
  std::string config_path;
  std::vector<std::string> overrides;
  WorldConfig Load() const { return LoadConfig<WorldConfig>(config_path, overrides); }
  // A command's own config: the world plus its sections (e.g. `global:`, `dwa:`).
  template <class C>
  C LoadAs() const {
    return LoadConfig<C>(config_path, overrides);
  }
};
void AddConfigArgs(CLI::App* cmd, ConfigArgs* args);
// `--config FILE`, the one way every command that reads a config file takes it. train, eval and
// bench train also take the file as their first argument (SplitConfigArgs), not both at once.
void AddConfigFileOption(CLI::App* cmd, std::string* config_path);

// SIGINT and SIGTERM, while an object lives, set a flag that long runs (eval, train) poll between
// steps so they can save what they have; a second signal ends the process the default way.
class StopSignals {
 public:
  StopSignals();   // installs the handlers
  ~StopSignals();  // restores the previous ones
  const std::atomic<bool>* flag() const;
  int signal() const;  // the signal that stopped the run, 0 if none
  // "interrupted" (SIGINT), "terminated" (SIGTERM) or "stopped"; and the exit status to use.
  const char* Describe() const;
  int ExitStatus() const { return signal() ? 128 + signal() : 3; }

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

// Positional `[config.yaml] [key.sub=value ...]`: the first argument without '=' (before any
// override) is the config file, the rest are overrides; anything else is a UsageError, and so is
// a config file when `config_path` already holds one (from --config).
void SplitConfigArgs(const std::string& command, const std::vector<std::string>& positional,
                     std::string* config_path, std::vector<std::string>* overrides);

// `--scenes SPEC` (any scene argument: envs/scenes.h, ResolveScenes; the command uses its
// `split`) and the older `--maps train|test|proc`, kept as an alias.
void AddScenesOption(CLI::App* cmd, std::string* scenes, std::string* maps,
                     const std::string& split);
// The scene argument given: --maps train|test means "auto", proc "proc"; else --scenes.
std::string SceneArgument(const std::string& scenes, const std::string& maps);

// Parses "X,Y" into two numbers; UsageError naming the option otherwise.
void ParsePoint(const std::string& option, const std::string& text, double* x, double* y);

void AddMapsCommands(CLI::App& root, Runner* run);
void AddPlanCommand(CLI::App& root, Runner* run);
void AddBenchCommands(CLI::App& root, Runner* run);
void AddCrowdCommand(CLI::App& root, Runner* run);
void AddRolloutCommand(CLI::App& root, Runner* run);
void AddEvalCommand(CLI::App& root, Runner* run);
void AddRenderEpisodeCommand(CLI::App& root, Runner* run);
void AddReportCommand(CLI::App& root, Runner* run);
void AddTrainCommand(CLI::App& root, Runner* run);
void AddSweepCommand(CLI::App& root, Runner* run);
void AddExportCommand(CLI::App& root, Runner* run);
void AddCheckpointCommand(CLI::App& root, Runner* run);
// The torch-free build (apps/socnav/learner_forward.cc): learner commands and `sac:` planners
// re-exec socnav-learn with these arguments.
void SetLearnerArgv(char** argv);
void AddBenchEnvCommand(CLI::App* bench, Runner* run);
void AddBenchDwaCommand(CLI::App* bench, Runner* run);
void AddBenchLearnerCommand(CLI::App* bench, Runner* run);
void AddBenchTrainCommand(CLI::App* bench, Runner* run);
void AddBenchRenderCommand(CLI::App* bench, Runner* run);

}  // namespace socnav::cli
