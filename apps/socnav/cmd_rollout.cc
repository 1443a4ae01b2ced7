// `socnav rollout <map> --policy {random,straight} --episodes K --seed S [--json]`: runs episodes
// of the full environment with a trivial policy and prints the per-episode records.
#include <cstdio>
#include <nlohmann/json.hpp>

#include "apps/socnav/commands.h"
#include "engine/policies.h"
#include "engine/records.h"

namespace socnav::cli {
namespace {

struct RolloutArgs {
  std::string map;
  std::string policy = "straight";
  int episodes = 10;
  uint64_t seed = 0;
  int envs = 1;
  int peds = -1;
  std::string mode;
  bool json = false;
  ConfigArgs config;
};

int RunRollout(const RolloutArgs& args) {
  WorldConfig config = args.config.Load();
  config.env.seed = args.seed;
  if (args.peds >= 0) config.crowd.peds_min = config.crowd.peds_max = args.peds;
  if (!args.mode.empty()) config.crowd.mode = args.mode;
  const TrivialPolicy policy = ParseTrivialPolicy(args.policy);
  BatchEnv env(config, args.envs, {args.map});
  env.Reset();
  std::vector<EpisodeRecord> records;
  for (int64_t step = 0; int(records.size()) < args.episodes; ++step) {
    ActTrivial(policy, env, args.seed, step);
    env.Step();
    for (const EpisodeRecord& r : env.finished())
      if (int(records.size()) < args.episodes) records.push_back(r);
  }
  if (args.json) {
    nlohmann::json out = nlohmann::json::array();
    for (const auto& r : records) out.push_back(RecordToJson(r));
    std::printf("%s\n", out.dump().c_str());
    return 0;
  }
  std::printf("%s\n", RecordCsvHeader().c_str());
  for (const auto& r : records) std::printf("%s\n", RecordCsvRow(r).c_str());
  return 0;
}

}  // namespace

void AddRolloutCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<RolloutArgs>();
  CLI::App* cmd =
      root.add_subcommand("rollout", "run episodes with a trivial policy, print records");
  cmd->add_option("map", args->map,
                  "map: proc:<seed>[:<size_m>], a scene name, a .png or a map.yaml")
      ->required();
  cmd->add_option("--policy", args->policy, "random or straight")
      ->check(CLI::IsMember({"random", "straight"}));
  cmd->add_option("--episodes", args->episodes, "episodes to run")->check(CLI::Range(1, 1000000));
  cmd->add_option("--seed", args->seed, "episode seed");
  cmd->add_option("--envs", args->envs, "env slots run in parallel")->check(CLI::Range(1, 4096));
  cmd->add_option("--peds", args->peds, "pedestrians per episode (default: crowd.peds_min..max)")
      ->check(CLI::Range(0, 62));
  cmd->add_option("--mode", args->mode, "coop, uncoop or mixed (default: crowd.mode)")
      ->check(CLI::IsMember({"coop", "uncoop", "mixed"}));
  cmd->add_flag("--json", args->json, "print a JSON array of records (default: CSV)");
  AddConfigArgs(cmd, &args->config);
  cmd->callback([args, run] { *run = [args] { return RunRollout(*args); }; });
}

}  // namespace socnav::cli
