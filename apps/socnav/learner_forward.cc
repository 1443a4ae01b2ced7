// The torch-free `socnav` (apps/socnav/CMakeLists.txt): the commands that run a network are
// registered here by name only, and running one -- or naming a `sac:` planner anywhere --
// re-executes the same command line as `socnav-learn`, the build of socnav with the learner,
// found beside this executable. So `socnav --help`, `maps`, `plan`, `eval` with classical
// planners and the env benchmarks never load libtorch.
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <filesystem>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "engine/policy_registry.h"

namespace socnav::cli {
namespace {

char** g_argv = nullptr;

// Replaces this process by socnav-learn with the same arguments; returns only by throwing.
[[noreturn]] void ExecLearner(const std::string& what) {
  std::error_code ec;
  const std::filesystem::path self = std::filesystem::read_symlink("/proc/self/exe", ec);
  const std::filesystem::path learner = self.parent_path() / "socnav-learn";
  if (g_argv) ::execv(learner.c_str(), g_argv);
  throw Error(what + " needs the learner (socnav-learn, with libtorch), which is not runnable at " +
              learner.string() + ": " + std::strerror(errno) + "; build it with scripts/setup.sh");
}

// A subcommand that takes anything (its own --help too) and hands it to socnav-learn.
void AddForwarded(CLI::App* parent, const std::string& name, const std::string& description,
                  Runner* run) {
  CLI::App* cmd = parent->add_subcommand(name, description);
  cmd->set_help_flag();
  cmd->allow_extras();
  cmd->prefix_command();
  const std::string what = parent->get_parent() ? "bench " + name : name;
  cmd->callback([run, what] { *run = [what]() -> int { ExecLearner("'" + what + "'"); }; });
}

}  // namespace

void SetLearnerArgv(char** argv) {
  g_argv = argv;
  // A sac: planner in eval, rollout or a recovery: the whole command moves to socnav-learn
  // before it has written anything (the run folder's lock is close-on-exec).
  for (const char* prefix : {"sac", "sac-sample"})
    RegisterLocalPolicyFactory(prefix,
                               [](const std::string& arg, const WorldConfig&, const DwaConfig&,
                                  uint64_t) -> std::unique_ptr<LocalPolicy> {
                                 ExecLearner("the local planner 'sac:" + arg + "'");
                               });
  for (const char* prefix : {"sac", "sac-sample"})
    RegisterLocalPolicySensor(prefix, [](const std::string& arg) -> std::string {
      ExecLearner("the local planner 'sac:" + arg + "'");
    });
}

void AddExportCommand(CLI::App& root, Runner* run) {
  AddForwarded(&root, "export",
               "write the actor-only policy of a checkpoint (what sac:<file> needs to act)", run);
}

void AddCheckpointCommand(CLI::App& root, Runner* run) {
  AddForwarded(&root, "checkpoint", "inspect checkpoints and exported policies (info)", run);
}

void AddTrainCommand(CLI::App& root, Runner* run) {
  AddForwarded(&root, "average",
               "average the weights of checkpoints of one run into one (sac:<out> reads it)", run);
  AddForwarded(&root, "train", "train the SAC local planner (runs/<name>/)", run);
}

void AddBenchLearnerCommand(CLI::App* bench, Runner* run) {
  AddForwarded(bench, "learner",
               "SAC updates per second for an encoder on synthetic replay contents", run);
}

void AddBenchTrainCommand(CLI::App* bench, Runner* run) {
  AddForwarded(bench, "train",
               "env steps/s and updates/s of a training run at its configured update ratio", run);
}

}  // namespace socnav::cli
