// `socnav bench ...`: timing of the engine's kernels, one JSON object per measurement with --json.
//
// `bench` is a parent command; each measurement is a subcommand added by its own function
// (AddBenchPlanCommand below). Another measurement (`bench env`, `bench dwa`, `bench learner`,
// `bench train`) gets a `void AddBench<Name>Command(CLI::App* bench, Runner* run)` declared in
// commands.h, defined in its own file, and one call in AddBenchCommands.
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
#include "core/rng.h"
#include "engine/replanner.h"
#include "envs/astar.h"
#include "envs/episode.h"
#include "envs/global_planner.h"
#include "envs/map_loaders.h"
#include "envs/scenes.h"

namespace socnav::cli {
namespace {

struct BenchPlanArgs {
  bool json = false;
  int plans = 1000;
  std::string scenes = "auto";  // any scene argument; its test split
  std::string maps;             // the old --maps test|proc
  uint64_t seed = 1;
  std::string connectivity;      // "" = the config's planner.connectivity
  std::string planner = "none";  // none: plain A* on the static map; astar | ppp: a full replan
  int peds = 5;                  // astar | ppp: visible pedestrians near the path
  ConfigArgs config;
};

struct PlanQuery {
  int map;
  int32_t start, goal;
};

// Random stream purpose for the benchmark's pedestrians.
constexpr uint64_t kBenchPedStream = 0xbe9c;

// A replan request for an episode: the robot at the start, `peds` pedestrians near the first
// `range_m` of the path (what the sensor could see), each within 0.5 m of the path, walking at
// 0.5 m/s in a random direction, none within 0.6 m of the goal (its cell would be blocked).
GlobalPlanRequest BenchRequest(const PlanningMap& map, const EpisodeSpec& e, int peds,
                               double range_m, int remaining_steps, uint64_t seed, uint64_t i) {
  GlobalPlanRequest req;
  req.map = &map;
  req.robot_x = e.start_x;
  req.robot_y = e.start_y;
  req.robot_yaw = e.start_yaw;
  req.goal = {e.goal_x, e.goal_y};
  req.remaining_steps = remaining_steps;
  Rng rng(seed, i, kBenchPedStream);
  // Waypoints within range_m of arc length from the start (the goal excluded when possible).
  const int n = int(e.waypoints.size());
  const int last = std::max(1, std::min(n - 1, int(range_m / 0.5)));
  for (int j = 0; j < peds; ++j) {
    for (int tries = 0; tries < 20; ++tries) {
      const int k = int(rng.Below(uint64_t(last)));
      const Waypoint a = k == 0 ? Waypoint{e.start_x, e.start_y} : e.waypoints[size_t(k - 1)];
      const Waypoint b = e.waypoints[size_t(k)];
      const double len = std::max(1e-9, std::hypot(b.x - a.x, b.y - a.y));
      const double t = rng.Uniform(), off = rng.Uniform(-0.5, 0.5);
      const double x = a.x + t * (b.x - a.x) - off * (b.y - a.y) / len;
      const double y = a.y + t * (b.y - a.y) + off * (b.x - a.x) / len;
      if (std::hypot(x - e.goal_x, y - e.goal_y) < 0.6 && tries + 1 < 20) continue;
      const double heading = rng.Uniform(-M_PI, M_PI);
      req.AddPed(float(x), float(y), float(0.5 * std::cos(heading)),
                 float(0.5 * std::sin(heading)));
      break;
    }
  }
  return req;
}

// Nearest-rank percentile of sorted values.
double Percentile(const std::vector<double>& sorted, double q) {
  if (sorted.empty()) return 0;
  const size_t rank = size_t(std::ceil(q * double(sorted.size())));
  return sorted[std::min(sorted.size(), std::max<size_t>(rank, 1)) - 1];
}

// Per-plan times summarised: sorted for percentiles, with the mean and the maximum.
struct Timings {
  std::vector<double> sorted;
  double mean = 0, max = 0;
  explicit Timings(std::vector<double> ms) : sorted(std::move(ms)) {
    std::sort(sorted.begin(), sorted.end());
    for (double t : sorted) mean += t;
    if (!sorted.empty()) {
      mean /= double(sorted.size());
      max = sorted.back();
    }
  }
  double p(double q) const { return Percentile(sorted, q); }
  void ToJson(nlohmann::json& j) const {
    j["median_ms"] = p(0.5);
    j["p95_ms"] = p(0.95);
    j["mean_ms"] = mean;
    j["max_ms"] = max;
  }
  void Print() const {
    std::printf("  median %.4f ms, p95 %.4f ms, mean %.4f ms, max %.4f ms per plan\n", p(0.5),
                p(0.95), mean, max);
  }
};

// The JSON keys both plan benchmarks end with: where the maps came from and how they ran.
void SourceToJson(nlohmann::json& j, const std::string& conn, const std::string& source,
                  const std::vector<std::string>& specs, const std::string& note) {
  j["connectivity"] = conn;
  j["source"] = source;
  j["maps"] = specs;
  j["threads"] = 1;
  if (!note.empty()) j["note"] = note;
}

// What `bench plan --config` reads: the world, the global planner's section among it.
using BenchPlanConfig = WorldConfig;

// A full replan (costmap, A*, waypoints, restore) with the GlobalPlanner, one thread.
int RunBenchReplan(const BenchPlanArgs& args, const BenchPlanConfig& config,
                   const std::vector<PlanningMap>& maps, const std::vector<std::string>& specs,
                   const std::string& source, const std::string& note, const std::string& conn) {
  if (args.peds < 0 || args.peds > kMaxPlanPeds)
    throw UsageError("--peds: must be in 0.." + std::to_string(kMaxPlanPeds));
  SocnavConfig world = config;
  world.planner.connectivity = conn;
  GlobalPlanner planner(ParseGlobalPlannerKind(args.planner), config.global, world);
  AStarPlanner sampler(ParseConnectivity(conn));
  std::vector<GlobalPlanRequest> requests;
  double geodesic_m = 0;
  for (int i = 0; i < args.plans; ++i) {
    const int m = i % int(maps.size());
    const EpisodeSpec e = SampleEpisode(maps[size_t(m)], config.episode, config.planner, args.seed,
                                        uint64_t(i), &sampler);
    requests.push_back(BenchRequest(maps[size_t(m)], e, args.peds, config.sensor.range_m,
                                    config.episode.max_steps, args.seed, uint64_t(i)));
    geodesic_m += e.path_length_m;
  }

  // Warm every map's buffers, then time each Plan call.
  GlobalPlanResult result;
  result.waypoints.reserve(BatchEnv::kMaxWaypoints);
  for (const GlobalPlanRequest& r : requests) planner.Plan(r, &result);
  std::vector<double> ms(requests.size());
  int64_t expansions = 0;
  int found = 0, no_path = 0, too_long = 0, start_blocked = 0;
  double path_m = 0;
  for (size_t i = 0; i < requests.size(); ++i) {
    const auto t0 = std::chrono::steady_clock::now();
    planner.Plan(requests[i], &result);
    const auto t1 = std::chrono::steady_clock::now();
    ms[i] = std::chrono::duration<double, std::milli>(t1 - t0).count();
    expansions += result.expansions;
    found += result.found;
    path_m += result.path_length_m;
    no_path += result.fallback == PlanFallback::kNoPath;
    too_long += result.fallback == PlanFallback::kTooLong;
    start_blocked += result.fallback == PlanFallback::kStartBlocked;
  }
  const Timings t(ms);
  const double n = double(requests.size());

  if (args.json) {
    nlohmann::json j;
    j["bench"] = "plan";
    j["planner"] = args.planner;
    j["peds"] = args.peds;
    j["plans"] = requests.size();
    j["found"] = found;
    j["fallback_no_path"] = no_path;
    j["fallback_too_long"] = too_long;
    j["fallback_start_blocked"] = start_blocked;
    t.ToJson(j);
    j["p99_ms"] = t.p(0.99);
    j["expansions_per_plan"] = double(expansions) / n;
    j["mean_geodesic_m"] = geodesic_m / n;
    j["mean_path_m"] = found ? path_m / found : 0.0;  // of the plans found
    SourceToJson(j, conn, source, specs, note);
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  if (!note.empty()) std::printf("note: %s\n", note.c_str());
  std::printf(
      "%s replan (costmap + A* + waypoints, %s-connected, one thread) on %zu %s maps, "
      "%zu plans of %g-%g m (mean %.2f m), %d pedestrians near the path\n",
      args.planner.c_str(), conn.c_str(), maps.size(), source.c_str(), requests.size(),
      config.episode.min_path_m, config.episode.max_path_m, geodesic_m / n, args.peds);
  t.Print();
  std::printf(
      "  %.0f expansions per plan, %d of %zu found (no path %d, too long %d, start "
      "blocked %d)\n",
      double(expansions) / n, found, requests.size(), no_path, too_long, start_blocked);
  return 0;
}

int RunBenchPlan(const BenchPlanArgs& args) {
  if (args.plans < 1) throw UsageError("--plans: must be at least 1");
  const BenchPlanConfig config = args.config.LoadAs<BenchPlanConfig>();
  const std::filesystem::path dir = ResolveMapsDir(config.maps.dir);

  // The test split of --scenes (auto: the iGibson test scenes when all are there, else
  // generated plans; the output says which).
  std::string note, source = SceneArgument(args.scenes, args.maps);
  if (source == "auto") {
    source = ResolveAutoSceneSet("test", dir);
    if (source == "proc")
      note = "iGibson test maps not found in " + dir.string() + "; timed on generated plans";
  }
  const std::vector<std::string> specs = ResolveScenes(source, "test", dir);
  std::vector<PlanningMap> maps;
  for (const std::string& s : specs)
    maps.push_back(BuildPlanningMap(LoadMap(s, dir), config.maps.inflation_radius_m));

  // Start/goal pairs from the episode sampler (5-15 m geodesic by default), round robin over maps.
  const std::string conn =
      args.connectivity.empty() ? config.planner.connectivity : args.connectivity;
  if (args.planner != "none") return RunBenchReplan(args, config, maps, specs, source, note, conn);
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
  const Timings t(ms);
  const double n = double(queries.size());

  if (args.json) {
    nlohmann::json j;
    j["bench"] = "plan";
    j["plans"] = queries.size();
    j["found"] = found;
    t.ToJson(j);
    j["expansions_per_plan"] = double(expansions) / n;
    j["mean_path_m"] = path_m / n;
    SourceToJson(j, conn, source, specs, note);
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  if (!note.empty()) std::printf("note: %s\n", note.c_str());
  std::printf("A* (%s-connected, one thread) on %zu %s maps, %zu plans of %g-%g m (mean %.2f m)\n",
              conn.c_str(), maps.size(), source.c_str(), queries.size(), config.episode.min_path_m,
              config.episode.max_path_m, path_m / n);
  t.Print();
  std::printf("  %.0f expansions per plan, %d of %zu found\n", double(expansions) / n, found,
              queries.size());
  return 0;
}

void AddBenchPlanCommand(CLI::App* bench, Runner* run) {
  auto args = std::make_shared<BenchPlanArgs>();
  CLI::App* cmd = bench->add_subcommand(
      "plan",
      "A* (or a full PPP / A* replan) timing for 5-15 m episode paths on the iGibson test "
      "maps (or generated plans)");
  cmd->add_flag("--json", args->json, "print one JSON object");
  cmd->add_option("--plans", args->plans, "number of timed plans (default 1000)");
  AddScenesOption(cmd, &args->scenes, &args->maps, "test");
  cmd->add_option("--seed", args->seed, "seed of the sampled start/goal pairs (default 1)");
  cmd->add_option("--connectivity", args->connectivity, "4 or 8 (default: planner.connectivity)")
      ->check(CLI::IsMember({"4", "8"}));
  cmd->add_option("--planner", args->planner,
                  "none: plain A* on the static map (default); astar | ppp: a full replan with "
                  "--peds visible pedestrians near the path")
      ->check(CLI::IsMember({"none", "astar", "ppp"}));
  cmd->add_option("--peds", args->peds, "pedestrians for --planner astar|ppp (default 5)");
  AddConfigArgs(cmd, &args->config);
  cmd->callback([args, run] { *run = [args] { return RunBenchPlan(*args); }; });
}

}  // namespace

void AddBenchCommands(CLI::App& root, Runner* run) {
  CLI::App* bench = root.add_subcommand("bench", "benchmarks: one JSON object per measurement");
  bench->require_subcommand(1);
  AddBenchPlanCommand(bench, run);
  AddBenchEnvCommand(bench, run);
  AddBenchDwaCommand(bench, run);
  AddBenchLearnerCommand(bench, run);
  AddBenchTrainCommand(bench, run);
  AddBenchRenderCommand(bench, run);
}

}  // namespace socnav::cli
