// `socnav maps info|render`: what a map holds, and a picture of it (optionally with an episode,
// or the global planner's view at one step of it).
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <memory>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "engine/policies.h"
#include "engine/render.h"
#include "engine/replanner.h"
#include "envs/astar.h"
#include "envs/batch_env.h"
#include "envs/episode.h"
#include "envs/global_planner.h"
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
  // `--planner P --step T`: the episode run T steps, then replanned around its pedestrians.
  std::string planner;
  bool has_step = false;
  int step = 0;
  int peds = 5;
  std::string mode = "coop";
  bool replan = false;  // also replan (eval mode) during the T steps
  // > 0: a square this many metres wide around the robot; 0: the whole map; < 0: framed on the
  // robot, the goal, both paths and the visible pedestrians.
  double crop_m = -1;
};

// The world sections, `global:` among them, so `global.ppp.*` overrides reach the picture.
using RenderConfig = WorldConfig;

double PolylineLength(const std::vector<WorldPoint>& line) {
  double length = 0;
  for (size_t i = 1; i < line.size(); ++i)
    length += std::hypot(line[i].x - line[i - 1].x, line[i].y - line[i - 1].y);
  return length;
}

// The robot's position followed by the waypoints: the path it would drive.
std::vector<WorldPoint> PathFrom(const RobotState& robot, const Waypoint* waypoints, int count) {
  std::vector<WorldPoint> line = {{robot.x, robot.y}};
  for (int i = 0; i < count; ++i) line.push_back({waypoints[i].x, waypoints[i].y});
  return line;
}

// The close-up of the planner picture (see RenderArgs::crop_m), kept inside the map.
CellWindow PictureWindow(double crop_m, const OccupancyGrid& grid, const RobotState& robot,
                         Waypoint goal, const std::vector<WorldPoint>& old_path,
                         const std::vector<WorldPoint>& new_path, const GlobalPlanRequest& req) {
  double x0 = robot.x, x1 = robot.x, y0 = robot.y, y1 = robot.y;
  auto add = [&](double x, double y) {
    x0 = std::min(x0, x);
    x1 = std::max(x1, x);
    y0 = std::min(y0, y);
    y1 = std::max(y1, y);
  };
  double margin_m = crop_m / 2;
  if (crop_m < 0) {
    add(goal.x, goal.y);
    for (const WorldPoint& p : old_path) add(p.x, p.y);
    for (const WorldPoint& p : new_path) add(p.x, p.y);
    for (int i = 0; i < req.num_peds; ++i) add(req.peds[size_t(i)].x, req.peds[size_t(i)].y);
    margin_m = 1.5;
  }
  const double res = grid.resolution();
  auto cells = [&](double a, double b) {
    return std::max(1, int(std::ceil((b - a + 2 * margin_m) / res)));
  };
  CellWindow w;
  w.width = std::min(grid.width(), cells(x0, x1));
  w.height = std::min(grid.height(), cells(y0, y1));
  // At least 6 m a side where the map allows, so a close encounter keeps its surroundings.
  const int min_cells = int(std::ceil(6.0 / res));
  if (crop_m < 0) {
    w.width = std::min(grid.width(), std::max(w.width, min_cells));
    w.height = std::min(grid.height(), std::max(w.height, min_cells));
  }
  const int cx = int(std::floor(((x0 + x1) / 2 - grid.origin().x) / res));
  const int cy = int(std::floor(((y0 + y1) / 2 - grid.origin().y) / res));
  w.x0 = std::clamp(cx - w.width / 2, 0, grid.width() - w.width);
  w.y0 = std::clamp(cy - w.height / 2, 0, grid.height() - w.height);
  return w;
}

std::string EndReason(const EpisodeRecord& r, int max_steps) {
  if (r.success) return "the robot reached the goal";
  if (r.ped_collision) return "a pedestrian collision";
  if (r.broken) return "a broken (NaN) state";
  return "the time limit (episode.max_steps = " + std::to_string(max_steps) + ")";
}

// Figure 4 of the paper: the episode keyed like `--episode SEED` alone (seed SEED, index 0, so
// start and goal are those of the plain picture) is run T steps with the "straight" policy on
// its own waypoints (replanning only with --replan, in eval mode so the result is timing-free);
// at step T the planner's costmap is built from the visible pedestrians, as the replanner would,
// and a plan is made whether or not the trigger fires.
int RunRenderPlanner(const RenderArgs& args) {
  RenderConfig config =
      LoadConfig<RenderConfig>(args.map.config.config_path, args.map.config.overrides);
  const GlobalPlannerKind kind = ParseGlobalPlannerKind(args.planner);
  config.global.planner = args.planner;
  config.global.mode = "eval";
  config.crowd.peds_min = config.crowd.peds_max = args.peds;
  config.env.threads = 1;
  BatchEnv env(config, 1, {args.map.map});
  env.set_auto_reset(false);
  EpisodeKey key;
  key.num_peds = args.peds;
  key.cooperative = args.mode == "coop";
  key.seed = args.episode_seed;
  key.index = 0;
  env.ResetEnv(0, key);
  std::unique_ptr<Replanner> replanner;
  if (args.replan) {
    replanner = std::make_unique<Replanner>(config.global, env);
    replanner->Update(env);
  }
  std::vector<WorldPoint> trail = {{env.robot(0).x, env.robot(0).y}};
  for (int t = 0; t < args.step; ++t) {
    ActTrivial(TrivialPolicy::kStraight, env, args.episode_seed, t);
    env.Step();
    trail.push_back({env.robot(0).x, env.robot(0).y});
    if (env.done()[0]) {
      const EpisodeRecord& r = env.finished().empty() ? env.record(0) : env.finished().front();
      throw UsageError("episode " + std::to_string(args.episode_seed) + " ended at step " +
                       std::to_string(r.steps) + " (" + EndReason(r, config.episode.max_steps) +
                       "), before --step " + std::to_string(args.step) + "; choose a step below " +
                       std::to_string(r.steps));
    }
    if (replanner) replanner->Update(env);
  }

  // The replanner's snapshot (with the belief's costs when the layout is only observed).
  const PlanningMap& planning = env.map_of(0);
  const OccupancyGrid& grid = planning.grid;
  const RobotState& robot = env.robot(0);
  GlobalPlanRequest req;
  SnapshotRequest(env, 0, &req);
  req.version = 1;
  CostGrid belief_cost;
  if (const MapBelief* belief = env.belief(0)) {
    belief->FillCost(&belief_cost);
    req.base_cost = &belief_cost;
  }
  const bool triggered =
      req.num_peds > 0 && ReplanTriggered(config.global, env.waypoints(0), env.num_waypoints(0),
                                          req.peds.data(), req.num_peds);
  GlobalPlanner planner(kind, config.global, config);
  GlobalPlanResult result;
  planner.Plan(req, &result);
  const std::vector<WorldPoint> old_path = PathFrom(robot, env.waypoints(0), env.num_waypoints(0));
  const std::vector<WorldPoint> new_path =
      PathFrom(robot, result.waypoints.data(), int(result.waypoints.size()));

  const CellWindow window = args.crop_m == 0 ? CellWindow{0, 0, grid.width(), grid.height()}
                                             : PictureWindow(args.crop_m, grid, robot, env.goal(0),
                                                             old_path, new_path, req);
  Canvas canvas(grid, window, args.scale);
  canvas.DrawMap(grid, &planning.inflated_free);
  const double fov = config.sensor.fov_deg * M_PI / 180;
  canvas.Wedge(robot.x, robot.y, robot.yaw, fov, config.sensor.range_m, colors::kFieldOfView, 0.14);
  if (kind != GlobalPlannerKind::kNone) {
    // Heat: what the pedestrians added to the static costs (walls and the inflated band are the
    // map's own colours). The ramp spans one pedestrian's peak soft cost.
    const CostGrid& cost = planner.BuildCostmap(req);
    const PppConfig& pc = config.global.ppp;
    const double peak = std::max(1e-6, pc.cost_scale * (1.0 - pc.cost_threshold));
    for (int cy = 0; cy < grid.height(); ++cy) {
      for (int cx = 0; cx < grid.width(); ++cx) {
        const int i = grid.Index(cx, cy);
        const float base = planning.cost.cost[size_t(i)], c = cost.cost[size_t(i)];
        if (base == CostGrid::kBlocked || c <= base) continue;
        if (c == CostGrid::kBlocked) {
          canvas.FillCell(cx, cy, colors::kLethal, 0.8);
        } else {
          const double t = std::min(1.0, double(c - base) / peak);
          canvas.FillCell(cx, cy, Mix(colors::kCostLow, colors::kCostHigh, t), 0.35 + 0.5 * t);
        }
      }
    }
    planner.RestoreCostmap();
  }
  canvas.Polyline(trail, colors::kRobot, 1.0);
  const double px_m = grid.resolution() / canvas.px_per_cell();  // metres per pixel
  canvas.Polyline(old_path, colors::kOldPath, 2.0);
  for (size_t i = 1; i < old_path.size(); ++i)
    canvas.Marker(old_path[i].x, old_path[i].y, MarkerShape::kCross, 6, colors::kOldPath);
  if (result.found) {
    canvas.Polyline(new_path, colors::kNewPath, 3.0);
    for (size_t i = 1; i < new_path.size(); ++i)
      canvas.Disc(new_path[i].x, new_path[i].y, 2.5 * px_m, colors::kNewPath);
  }
  // Pedestrians: visible ones in colour with an outline, the others grey, both translucent so
  // the costmap under them shows; the arrow shows a radius plus one second of their velocity.
  // A ring marks the lethal disc of the ones the planner saw.
  const CrowdState& crowd = env.crowd();
  const uint64_t visible = env.visible_mask(0);
  int visible_count = 0;
  for (int i = 0; i + 1 < crowd.capacity(); ++i) {
    const size_t k = size_t(crowd.Slot(0, i + 1));
    if (!crowd.active[k]) continue;
    const bool seen = visible >> i & 1;
    visible_count += seen;
    const double x = crowd.px[k], y = crowd.py[k], r = crowd.radius[k];
    const double speed = std::hypot(crowd.vx[k], crowd.vy[k]);
    canvas.Disc(x, y, r, seen ? colors::kPedestrian : colors::kHiddenPedestrian, 0.55);
    canvas.Ring(x, y, r, seen ? colors::kOutline : colors::kHiddenPedestrian, seen ? 2.0 : 1.0);
    if (seen && kind != GlobalPlannerKind::kNone)
      canvas.Ring(x, y, config.global.lethal_radius_m, colors::kLethal, 1.5);
    if (speed > config.global.ppp.standing_speed_mps)
      canvas.Arrow(x, y, std::atan2(crowd.vy[k], crowd.vx[k]), r + speed,
                   seen ? colors::kOutline : colors::kHiddenPedestrian, 2.0);
  }
  const double robot_r = config.episode.collision_radius_m;
  canvas.Disc(robot.x, robot.y, robot_r, colors::kRobot);
  canvas.Arrow(robot.x, robot.y, robot.yaw, robot_r + 0.4, colors::kRobotHeading, 3.0);
  const Waypoint goal = env.goal(0);
  canvas.Ring(goal.x, goal.y, config.episode.goal_radius_m, colors::kGoal, 2.0);
  canvas.Marker(goal.x, goal.y, MarkerShape::kDiamond, 3.0 * canvas.px_per_cell() + 6,
                colors::kGoal);
  canvas.Save(args.out);

  char plan[160];
  if (kind == GlobalPlannerKind::kNone)
    std::snprintf(plan, sizeof plan, "planner none: old waypoints kept");
  else if (result.found)
    std::snprintf(plan, sizeof plan, "plan found: new path %.2f m (%zu waypoints)",
                  PolylineLength(new_path), result.waypoints.size());
  else
    std::snprintf(plan, sizeof plan, "fallback %s: old waypoints kept",
                  PlanFallbackName(result.fallback));
  std::printf(
      "wrote %s (%d x %d px, %d px per cell); episode %llu, %s, step %d: %d of %d pedestrians "
      "visible, trigger %s; %s; old path %.2f m (%d waypoints)\n",
      args.out.c_str(), canvas.image().width, canvas.image().height, canvas.px_per_cell(),
      static_cast<unsigned long long>(args.episode_seed), GlobalPlannerName(kind), args.step,
      visible_count, args.peds, triggered ? "fired" : "not fired", plan, PolylineLength(old_path),
      env.num_waypoints(0));
  return 0;
}

int RunRender(const RenderArgs& args) {
  if (!args.planner.empty() || args.has_step) {
    if (args.planner.empty() || !args.has_step)
      throw UsageError("maps render: --planner and --step go together (the plan at step T)");
    if (!args.episode) throw UsageError("maps render: --planner and --step need --episode SEED");
    if (args.step < 0)
      throw UsageError("maps render: --step must be >= 0, got " + std::to_string(args.step));
    return RunRenderPlanner(args);
  }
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
    render
        ->add_option("--planner", args->planner,
                     "with --step: replan at step T with none, astar or ppp and draw the "
                     "costmap (purple heat, dark discs lethal), the pedestrians (orange: "
                     "visible), the robot's field of view, the old (grey) and new (green) paths")
        ->check(CLI::IsMember({"none", "astar", "ppp"}));
    CLI::Option* step = render->add_option(
        "--step", args->step,
        "with --planner: run the episode this many steps with the straight policy first");
    render->add_option("--peds", args->peds, "with --planner: pedestrians (default 5)")
        ->check(CLI::Range(0, 62));
    render->add_option("--mode", args->mode, "with --planner: coop or uncoop pedestrians")
        ->check(CLI::IsMember({"coop", "uncoop"}));
    render
        ->add_option("--crop", args->crop_m,
                     "with --planner: draw a square this many metres wide around the robot; "
                     "0: the whole map (default: frame the robot, goal, paths and visible "
                     "pedestrians)")
        ->check(CLI::NonNegativeNumber);
    render->add_flag("--replan", args->replan,
                     "with --planner: also replan (eval mode) during the T steps, so the old "
                     "path is what a live run would hold");
    AddConfigArgs(render, &args->map.config);
    render->callback([run, args, episode, step] {
      args->episode = episode->count() > 0;
      args->has_step = step->count() > 0;
      *run = [args] { return RunRender(*args); };
    });
  }
}

}  // namespace socnav::cli
