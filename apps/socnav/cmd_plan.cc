// `socnav plan <map> --from X,Y --to X,Y`: one A* plan on the inflated map, in world coordinates.
#include <chrono>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "envs/astar.h"
#include "envs/episode.h"
#include "envs/map_loaders.h"

namespace socnav::cli {
namespace {

struct PlanArgs {
  std::string map;
  std::string from, to;
  std::string connectivity;  // "" = the config's planner.connectivity
  bool json = false;
  ConfigArgs config;
};

// The cell of a start or goal point; UsageError naming the point and why it cannot be used.
int32_t CheckedCell(const PlanningMap& map, const char* option, double x, double y) {
  const OccupancyGrid& g = map.grid;
  std::ostringstream where;
  where << option << " (" << x << ", " << y << ")";
  int cx, cy;
  if (!g.WorldToCell(x, y, &cx, &cy)) {
    const double x0 = g.origin().x, y0 = g.origin().y, res = g.resolution();
    std::ostringstream msg;
    msg << where.str() << " is outside the map '" << g.name << "' (x in [" << x0 << ", "
        << x0 + g.width() * res << "), y in [" << y0 << ", " << y0 + g.height() * res << "))";
    throw UsageError(msg.str());
  }
  const Cell cell = g.at(cx, cy);
  if (cell != Cell::kFree) {
    throw UsageError(where.str() + " is in an " +
                     (cell == Cell::kOccupied ? "occupied" : "unknown") + " cell of the map '" +
                     g.name + "'");
  }
  const int32_t index = g.Index(cx, cy);
  if (!map.inflated_free[size_t(index)]) {
    std::ostringstream msg;
    msg << where.str() << " is free but within the inflation band (" << map.inflation_radius_m
        << " m from an obstacle) of the map '" << g.name << "'";
    throw UsageError(msg.str());
  }
  return index;
}

int RunPlan(const PlanArgs& args) {
  const SocnavConfig config = args.config.Load();
  double fx, fy, tx, ty;
  ParsePoint("--from", args.from, &fx, &fy);
  ParsePoint("--to", args.to, &tx, &ty);
  const PlanningMap map = BuildPlanningMap(LoadMap(args.map, ResolveMapsDir(config.maps.dir)),
                                           config.maps.inflation_radius_m);
  const int32_t start = CheckedCell(map, "--from", fx, fy);
  const int32_t goal = CheckedCell(map, "--to", tx, ty);

  const std::string conn =
      args.connectivity.empty() ? config.planner.connectivity : args.connectivity;
  AStarPlanner planner(ParseConnectivity(conn));
  GridPath path;
  // A trivial plan first sizes the buffers, so `ms` times a warm plan as the env would see it.
  planner.Plan(map.cost, start, start, &path);
  const auto t0 = std::chrono::steady_clock::now();
  planner.Plan(map.cost, start, goal, &path);
  const double ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  // The waypoints end exactly at the requested goal, not at its cell centre.
  const std::vector<Waypoint> waypoints =
      PathWaypoints(map.grid, path, config.planner.waypoint_spacing_m, Waypoint{tx, ty});
  const double length_m = path.length_cells * map.grid.resolution();

  if (args.json) {
    nlohmann::json j;
    j["found"] = path.found;
    j["length_m"] = length_m;
    j["cost"] = path.cost * map.grid.resolution();
    nlohmann::json w = nlohmann::json::array();
    for (const Waypoint& p : waypoints) w.push_back({p.x, p.y});
    j["waypoints"] = w;
    j["cells"] = path.cells.size();
    j["expansions"] = path.expansions;
    j["ms"] = ms;
    j["connectivity"] = conn;
    j["map"] = map.grid.name;
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  if (!path.found) {
    std::printf("no path from (%g, %g) to (%g, %g) on %s (%lld expansions, %.3f ms)\n", fx, fy, tx,
                ty, map.grid.name.c_str(), static_cast<long long>(path.expansions), ms);
    return 0;
  }
  std::printf(
      "path from (%g, %g) to (%g, %g) on %s: %.2f m, %zu cells, %zu waypoints, "
      "%lld expansions, %.3f ms (%s-connected)\n",
      fx, fy, tx, ty, map.grid.name.c_str(), length_m, path.cells.size(), waypoints.size(),
      static_cast<long long>(path.expansions), ms, conn.c_str());
  for (const Waypoint& p : waypoints) std::printf("  %.3f %.3f\n", p.x, p.y);
  return 0;
}

}  // namespace

void AddPlanCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<PlanArgs>();
  CLI::App* cmd = root.add_subcommand(
      "plan", "A* path and waypoints between two world points on the inflated map");
  cmd->add_option("map", args->map, "map: proc:<seed>[:<size_m>], a scene name, a .png or a .yaml")
      ->required();
  cmd->add_option("--from", args->from, "start X,Y in metres (world frame)")->required();
  cmd->add_option("--to", args->to, "goal X,Y in metres (world frame)")->required();
  cmd->add_option("--connectivity", args->connectivity,
                  "4 or 8 (default: the config's planner.connectivity, 8)")
      ->check(CLI::IsMember({"4", "8"}));
  cmd->add_flag("--json", args->json, "print one JSON object");
  AddConfigArgs(cmd, &args->config);
  cmd->callback([args, run] { *run = [args] { return RunPlan(*args); }; });
}

}  // namespace socnav::cli
