// `socnav export`: the actor-only policy of a learner checkpoint (learner/sac.h, ExportPolicy),
// the file that `sac:` evaluates and that experiments commit (experiments/table1/).
#include <cstdio>
#include <filesystem>
#include <memory>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "learner/sac.h"

namespace socnav::cli {
namespace {

namespace fs = std::filesystem;

struct ExportArgs {
  std::string input;  // a learner checkpoint, a checkpoint folder or a run folder
  std::string out;
};

// A run folder exports the checkpoint its validation picked (checkpoints/best.ckpt).
fs::path CheckpointOf(const fs::path& input) {
  if (fs::is_regular_file(input)) return input;
  for (const fs::path& p : {input / "learner.ckpt", input / "checkpoints" / "best.ckpt"})
    if (fs::is_regular_file(p)) return p;
  throw InputError(input.string(),
                   "no checkpoint: expected a learner checkpoint file, a checkpoint folder "
                   "(learner.ckpt) or a run folder (checkpoints/best.ckpt)");
}

int RunExportCommand(const ExportArgs& args) {
  const fs::path in = CheckpointOf(args.input);
  ExportPolicy(in, args.out);
  std::printf("export: %s -> %s (%lld KB)\n", in.string().c_str(), args.out.c_str(),
              static_cast<long long>(fs::file_size(args.out) / 1024));
  return 0;
}

}  // namespace

void AddExportCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<ExportArgs>();
  CLI::App* cmd = root.add_subcommand(
      "export", "write the actor-only policy of a checkpoint (what sac:<file> needs to act)");
  cmd->add_option("checkpoint", args->input,
                  "a learner checkpoint, a checkpoint folder, or a run folder (its best.ckpt)")
      ->required();
  cmd->add_option("--out", args->out, "the policy file")->required();
  cmd->callback([args, run] { *run = [args] { return RunExportCommand(*args); }; });
}

}  // namespace socnav::cli
