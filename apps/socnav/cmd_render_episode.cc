// `socnav render-episode trajectories.h5 --episode K --out frames/ [--every N] [--maps DIR]`:
// PNG frames of one evaluated episode (map, path so far, waypoints, pedestrians, robot with
// heading), and episode.gif when ffmpeg is on PATH.
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>

#include "apps/socnav/commands.h"
#include "core/error.h"
#include "engine/hdf5.h"
#include "engine/render.h"
#include "envs/grid_ops.h"
#include "envs/map_loaders.h"

namespace socnav::cli {
namespace {

namespace fs = std::filesystem;

struct RenderEpisodeArgs {
  std::string file;
  int episode = 0;
  std::string out = "frames";
  int every = 1;
  int px_per_cell = 0;
  std::string maps;
};

// ffmpeg's path when it is on PATH (checked at run time), else "".
fs::path FindOnPath(const std::string& name) {
  const char* path = std::getenv("PATH");
  if (!path) return {};
  std::string p = path;
  size_t start = 0;
  while (start <= p.size()) {
    const size_t end = std::min(p.find(':', start), p.size());
    const fs::path candidate = fs::path(p.substr(start, end - start)) / name;
    std::error_code ec;
    if (end > start && fs::is_regular_file(candidate, ec) && ::access(candidate.c_str(), X_OK) == 0)
      return candidate;
    start = end + 1;
  }
  return {};
}

int RunRenderEpisode(const RenderEpisodeArgs& args) {
  const h5::File file = h5::File::Open(args.file);
  if (!file.HasAttr("format") || file.StringAttr("format").rfind("socnav-trajectories/", 0) != 0)
    throw InputError(args.file, "not a socnav trajectories file (no 'format' attribute)");
  const std::string name = std::to_string(args.episode);
  if (!file.Has("episodes") || !file.OpenGroup("episodes").Has(name))
    throw UsageError("--episode " + name + ": no such episode in " + args.file);
  const h5::Group g = file.OpenGroup("episodes").OpenGroup(name);
  std::vector<size_t> rdims, pdims, wdims;
  const std::vector<float> robot = g.Read<float>("robot", &rdims);
  const std::vector<float> peds = g.Read<float>("peds_xy", &pdims);
  const std::vector<uint8_t> active = g.Read<uint8_t>("peds_active");
  const std::vector<float> wps = g.Read<float>("waypoints", &wdims);
  const int rows = int(rdims[0]), num_peds = int(pdims[1]), num_wps = int(wdims[0]);
  if (rows < 1) throw InputError(args.file, "episode " + name + " has no steps");

  // The map, reloaded by the scene name stored with the episode.
  const std::string scene = g.StringAttr("scene");
  const std::string maps_dir = args.maps.empty() ? file.StringAttr("maps_dir") : args.maps;
  const OccupancyGrid grid = LoadMap(scene, ResolveMapsDir(maps_dir));
  const std::vector<uint8_t> inflated =
      InflatedFreeMask(grid, file.DoubleAttr("inflation_radius_m"));
  const double ped_r = file.DoubleAttr("ped_radius_m");
  const double robot_r = file.DoubleAttr("collision_radius_m");
  const double goal_x = g.DoubleAttr("goal_x"), goal_y = g.DoubleAttr("goal_y");
  Canvas base(grid, args.px_per_cell);
  base.DrawMap(grid, &inflated);
  base.Marker(robot[0], robot[1], MarkerShape::kSquare, 8, colors::kStart);
  base.Marker(goal_x, goal_y, MarkerShape::kDiamond, 10, colors::kGoal);
  base.Ring(goal_x, goal_y, file.DoubleAttr("goal_radius_m"), colors::kGoal, 1.5);

  fs::create_directories(args.out);
  std::vector<WorldPoint> path;
  int frames = 0;
  for (int t = 0; t < rows; ++t) {
    path.push_back({robot[size_t(t) * 5], robot[size_t(t) * 5 + 1]});
    if (t % args.every != 0 && t != rows - 1) continue;
    Canvas c = base;
    // The waypoint set in force at step t: the rows of the latest set starting at or before t.
    float set_step = -1;
    for (int k = 0; k < num_wps; ++k)
      if (wps[size_t(k) * 3] <= float(t)) set_step = std::max(set_step, wps[size_t(k) * 3]);
    std::vector<WorldPoint> set;
    for (int k = 0; k < num_wps; ++k)
      if (wps[size_t(k) * 3] == set_step)
        set.push_back({wps[size_t(k) * 3 + 1], wps[size_t(k) * 3 + 2]});
    if (!set.empty()) {
      // Sets are recorded when replanned, not when a waypoint is reached: draw the part ahead,
      // from the waypoint nearest the robot.
      size_t nearest = 0;
      for (size_t k = 1; k < set.size(); ++k)
        if (std::hypot(set[k].x - path.back().x, set[k].y - path.back().y) <
            std::hypot(set[nearest].x - path.back().x, set[nearest].y - path.back().y))
          nearest = k;
      set.erase(set.begin(), set.begin() + long(nearest));
      std::vector<WorldPoint> line = {path.back()};
      line.insert(line.end(), set.begin(), set.end());
      c.Polyline(line, colors::kWaypoint, 1.0);
      for (const auto& w : set) c.Marker(w.x, w.y, MarkerShape::kCross, 5, colors::kWaypoint);
    }
    c.Polyline(path, colors::kPath, 2.0);
    for (int i = 0; i < num_peds; ++i) {
      const size_t k = size_t(t) * num_peds + i;
      if (!active[k]) continue;
      const double x = peds[2 * k], y = peds[2 * k + 1];
      c.Disc(x, y, ped_r, colors::kPedestrian, 0.45);
      if (t > 0) {
        const size_t kp = size_t(t - 1) * num_peds + i;
        const double dx = x - peds[2 * kp], dy = y - peds[2 * kp + 1];
        if (std::hypot(dx, dy) > 1e-4)
          c.Arrow(x, y, std::atan2(dy, dx), 0.5, colors::kPedestrian, 1.5);
      }
    }
    const double rx = robot[size_t(t) * 5], ry = robot[size_t(t) * 5 + 1],
                 yaw = robot[size_t(t) * 5 + 2];
    c.Disc(rx, ry, robot_r, colors::kStart, 0.8);
    c.Arrow(rx, ry, yaw, 0.6, colors::kStart, 2.0);
    char fname[32];
    std::snprintf(fname, sizeof fname, "frame_%05d.png", frames++);
    c.Save(fs::path(args.out) / fname);
  }
  const std::string outcome = g.IntAttr("success")     ? "success"
                              : g.IntAttr("collision") ? "collision"
                                                       : "timeout";
  std::printf("episode %d (%s, %lld pedestrians, %s): %d steps, %s; %d frames in %s\n",
              args.episode, scene.c_str(), (long long)g.IntAttr("peds"),
              g.StringAttr("mode").c_str(), rows - 1, outcome.c_str(), frames, args.out.c_str());

  // An animation when ffmpeg is installed (a one-pass palette keeps the GIF's colours).
  const fs::path ffmpeg = FindOnPath("ffmpeg");
  if (ffmpeg.empty()) {
    std::printf("ffmpeg not found on PATH: PNG frames only (install ffmpeg for episode.gif)\n");
    return 0;
  }
  const fs::path gif = fs::path(args.out) / "episode.gif";
  const std::string cmd = "'" + ffmpeg.string() + "' -y -loglevel error -framerate " +
                          std::to_string(std::max(1, 10 / args.every)) + " -i '" +
                          (fs::path(args.out) / "frame_%05d.png").string() +
                          "' -vf 'split[a][b];[a]palettegen[p];[b][p]paletteuse' '" + gif.string() +
                          "'";
  if (std::system(cmd.c_str()) != 0)
    throw InputError(gif.string(), "ffmpeg failed to make the animation");
  std::printf("animation: %s\n", gif.string().c_str());
  return 0;
}

}  // namespace

void AddRenderEpisodeCommand(CLI::App& root, Runner* run) {
  auto args = std::make_shared<RenderEpisodeArgs>();
  CLI::App* cmd =
      root.add_subcommand("render-episode", "draw an episode of trajectories.h5 as PNG frames");
  cmd->add_option("file", args->file, "trajectories.h5 written by socnav eval --trajectories")
      ->required();
  cmd->add_option("--episode", args->episode,
                  "episode number (the 'episode' column of episodes.csv)")
      ->required();
  cmd->add_option("--out", args->out, "folder for the frames (default frames/)");
  cmd->add_option("--every", args->every, "draw every N-th step")->check(CLI::Range(1, 100000));
  cmd->add_option("--px", args->px_per_cell, "pixels per map cell (default: 4, fewer for big maps)")
      ->check(CLI::Range(0, 16));
  cmd->add_option("--maps", args->maps, "iGibson maps folder (default: the one the run used)");
  cmd->callback([args, run] { *run = [args] { return RunRenderEpisode(*args); }; });
}

}  // namespace socnav::cli
