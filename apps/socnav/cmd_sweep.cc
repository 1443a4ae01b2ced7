// `socnav sweep <sweep.yaml> [key=value ...] [--out DIR] [--workers K] [--threads N] [--status]`:
// hyperparameter sweeps on Optuna's study storage (apps/sweep/README.md). A thin front: the
// study, the samplers and the pruner live in a Python driver on Optuna's API
// (apps/sweep/sweep.py, run by Debian's /usr/bin/python3 with python3-optuna), which starts each
// trial as a `socnav train` run of this same binary. The front execs the driver, so signals
// (SIGINT/SIGTERM: stop with checkpoints) and the exit status are the driver's own.
#include <unistd.h>

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "apps/socnav/commands.h"
#include "core/error.h"

namespace socnav::cli {
namespace {

struct SweepArgs {
  std::vector<std::string> positional;  // sweep.yaml, then key=value overrides
  std::string out;
  int workers = 0, threads = 0;
  bool status = false;
};

int RunSweepCommand(const SweepArgs& args) {
  const char* python_env = std::getenv("SOCNAV_PYTHON");
  const std::string python = python_env && *python_env ? python_env : "/usr/bin/python3";
  const std::filesystem::path driver =
      std::filesystem::path(SOCNAV_SOURCE_DIR) / "apps" / "sweep" / "sweep.py";
  if (!std::filesystem::is_regular_file(driver))
    throw InputError(driver.string(), "the sweep driver is missing from the source folder");
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  if (ec) throw UsageError("sweep: cannot find this executable's path (/proc/self/exe)");

  std::vector<std::string> argv = {python, driver.string(), "--socnav", self.string()};
  argv.insert(argv.end(), args.positional.begin(), args.positional.end());
  if (!args.out.empty()) argv.insert(argv.end(), {"--out", args.out});
  if (args.workers > 0) argv.insert(argv.end(), {"--workers", std::to_string(args.workers)});
  if (args.threads > 0) argv.insert(argv.end(), {"--threads", std::to_string(args.threads)});
  if (args.status) argv.push_back("--status");
  std::vector<char*> c_argv;
  for (std::string& a : argv) c_argv.push_back(a.data());
  c_argv.push_back(nullptr);
  execv(python.c_str(), c_argv.data());
  throw UsageError("sweep: cannot run " + python + " (" + std::strerror(errno) +
                   "); scripts/setup.sh installs python3 with python3-optuna");
}

}  // namespace

void AddSweepCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = root.add_subcommand(
      "sweep",
      "hyperparameter sweep of `socnav train` runs on an Optuna study (apps/sweep/README.md)");
  cmd->add_option("args", args->positional,
                  "sweep.yaml, then key=value: train config overrides for every trial, or "
                  "sweep.<key>=value for the sweep file's own keys");
  cmd->add_option("--out", args->out, "sweep folder (default sweeps/<sweep.name>)");
  cmd->add_option("--workers", args->workers,
                  "trials at a time on this machine (default: one per thread of the budget)");
  cmd->add_option("--threads", args->threads,
                  "thread budget shared by the workers (default: every core)");
  cmd->add_flag("--status", args->status, "print the study as a table and run nothing");
  cmd->callback([args, run] { *run = [args] { return RunSweepCommand(*args); }; });
}

}  // namespace socnav::cli
