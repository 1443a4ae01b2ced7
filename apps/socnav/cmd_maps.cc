// `socnav maps info|render`: what a map holds, and a picture of it (optionally with an episode).
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "engine/render.h"
#include "envs/astar.h"
#include "envs/episode.h"
#include "envs/grid_ops.h"
#include "envs/map_loaders.h"

namespace socnav::cli {
namespace {

struct MapArgs {
  std::string map;
  ConfigArgs config;
};

OccupancyGrid LoadMapArg(const MapArgs& args, const SocnavConfig& config) {
  return LoadMap(args.map, ResolveMapsDir(config.maps.dir));
}

int RunInfo(const MapArgs& args, bool json) {
  const SocnavConfig config = args.config.Load();
  const OccupancyGrid grid = LoadMapArg(args, config);
  const double radius = config.maps.inflation_radius_m;
  const std::vector<uint8_t> inflated = InflatedFreeMask(grid, radius);
  int free_inflated = 0;
  for (uint8_t v : inflated) free_inflated += v;
  const Components comps = ConnectedComponents(grid.width(), grid.height(), inflated);
  const MapOrigin& o = grid.origin();
  if (json) {
    nlohmann::json j;
    j["name"] = grid.name;
    j["width"] = grid.width();
    j["height"] = grid.height();
    j["resolution"] = grid.resolution();
    j["origin"] = {o.x, o.y, o.yaw};
    j["free"] = grid.Count(Cell::kFree);
    j["occupied"] = grid.Count(Cell::kOccupied);
    j["unknown"] = grid.Count(Cell::kUnknown);
    j["inflation_radius_m"] = radius;
    j["free_inflated"] = free_inflated;
    j["components"] = comps.count();
    j["largest_component"] = comps.largest_size();
    std::printf("%s\n", j.dump().c_str());
    return 0;
  }
  const double res = grid.resolution();
  std::printf("map                %s\n", grid.name.c_str());
  std::printf("size               %d x %d cells (%.1f x %.1f m)\n", grid.width(), grid.height(),
              grid.width() * res, grid.height() * res);
  std::printf("resolution         %g m\n", res);
  std::printf("origin             x %g, y %g, yaw %g\n", o.x, o.y, o.yaw);
  std::printf("free               %d\n", grid.Count(Cell::kFree));
  std::printf("occupied           %d\n", grid.Count(Cell::kOccupied));
  std::printf("unknown            %d\n", grid.Count(Cell::kUnknown));
  std::printf("free inflated      %d (inflation %g m)\n", free_inflated, radius);
  std::printf("components         %d (4-connected, of the inflated free space)\n", comps.count());
  std::printf("largest component  %d\n", comps.largest_size());
  return 0;
}

struct RenderArgs {
  MapArgs map;
  std::string out;
  bool episode = false;
  uint64_t episode_seed = 0;
  int scale = 0;
  // Later: `--planner ppp --step T` (replanning around pedestrians at step T) adds its options
  // here and draws in RunRender's marked section.
};

int RunRender(const RenderArgs& args) {
  const SocnavConfig config = args.map.config.Load();
  const PlanningMap planning =
      BuildPlanningMap(LoadMapArg(args.map, config), config.maps.inflation_radius_m);
  const OccupancyGrid& grid = planning.grid;
  Canvas canvas(grid, args.scale);
  canvas.DrawMap(grid, &planning.inflated_free);

  std::string summary;
  if (args.episode) {
    AStarPlanner planner(ParseConnectivity(config.planner.connectivity));
    const EpisodeSpec ep =
        SampleEpisode(planning, config.episode, config.planner, args.episode_seed, 0, &planner);
    GridPath path;
    planner.Plan(planning.cost, ep.start_cell, ep.goal_cell, &path);
    std::vector<WorldPoint> line;
    for (int32_t c : path.cells)
      line.push_back({grid.CellCenterX(c % grid.width()), grid.CellCenterY(c / grid.width())});
    canvas.Polyline(line, colors::kPath, 2.0);
    for (const Waypoint& w : ep.waypoints) canvas.Disc(w.x, w.y, 0.06, colors::kWaypoint);

    // (the `--planner ppp --step T` option will draw its pedestrians, costmap and replanned
    // path here, over the episode's A* path)

    canvas.Disc(ep.goal_x, ep.goal_y, 0.15, colors::kGoal);
    canvas.Marker(ep.goal_x, ep.goal_y, MarkerShape::kCross, 3.0 * canvas.px_per_cell(),
                  colors::kGoal);
    canvas.Disc(ep.start_x, ep.start_y, 0.15, colors::kStart);
    canvas.Arrow(ep.start_x, ep.start_y, ep.start_yaw, 0.6, colors::kStart, 2.0);
    char buf[256];
    std::snprintf(buf, sizeof buf,
                  "; episode %llu: start (%.2f, %.2f, yaw %.2f), goal (%.2f, %.2f), path %.2f m, "
                  "%zu waypoints",
                  static_cast<unsigned long long>(args.episode_seed), ep.start_x, ep.start_y,
                  ep.start_yaw, ep.goal_x, ep.goal_y, ep.path_length_m, ep.waypoints.size());
    summary = buf;
  }
  canvas.Save(args.out);
  std::printf("wrote %s (%d x %d px, %d px per cell)%s\n", args.out.c_str(), canvas.image().width,
              canvas.image().height, canvas.px_per_cell(), summary.c_str());
  return 0;
}

}  // namespace

void AddMapsCommands(CLI::App& root, Runner* run) {
  CLI::App* maps = root.add_subcommand("maps", "inspect and render maps");
  maps->require_subcommand(1);
  const char* map_help =
      "an iGibson scene name (looked up in $SOCNAV_MAPS or maps.dir), a .png, a ROS map .yaml, "
      "or proc:<seed>[:<size_m>]";

  {
    CLI::App* info = maps->add_subcommand("info", "size, origin, cell counts, inflated free space");
    auto args = std::make_shared<MapArgs>();
    auto json = std::make_shared<bool>(false);
    info->add_option("map", args->map, map_help)->required();
    info->add_flag("--json", *json, "print one JSON object");
    AddConfigArgs(info, &args->config);
    info->callback([run, args, json] { *run = [args, json] { return RunInfo(*args, *json); }; });
  }
  {
    CLI::App* render = maps->add_subcommand("render", "draw the map, optionally with an episode");
    auto args = std::make_shared<RenderArgs>();
    render->add_option("map", args->map.map, map_help)->required();
    render->add_option("--out", args->out, "output PNG")->required();
    CLI::Option* episode = render->add_option(
        "--episode", args->episode_seed,
        "also draw the episode sampled with this seed (start, heading, goal, A* path, waypoints)");
    render->add_option("--scale", args->scale, "pixels per cell (default 4, fewer on big maps)")
        ->check(CLI::Range(1, 16));
    AddConfigArgs(render, &args->map.config);
    render->callback([run, args, episode] {
      args->episode = episode->count() > 0;
      *run = [args] { return RunRender(*args); };
    });
  }
}

}  // namespace socnav::cli
