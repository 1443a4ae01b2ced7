// `socnav bench ...`: timing of the engine's kernels, one JSON object per measurement with --json.
//
// `bench` is a parent command; each measurement is a subcommand added by its own function
// (AddBenchPlanCommand below). Another measurement (`bench env`, `bench dwa`, `bench learner`)
// gets a `void AddBench<Name>Command(CLI::App* bench, Runner* run)` declared in commands.h,
// defined in its own file, and one call in AddBenchCommands.
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "envs/astar.h"
#include "envs/episode.h"
#include "envs/map_loaders.h"

namespace socnav::cli {
namespace {

// The paper's test scenes (shared/maps/README.md).
const char* const kTestScenes[] = {"Beechwood_1", "Benevolence_2", "Ihlen_1",
                                   "Wainscott_1", "Merom_1",       "Pomaria_2"};

struct BenchPlanArgs {
  bool json = false;
  int plans = 1000;
  std::string maps = "test";
  uint64_t seed = 1;
  std::string connectivity;  // "" = the config's planner.connectivity
  ConfigArgs config;
};

struct PlanQuery {
  int map;
  int32_t start, goal;
};

// Nearest-rank percentile of sorted values.
double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const size_t rank = size_t(std::ceil(q * double(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<size_t>(rank, 1)) - 1];
}

int RunBenchPlan(const BenchPlanArgs& args) {
  if (args.plans < 1) throw UsageError("--plans: must be at least 1");
  const SocnavConfig config = args.config.Load();
  const std::filesystem::path dir = ResolveMapsDir(config.maps.dir);

  // The iGibson test scenes when all are there, else generated plans (said in the output).
  std::vector<std::string> specs;
  std::string source = args.maps, note;
  if (args.maps == "test") {
    bool all = true;
    for (const char* s : kTestScenes)
      all = all && std::filesystem::exists(dir / (std::string(s) + ".png"));
    if (all) {
      specs.assign(std::begin(kTestScenes), std::end(kTestScenes));
      source = "igibson";
    } else {
      note = "iGibson test maps not found in " + dir.string() + "; timed on generated plans";
      source = "proc";
    }
  }
  if (specs.empty())
    for (int i = 1; i <= 6; ++i) specs.push_back("proc:" + std::to_string(i));

  std::vector<PlanningMap> maps;
  for (const std::string& s : specs)
    maps.push_back(BuildPlanningMap(LoadMap(s, dir), config.maps.inflation_radius_m));

  // Start/goal pairs from the episode sampler (5-15 m geodesic by default), round robin over maps.
  const std::string conn =
      args.connectivity.empty() ? config.planner.connectivity : args.connectivity;
  AStarPlanner planner(ParseConnectivity(conn));
  std::vector<PlanQuery> queries;
  double path_m = 0;
  for (int i = 0; i < args.plans; ++i) {
    const int m = i % int(maps.size());
    const EpisodeSpec e = SampleEpisode(maps[size_t(m)], config.episode, config.planner, args.seed,
                                        uint64_t(i), &planner);
    queries.push_back({m, e.start_cell, e.goal_cell});
    path_m += e.path_length_m;
  }

  // Warm the buffers on every map, then time only the Plan calls.
  GridPath path;
  for (const PlanQuery& q : queries) planner.Plan(maps[size_t(q.map)].cost, q.start, q.goal, &path);
  std::vector<double> ms(queries.size());
  int64_t expansions = 0;
  int found = 0;
  for (size_t i = 0; i < queries.size(); ++i) {
    const PlanQuery& q = queries[i];
    const auto t0 = std::chrono::steady_clock::now();
    planner.Plan(maps[size_t(q.map)].cost, q.start, q.goal, &path);
    const auto t1 = std::chrono::steady_clock::now();
    ms[i] = std::chrono::duration<double, std::milli>(t1 - t0).count();
    expansions += path.expansions;
    found += path.found;
  }
  double total_ms = 0;
  for (double t : ms) total_ms += t;
  std::vector<double> sorted = ms;
  std::sort(sorted.begin(), sorted.end());
  const double n = double(queries.size());

  if (args.json) {
    nlohmann::json j;
    j["bench"] = "plan";
    j["plans"] = queries.size();
    j["found"] = found;
    j["median_ms"] = Percentile(sorted, 0.5);
    j["p95_ms"] = Percentile(sorted, 0.95);
    j["mean_ms"] = total_ms / n;
    j["max_ms"] = sorted.back();
    j["expansions_per_plan"] = double(expansions) / n;
    j["mean_path_m"] = path_m / n;
    j["connectivity"] = conn;
    j["source"] = source;
    j["maps"] = specs;
    j["threads"] = 1;
    if (!note.empty()) j["note"] = note;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  if (!note.empty()) std::printf("note: %s\n", note.c_str());
  std::printf("A* (%s-connected, one thread) on %zu %s maps, %zu plans of %g-%g m (mean %.2f m)\n",
              conn.c_str(), maps.size(), source.c_str(), queries.size(), config.episode.min_path_m,
              config.episode.max_path_m, path_m / n);
  std::printf("  median %.4f ms, p95 %.4f ms, mean %.4f ms, max %.4f ms per plan\n",
              Percentile(sorted, 0.5), Percentile(sorted, 0.95), total_ms / n, sorted.back());
  std::printf("  %.0f expansions per plan, %d of %zu found\n", double(expansions) / n, found,
              queries.size());
  return 0;
}

void AddBenchPlanCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchPlanArgs>();
  CLI::App* cmd = bench->add_subcommand(
      "plan", "A* timing for 5-15 m episode paths on the iGibson test maps (or generated plans)");
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option("--plans", args->plans, "number of timed plans (default 1000)");
  cmd->add_option("--maps", args->maps,
                  "test: the iGibson test scenes (generated plans when "
                  "absent); proc: generated plans")
      ->check(CLI::IsMember({"test", "proc"}));
  cmd->add_option("--seed", args->seed, "seed of the sampled start/goal pairs (default 1)");
  cmd->add_option("--connectivity", args->connectivity, "4 or 8 (default: planner.connectivity)")
      ->check(CLI::IsMember({"4", "8"}));
  AddConfigArgs(cmd, &args->config);
  cmd->callback([args, run] { *run = [args] { return RunBenchPlan(*args); }; });
}

}  // namespace

void AddBenchCommands(CLI::App& root, Runner* run) {
  CLI::App* bench = root.add_subcommand("bench", "benchmarks: one JSON object per measurement");
  bench->require_subcommand(1);
  AddBenchPlanCommand(bench, run);
  AddBenchEnvCommand(bench, run);
}

}  // namespace socnav::cli
