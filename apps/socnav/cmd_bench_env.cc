// `socnav bench env`: env steps per second of the full BatchEnv step (robot, ORCA crowd, both
// ego maps, vector observation, rewards, auto-reset) with random actions.
#include <chrono>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include "apps/socnav/commands.h"
#include "engine/policies.h"
#include "engine/replanner.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"

namespace socnav::cli {
namespace {

struct BenchEnvArgs {
  int envs = 64;
  int threads = 2;
  int peds = 5;
  int steps = 2000;
  std::string scenes = "auto";  // any scene argument (envs/scenes.h)
  std::string maps;             // the old --maps train|proc
  bool json = false;
  std::string planner = "none";  // global replanning (train mode) inside the timed loop
  int planner_threads = 1;
  std::string map_knowledge;  // "": the config's global.map_knowledge
  ConfigArgs config;
};

int RunBenchEnv(const BenchEnvArgs& args) {
  WorldConfig config = args.config.Load();
  config.env.threads = args.threads;
  config.crowd.peds_min = config.crowd.peds_max = args.peds;
  // The train split of --scenes (auto: the iGibson training maps when present, else generated).
  const std::string set = SceneArgument(args.scenes, args.maps);
  config.env.scenes = set;
  config.env.split = "train";
  if (!args.map_knowledge.empty()) config.global.map_knowledge = args.map_knowledge;
  GlobalPlannerConfig& global = config.global;
  global.planner = args.planner;
  global.mode = "train";
  global.threads = args.planner_threads;
  BatchEnv env(config, args.envs);
  Replanner replanner(global, env);
  env.Reset();
  replanner.Update(env);
  // Warm up (first resets, caches), then time.
  const int warmup = std::max(10, args.steps / 10);
  for (int t = 0; t < warmup; ++t) {
    ActTrivial(TrivialPolicy::kRandom, env, 1, t);
    env.Step();
    replanner.Update(env);
  }
  const ReplanCounters before = replanner.counters();
  const int64_t prefetched0 = env.layouts_prefetched(), built0 = env.layouts_built_at_reset();
  int64_t episodes = 0;
  const auto t0 = std::chrono::steady_clock::now();
  for (int t = 0; t < args.steps; ++t) {
    ActTrivial(TrivialPolicy::kRandom, env, 1, warmup + t);
    env.Step();
    replanner.Update(env);
    episodes += int64_t(env.finished().size());
  }
  const double s = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  const double sps = double(args.steps) * args.envs / s;
  nlohmann::json j = {
      {"bench", "env"},
      {"env_steps_per_s", sps},
      {"envs", args.envs},
      {"threads", args.threads},
      {"peds", args.peds},
      {"steps", args.steps},
      {"maps", set},
      {"map_knowledge", global.map_knowledge},
      {"seconds", s},
      {"us_per_env_step_per_thread", 1e6 * s * args.threads / (double(args.steps) * args.envs)},
      {"episodes_finished", episodes},
      // Unlimited scenes (gen:<kind>:*): new layouts built ahead of their resets, and at them.
      {"layouts_prefetched", env.layouts_prefetched() - prefetched0},
      {"layouts_built_at_reset", env.layouts_built_at_reset() - built0}};
  // Replanning over the timed loop (latencies: the recent ring).
  const ReplanCounters c = replanner.counters();
  j["planner"] = args.planner;
  if (args.planner != "none") {
    j["planner_threads"] = args.planner_threads;
    j["replan"] = {{"requests", c.requests - before.requests},
                   {"completed", c.completed - before.completed},
                   {"applied", c.applied - before.applied},
                   {"dropped", c.dropped - before.dropped},
                   {"stale", c.stale - before.stale},
                   {"refused", c.refused - before.refused},
                   {"fallbacks", c.fallbacks - before.fallbacks},
                   {"fallback_no_path", c.fallback_no_path - before.fallback_no_path},
                   {"fallback_too_long", c.fallback_too_long - before.fallback_too_long},
                   {"latency_p50_ms", c.latency_p50_ms},
                   {"latency_p95_ms", c.latency_p95_ms},
                   {"latency_p99_ms", c.latency_p99_ms},
                   {"plan_p50_ms", c.plan_p50_ms},
                   {"plan_cpu_s", (c.plan_total_ms - before.plan_total_ms) / 1000.0}};
  }
  if (args.json) {
    std::printf("%s\n", j.dump().c_str());
  } else {
    std::printf(
        "bench env: %.0f env steps/s (%d envs, %d threads, %d peds, %s maps, %s map knowledge, "
        "%d steps, %.2f s)\n",
        sps, args.envs, args.threads, args.peds, set.c_str(), global.map_knowledge.c_str(),
        args.steps, s);
    if (args.planner != "none")
      std::printf(
          "  replanning %s (%d threads): %lld requests, %lld applied, %lld dropped, "
          "%lld fallbacks, latency p50 %.3f ms, p99 %.3f ms\n",
          args.planner.c_str(), args.planner_threads, (long long)(c.requests - before.requests),
          (long long)(c.applied - before.applied), (long long)(c.dropped - before.dropped),
          (long long)(c.fallbacks - before.fallbacks), c.latency_p50_ms, c.latency_p99_ms);
  }
  return 0;
}

}  // namespace

void AddBenchEnvCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchEnvArgs>();
  CLI::App* cmd = bench->add_subcommand("env", "env steps per second of the batched environment");
  cmd->add_option("--envs", args->envs, "env slots")->check(CLI::Range(1, 65536));
  cmd->add_option("--threads", args->threads, "OpenMP threads")->check(CLI::Range(1, 1024));
  cmd->add_option("--peds", args->peds, "pedestrians per env")->check(CLI::Range(0, 62));
  cmd->add_option("--steps", args->steps, "timed batch steps")->check(CLI::Range(1, 100000000));
  AddScenesOption(cmd, &args->scenes, &args->maps, "train");
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option(
         "--planner", args->planner,
         "global replanning in train mode inside the timed loop: none (default), astar, ppp")
      ->check(CLI::IsMember({"none", "astar", "ppp"}));
  cmd->add_option("--planner-threads", args->planner_threads,
                  "replanner worker threads (default 1)")
      ->check(CLI::Range(1, 256));
  cmd->add_option("--map-knowledge", args->map_knowledge,
                  "full (the true map) or observed (a belief from the robot's rays); default: "
                  "the config's global.map_knowledge")
      ->check(CLI::IsMember({"full", "observed"}));
  AddConfigArgs(cmd, &args->config);
  cmd->callback([args, run] { *run = [args] { return RunBenchEnv(*args); }; });
}

}  // namespace socnav::cli
