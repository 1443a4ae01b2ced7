// `socnav checkpoint info <ckpt> [--json]`: what a learner checkpoint or an exported policy
// holds (learner/checkpoint_info.h), e.g. to check that the ranks of a run agree
// (dist.save_all_ranks: rank<k>.ckpt files with one params_sha256).
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "learner/checkpoint_info.h"

namespace socnav::cli {
namespace {

struct CheckpointInfoArgs {
  std::string path;  // a checkpoint file, or a checkpoint folder holding learner.ckpt
  bool json = false;
};

int RunCheckpointInfo(const CheckpointInfoArgs& args) {
  std::filesystem::path p(args.path);
  if (std::filesystem::is_directory(p)) p /= "learner.ckpt";
  if (!std::filesystem::is_regular_file(p))
    throw MissingFileError(p.string(), "no such checkpoint");
  const nlohmann::json j = CheckpointInfo(p);
  if (args.json) {
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  for (const char* key :
       {"file", "kind", "encoder", "map_cells", "vector_size", "hidden", "env_steps", "updates",
        "world_size", "parameters", "bytes", "architecture_digest", "config_digest",
        "params_sha256", "policy_sha256"}) {
    const nlohmann::json& v = j.at(key);
    std::printf("%-20s %s\n", key, v.is_string() ? v.get<std::string>().c_str() : v.dump().c_str());
  }
  return 0;
}

}  // namespace

void AddCheckpointCommand(CLI::App& root, Runner* run) {
  CLI::App* group = root.add_subcommand("checkpoint", "inspect checkpoints and exported policies");
  group->require_subcommand(1);
  auto args = std::make_shared<CheckpointInfoArgs>();
  CLI::App* info = group->add_subcommand(
      "info", "config digest, counters, world size, sizes and params_sha256 of a checkpoint");
  info->add_option("checkpoint", args->path,
                   "learner.ckpt, a checkpoint folder, rank<k>.ckpt or an exported policy")
      ->required();
  info->add_flag("--json", args->json, "one JSON object");
  info->callback([args, run] { *run = [args] { return RunCheckpointInfo(*args); }; });
}

}  // namespace socnav::cli
