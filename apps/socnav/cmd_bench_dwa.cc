// `socnav bench dwa`: DWA decisions per second on realistic observations. A BatchEnv on the
// generated plans (or the iGibson training maps) with a crowd is stepped with DWA's own
// actions; only the DWA decisions (DwaPlanner::Act: targets, obstacle distances, 777 arcs) are
// timed, never the env step.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/socnav/commands.h"
#include "engine/dwa.h"
#include "envs/map_loaders.h"

namespace socnav::cli {
namespace {

struct BenchDwaArgs {
  int envs = 64;
  int threads = 1;
  int peds = 5;
  int steps = 500;
  std::string scenes = "proc";  // any scene argument (envs/scenes.h)
  std::string maps;             // the old --maps train|proc
  bool json = false;
  ConfigArgs config;
};

// What `bench dwa --config` reads: the world and the `dwa:` section.
struct BenchDwaConfig : WorldConfig {
  DwaConfig dwa;
  template <class V>
  void Visit(V& v) {
    WorldConfig::Visit(v);
    v.Field("dwa", dwa);
  }
};

int RunBenchDwa(const BenchDwaArgs& args) {
  BenchDwaConfig config = args.config.LoadAs<BenchDwaConfig>();
  config.env.threads = args.threads;
  config.crowd.peds_min = config.crowd.peds_max = args.peds;
  const std::string set = SceneArgument(args.scenes, args.maps);
  config.env.scenes = set;
  config.env.split = "train";
  BatchEnv env(config, args.envs);
  DwaPlanner dwa(config.dwa, config.robot, config.sensor);
  env.Reset();
  // Warm up (first resets, scratch buffers), then time the decisions only.
  const int warmup = std::max(10, args.steps / 10);
  for (int t = 0; t < warmup; ++t) {
    dwa.Act(env, args.threads);
    env.Step();
  }
  double seconds = 0;
  int64_t episodes = 0, successes = 0;
  for (int t = 0; t < args.steps; ++t) {
    const auto t0 = std::chrono::steady_clock::now();
    dwa.Act(env, args.threads);
    seconds += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
    env.Step();
    for (const EpisodeRecord& r : env.finished()) {
      ++episodes;
      successes += r.success;
    }
  }
  const double decisions = double(args.steps) * args.envs;
  const double per_s = decisions / seconds;
  nlohmann::json j = {{"bench", "dwa"},
                      {"decisions_per_s", per_s},
                      {"decisions_per_s_per_core", per_s / args.threads},
                      {"us_per_decision_per_thread", 1e6 * seconds * args.threads / decisions},
                      {"envs", args.envs},
                      {"threads", args.threads},
                      {"peds", args.peds},
                      {"steps", args.steps},
                      {"samples", dwa.num_samples()},
                      {"arc_cells", dwa.num_arc_cells()},
                      {"maps", set},
                      {"seconds", seconds},
                      {"episodes_finished", episodes},
                      {"episodes_succeeded", successes}};
  if (args.json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "bench dwa: %.0f decisions/s (%.0f per core; %d envs, %d threads, %d peds, %s maps, "
        "%d steps, %.2f s in DWA)\n",
        per_s, per_s / args.threads, args.envs, args.threads, args.peds, set.c_str(), args.steps,
        seconds);
  }
  return 0;
}

}  // namespace

void AddBenchDwaCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchDwaArgs>();
  CLI::App* cmd =
      bench->add_subcommand("dwa", "DWA decisions per second on realistic observations");
  cmd->add_option("--envs", args->envs, "env slots (default 64)")->check(CLI::Range(1, 65536));
  cmd->add_option("--threads", args->threads, "OpenMP threads (default 1)")
      ->check(CLI::Range(1, 1024));
  cmd->add_option("--peds", args->peds, "pedestrians per env (default 5)")
      ->check(CLI::Range(0, 62));
  cmd->add_option("--steps", args->steps, "timed batch steps (default 500)")
      ->check(CLI::Range(1, 100000000));
  AddScenesOption(cmd, &args->scenes, &args->maps, "train");
  cmd->add_flag("--json", args->json, "print one JSON object");
  AddConfigArgs(cmd, &args->config);
  cmd->callback([args, run] { *run = [args] { return RunBenchDwa(*args); }; });
}

}  // namespace socnav::cli
