// socnav: one executable, subcommands for maps, planning, crowds, rollouts and benchmarks.
#include <unistd.h>

#include <algorithm>
#include <csignal>
#include <cstdio>
#include <cstdlib>
#include <iostream>
#include <string>

#include "apps/socnav/commands.h"
#include "core/config.h"
#include "core/error.h"
#ifdef SOCNAV_WITH_LEARNER
#include "learner/sac_planner.h"
#include "learner/train.h"
#endif

namespace socnav::cli {

void AddConfigFileOption(CLI::App* cmd, std::string* config_path) {
  cmd->add_option("--config", *config_path, "YAML config file (default: built-in defaults)")
      ->check(CLI::ExistingFile);
}

void AddConfigArgs(CLI::App* cmd, ConfigArgs* args) {
  AddConfigFileOption(cmd, &args->config_path);
  cmd->add_option("overrides", args->overrides, "config overrides, key.sub=value");
}

namespace {
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};

extern "C" void OnStopSignal(int sig) {
  // Only async-signal-safe work here: the run sees the flag between steps.
  if (g_stop.load()) {
    std::signal(sig, SIG_DFL);
    std::raise(sig);
    return;
  }
  g_signal.store(sig);
  g_stop.store(true);
}
}  // namespace

StopSignals::StopSignals() {
  struct sigaction sa {};
  sa.sa_handler = OnStopSignal;
  sigemptyset(&sa.sa_mask);
  sigaction(SIGINT, &sa, &old_int_);
  sigaction(SIGTERM, &sa, &old_term_);
}

StopSignals::~StopSignals() {
  sigaction(SIGINT, &old_int_, nullptr);
  sigaction(SIGTERM, &old_term_, nullptr);
}

const std::atomic<bool>* StopSignals::flag() const { return &g_stop; }
int StopSignals::signal() const { return g_signal.load(); }
const char* StopSignals::Describe() const {
  return signal() == SIGINT ? "interrupted" : signal() == SIGTERM ? "terminated" : "stopped";
}

void SplitConfigArgs(const std::string& command, const std::vector<std::string>& positional,
                     std::string* config_path, std::vector<std::string>* overrides) {
  const bool from_option = !config_path->empty();
  for (const std::string& a : positional) {
    if (a.find('=') != std::string::npos) {
      overrides->push_back(a);
    } else if (from_option && overrides->empty()) {
      throw UsageError(command + ": the config is given twice (--config " + *config_path +
                       " and '" + a + "'); give it once");
    } else if (config_path->empty() && overrides->empty()) {
      *config_path = a;
    } else {
      throw UsageError(command + ": unexpected argument '" + a + "' (overrides are key.sub=value)");
    }
  }
}

void AddScenesOption(CLI::App* cmd, std::string* scenes, std::string* maps,
                     const std::string& split) {
  cmd->add_option("--scenes", *scenes,
                  "scenes: an iGibson name or PNG, a ROS map_server YAML, proc:<seed>[:<size_m>], "
                  "or a scene set (igibson, proc, auto, a scene-set YAML: its " +
                      split + " split); default " + *scenes);
  cmd->add_option("--maps", *maps, "older spelling: train|test (= --scenes auto), proc")
      ->check(CLI::IsMember({"train", "test", "proc"}));
}

std::string SceneArgument(const std::string& scenes, const std::string& maps) {
  if (maps.empty()) return scenes;
  return maps == "proc" ? "proc" : "auto";
}

void ParsePoint(const std::string& option, const std::string& text, double* x, double* y) {
  char* end = nullptr;
  *x = std::strtod(text.c_str(), &end);
  if (end == text.c_str() || *end != ',')
    throw UsageError(option + ": expected X,Y, got '" + text + "'");
  const char* second = end + 1;
  *y = std::strtod(second, &end);
  if (end == second || *end != '\0')
    throw UsageError(option + ": expected X,Y, got '" + text + "'");
}

}  // namespace socnav::cli

// The thread settings that must be in the environment before the OpenMP and BLAS runtimes start
// (they read it when loaded, before main): waiting threads sleep instead of spinning, because a
// spinning OpenMP thread on a shared 2-core machine (a learner thread, a build, another run)
// slowed a 2-thread env step up to 10x in our measurements; OpenBLAS single-threaded beside
// torch (performance-notes.md). An explicit setting in the environment is kept as it is. The
// re-exec costs ~20 ms, so the quick commands that step no parallel loop (help, maps, plan,
// crowd, render-episode; sweep starts processes that do this themselves) skip it.
void EnsureThreadEnvironment(int argc, char** argv) {
  const std::string first = argc > 1 ? argv[1] : "--help";
  for (const char* quick : {"--help", "-h", "maps", "plan", "crowd", "render-episode", "sweep"})
    if (first == quick) return;
  bool changed = false;
  if (!std::getenv("OMP_WAIT_POLICY")) changed |= setenv("OMP_WAIT_POLICY", "passive", 0) == 0;
  if (!std::getenv("OPENBLAS_NUM_THREADS")) changed |= setenv("OPENBLAS_NUM_THREADS", "1", 0) == 0;
  if (changed) execv("/proc/self/exe", argv);  // on failure, go on with the defaults
}

extern const char* const kSocnavVersion;  // git describe of the tree (version.cmake)

int main(int argc, char** argv) {
  using namespace socnav;
  EnsureThreadEnvironment(argc, argv);
  CLI::App app{"socnav: a batched engine for social-navigation training and evaluation"};
  app.require_subcommand(1);
  app.set_version_flag("--version", std::string("socnav ") + kSocnavVersion);
  cli::Runner run;
  cli::AddMapsCommands(app, &run);
  cli::AddPlanCommand(app, &run);
  cli::AddBenchCommands(app, &run);
  cli::AddCrowdCommand(app, &run);
  cli::AddRolloutCommand(app, &run);
  cli::AddEvalCommand(app, &run);
  cli::AddRenderEpisodeCommand(app, &run);
  cli::AddReportCommand(app, &run);
  cli::AddTrainCommand(app, &run);
  cli::AddSweepCommand(app, &run);
  cli::AddExportCommand(app, &run);
  cli::AddCheckpointCommand(app, &run);
#ifdef SOCNAV_WITH_LEARNER
  // `sac:<checkpoint>` as a local planner (eval, rollout): the engine cannot see learner/.
  RegisterSacLocalPolicy();
#else
  // This build has no learner: its commands and `sac:` planners re-exec socnav-learn.
  cli::SetLearnerArgv(argv);
#endif
  // An unknown first word gets a suggestion rather than CLI11's generic message.
  if (argc > 1 && argv[1][0] != '-') {
    std::vector<std::string> names;
    for (const CLI::App* sub : app.get_subcommands([](CLI::App*) { return true; }))
      names.push_back(sub->get_name());
    if (std::find(names.begin(), names.end(), argv[1]) == names.end()) {
      const std::string near = NearestKey(argv[1], names);
      std::fprintf(stderr, "socnav: error: unknown command '%s'%s; see socnav --help\n", argv[1],
                   near.empty() ? "" : (" (did you mean '" + near + "'?)").c_str());
      return 2;
    }
  }
  try {
    app.parse(argc, argv);
  } catch (const CLI::CallForHelp& e) {
    return app.exit(e);
  } catch (const CLI::CallForAllHelp& e) {
    return app.exit(e);
  } catch (const CLI::ParseError& e) {
    app.exit(e);
    return 2;
  }
  try {
    return run ? run() : 2;
  } catch (const Error& e) {
    std::fprintf(stderr, "socnav: error: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "socnav: internal error: %s\n", e.what());
    return 1;
  }
}
