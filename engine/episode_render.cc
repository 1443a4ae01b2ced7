#include "engine/episode_render.h"

#include <algorithm>
#include <cmath>
#include <cstdio>

#include "core/error.h"
#include "engine/animation.h"
#include "engine/eval.h"
#include "envs/grid_ops.h"
#include "envs/map_loaders.h"
#include "envs/sensor.h"

namespace socnav {
namespace {

constexpr Rgb kBanner{255, 255, 255};
// At most this many ray lines are drawn (every ray's stop gets a dot): a line per ray would
// hide the pedestrians and cost most of a frame's drawing time.
constexpr int kMaxRayLines = 16;

std::string Outcome(const h5::Group& g) {
  return g.IntAttr("success") ? "success" : g.IntAttr("collision") ? "collision" : "timeout";
}

double AttrOr(const h5::File& f, const char* name, double fallback) {
  return f.HasAttr(name) ? f.DoubleAttr(name) : fallback;
}

// Where a ray from (x, y) along `angle` first meets a pedestrian disc, or `limit` when it does
// not before then.
double PedestrianHit(const EpisodeView& v, int t, double x, double y, double angle, double limit) {
  const double c = std::cos(angle), s = std::sin(angle);
  for (int i = 0; i < v.num_peds; ++i) {
    const size_t k = size_t(t) * v.num_peds + i;
    if (!v.peds_active[k]) continue;
    const double dx = v.peds_xy[2 * k] - x, dy = v.peds_xy[2 * k + 1] - y;
    const double along = dx * c + dy * s, across = -dx * s + dy * c;
    const double r = v.ped_radius_m;
    if (along <= 0 || std::abs(across) > r) continue;
    limit = std::min(limit, std::max(0.0, along - std::sqrt(r * r - across * across)));
  }
  return limit;
}

}  // namespace

CellWindow KnownWindow(const OccupancyGrid& grid, int margin_cells) {
  int x0 = grid.width(), y0 = grid.height(), x1 = -1, y1 = -1;
  for (int cy = 0; cy < grid.height(); ++cy)
    for (int cx = 0; cx < grid.width(); ++cx)
      if (grid.at(cx, cy) == Cell::kFree) {
        x0 = std::min(x0, cx), x1 = std::max(x1, cx);
        y0 = std::min(y0, cy), y1 = std::max(y1, cy);
      }
  if (x1 < 0) return {0, 0, grid.width(), grid.height()};
  x0 = std::max(0, x0 - margin_cells), y0 = std::max(0, y0 - margin_cells);
  x1 = std::min(grid.width() - 1, x1 + margin_cells);
  y1 = std::min(grid.height() - 1, y1 + margin_cells);
  return {x0, y0, x1 - x0 + 1, y1 - y0 + 1};
}

std::vector<std::pair<int, std::string>> ListEpisodes(const h5::File& file) {
  std::vector<std::pair<int, std::string>> out;
  if (!file.Has("episodes")) return out;
  const h5::Group eps = file.OpenGroup("episodes");
  for (const std::string& name : eps.Children()) {
    const h5::Group g = eps.OpenGroup(name);
    if (!g.HasAttr("complete")) continue;
    out.emplace_back(std::stoi(name), Outcome(g));
  }
  std::sort(out.begin(), out.end());
  return out;
}

EpisodeView LoadEpisodeView(const h5::File& file, int episode, const std::string& maps_dir) {
  if (!file.HasAttr("format") || file.StringAttr("format").rfind("socnav-trajectories/", 0) != 0)
    throw InputError(file.file_path(), "not a socnav trajectories file (no 'format' attribute)");
  const std::string name = std::to_string(episode);
  if (!file.Has("episodes") || !file.OpenGroup("episodes").Has(name))
    throw UsageError("--episode " + name + ": no such episode in " + file.file_path());
  const h5::Group g = file.OpenGroup("episodes").OpenGroup(name);
  EpisodeView v;
  v.episode = episode;
  std::vector<size_t> rdims, pdims;
  v.robot = g.Read<float>("robot", &rdims);
  v.peds_xy = g.Read<float>("peds_xy", &pdims);
  v.peds_active = g.Read<uint8_t>("peds_active");
  v.peds_visible = g.Has("peds_visible") ? g.Read<uint8_t>("peds_visible")
                                         : std::vector<uint8_t>(v.peds_active.size(), 1);
  v.waypoints = g.Read<float>("waypoints");
  v.peds_model = g.Has("peds_model") ? g.Read<uint8_t>("peds_model") : std::vector<uint8_t>();
  v.peds_group = g.Has("peds_group") ? g.Read<uint8_t>("peds_group") : std::vector<uint8_t>();
  v.rows = int(rdims[0]);
  v.num_peds = int(pdims[1]);
  if (v.rows < 1) throw InputError(file.file_path(), "episode " + name + " has no steps");
  v.scene = g.StringAttr("scene");
  v.mode = g.StringAttr("mode");
  v.outcome = Outcome(g);
  const std::string global = file.StringAttr("global");
  v.planner = file.StringAttr("local") + (global == "none" ? "" : "+" + global);
  v.goal_x = g.DoubleAttr("goal_x");
  v.goal_y = g.DoubleAttr("goal_y");
  v.goal_radius_m = file.DoubleAttr("goal_radius_m");
  v.ped_radius_m = file.DoubleAttr("ped_radius_m");
  // A collision is a centre distance under collision_radius_m: robot and pedestrian bodies are
  // drawn as discs of half of it, which touch exactly then.
  v.body_radius_m = file.DoubleAttr("collision_radius_m") / 2;
  v.dt_s = AttrOr(file, "dt_s", 0.1);
  v.inflation_radius_m = file.DoubleAttr("inflation_radius_m");
  v.fov_deg = AttrOr(file, "sensor_fov_deg", 90);
  v.range_m = AttrOr(file, "sensor_range_m", 5);
  v.num_rays = file.HasAttr("sensor_num_rays") ? int(file.IntAttr("sensor_num_rays")) : 80;
  v.ppp = global == "ppp";
  v.sensor.fov_deg = v.fov_deg;
  v.sensor.range_m = v.range_m;
  v.sensor.num_rays = v.num_rays;
  if (file.HasAttr("config")) {
    // The run's own PPP values, sensor and map knowledge (its config as eval resolved it),
    // else the defaults.
    try {
      const EvalRunConfig config =
          ConfigFromYaml<EvalRunConfig>(YAML::Load(file.StringAttr("config")));
      v.ppp_config = config.global.ppp;
      v.observed = config.global.observed();
      v.sensor = config.sensor;
    } catch (const std::exception&) {
    }
  }
  const std::string dir = maps_dir.empty() ? file.StringAttr("maps_dir") : maps_dir;
  v.grid = LoadMap(v.scene, ResolveMapsDir(dir));
  return v;
}

EpisodePainter::EpisodePainter(const EpisodeView& view, int px_per_cell)
    : v_(view),
      inflated_(InflatedFreeMask(view.grid, view.inflation_radius_m)),
      base_(view.grid, KnownWindow(view.grid, 10), px_per_cell == 0 ? 4 : px_per_cell),
      frame_(base_),
      map_(base_),
      sensor_(view.sensor) {
  base_.DrawMap(v_.grid, &inflated_);
  if (v_.observed) {
    map_ = base_;
    belief_.Reset(v_.grid, v_.inflation_radius_m, 0);
    painted_.assign(size_t(v_.grid.size()), kBeliefFree);  // forces the first repaint
  }
  base_.Marker(v_.robot[0], v_.robot[1], MarkerShape::kSquare, 8, colors::kStart);
  base_.Marker(v_.goal_x, v_.goal_y, MarkerShape::kDiamond, 10, colors::kGoal);
  base_.Ring(v_.goal_x, v_.goal_y, v_.goal_radius_m, colors::kGoal, 1.5);
}

void EpisodePainter::DrawPppField(Canvas& c, int t) const {
  const float* r = &v_.robot[size_t(t) * 5];
  const OccupancyGrid& g = v_.grid;
  const double reach = 3.0 * std::max(v_.ppp_config.sigma_along_m, v_.ppp_config.standing_sigma_m);
  for (int i = 0; i < v_.num_peds; ++i) {
    const size_t k = size_t(t) * v_.num_peds + i;
    if (!v_.peds_active[k] || !v_.peds_visible[k]) continue;
    // Velocity from the last step's motion, as the replanner's snapshot has it.
    PedSnapshot ped{v_.peds_xy[2 * k], v_.peds_xy[2 * k + 1], 0, 0};
    if (t > 0) {
      const size_t kp = size_t(t - 1) * v_.num_peds + i;
      ped.vx = float((ped.x - v_.peds_xy[2 * kp]) / v_.dt_s);
      ped.vy = float((ped.y - v_.peds_xy[2 * kp + 1]) / v_.dt_s);
    }
    const double d = std::hypot(ped.x - r[0], ped.y - r[1]);
    auto cell = [&](double w, double o) { return int(std::floor((w - o) / g.resolution())); };
    const int cx0 = cell(ped.x - reach, g.origin().x), cx1 = cell(ped.x + reach, g.origin().x);
    const int cy0 = cell(ped.y - reach, g.origin().y), cy1 = cell(ped.y + reach, g.origin().y);
    for (int cy = std::max(0, cy0); cy <= std::min(g.height() - 1, cy1); ++cy)
      for (int cx = std::max(0, cx0); cx <= std::min(g.width() - 1, cx1); ++cx) {
        const double gv = PppGaussian(v_.ppp_config, ped, d, g.CellCenterX(cx), g.CellCenterY(cy));
        if (gv >= 0.05 && g.at(cx, cy) == Cell::kFree)
          c.FillCell(cx, cy, Mix(colors::kCostLow, colors::kCostHigh, gv), std::min(0.7, gv));
      }
  }
}

void EpisodePainter::AdvanceBelief(int t) {
  if (t < belief_row_) {  // going back: replay from the start
    belief_.Reset(v_.grid, v_.inflation_radius_m, 0);
    belief_row_ = -1;
  }
  std::vector<RayStop> rays(size_t(sensor_.num_rays()));
  std::vector<float> radius(size_t(v_.num_peds), float(v_.ped_radius_m));
  for (int k = belief_row_ + 1; k <= t; ++k) {
    const float* r = &v_.robot[size_t(k) * 5];
    const size_t row = size_t(k) * v_.num_peds;
    std::vector<float> xs(size_t(v_.num_peds)), ys(size_t(v_.num_peds));
    for (int i = 0; i < v_.num_peds; ++i)
      xs[size_t(i)] = v_.peds_xy[2 * (row + i)], ys[size_t(i)] = v_.peds_xy[2 * (row + i) + 1];
    PedView peds{xs.data(),  ys.data(),     nullptr,
                 nullptr,    radius.data(), v_.num_peds > 0 ? &v_.peds_active[row] : nullptr,
                 v_.num_peds};
    SensorOutput out;
    out.rays = rays.data();
    out.world_seen = belief_.seen();
    sensor_.Sense(v_.grid, RobotPose{r[0], r[1], r[2]}, peds, Waypoint{v_.goal_x, v_.goal_y},
                  nullptr, 0, nullptr, out);
    belief_.Observe(v_.grid, rays.data(), sensor_.num_rays());
  }
  belief_row_ = t;
  // Unknown: the true map greyed out; seen free: the true map; seen occupied: blue.
  for (int i = 0; i < v_.grid.size(); ++i) {
    const uint8_t code = belief_.code(i);
    if (code == painted_[size_t(i)]) continue;
    painted_[size_t(i)] = code;
    const int cx = i % v_.grid.width(), cy = i / v_.grid.width();
    base_.CopyCell(map_, cx, cy);
    if (code == kBeliefUnknown) base_.FillCell(cx, cy, colors::kBeliefUnknown, 0.55);
    if (code == kBeliefOccupied) base_.FillCell(cx, cy, colors::kBeliefWall);
  }
}

const Image& EpisodePainter::Frame(int t) {
  t = std::clamp(t, 0, v_.rows - 1);
  if (v_.observed) AdvanceBelief(t);
  frame_ = base_;  // copy-assignment keeps frame_'s buffer: no allocation per frame
  Canvas& c = frame_;
  if (v_.observed) {  // the belief's repaints may have covered them
    c.Marker(v_.robot[0], v_.robot[1], MarkerShape::kSquare, 8, colors::kStart);
    c.Marker(v_.goal_x, v_.goal_y, MarkerShape::kDiamond, 10, colors::kGoal);
  }
  const float* r = &v_.robot[size_t(t) * 5];
  const double rx = r[0], ry = r[1], yaw = r[2];
  if (v_.ppp) DrawPppField(c, t);

  // Field of view and where each ray stopped.
  const double fov = v_.fov_deg * M_PI / 180.0;
  c.Wedge(rx, ry, yaw, fov, v_.range_m, colors::kFieldOfView, 0.18);
  const int rays = std::max(1, v_.num_rays);
  const int line_every = std::max(1, rays / kMaxRayLines);
  for (int k = 0; k < rays; ++k) {
    const double a = yaw + (rays == 1 ? 0.0 : -fov / 2 + fov * k / (rays - 1));
    const double wall = CastRay(v_.grid, rx, ry, a, v_.range_m);
    const double stop = PedestrianHit(v_, t, rx, ry, a, wall < 0 ? v_.range_m : wall);
    if (wall < 0 && stop >= v_.range_m) continue;  // this ray hit nothing
    const double hx = rx + stop * std::cos(a), hy = ry + stop * std::sin(a);
    if (k % line_every == 0) c.Line(rx, ry, hx, hy, colors::kRayHit, 1.0);
    c.Disc(hx, hy, 0.04, colors::kRayHit);
  }

  // The waypoint set in force: the latest recorded at or before t, from the one nearest the
  // robot on (sets are recorded when replanned, not when a waypoint is reached).
  float set_step = -1;
  const size_t num_wps = v_.waypoints.size() / 3;
  for (size_t k = 0; k < num_wps; ++k)
    if (v_.waypoints[k * 3] <= float(t)) set_step = std::max(set_step, v_.waypoints[k * 3]);
  std::vector<WorldPoint> set;
  for (size_t k = 0; k < num_wps; ++k)
    if (v_.waypoints[k * 3] == set_step)
      set.push_back({v_.waypoints[k * 3 + 1], v_.waypoints[k * 3 + 2]});
  if (!set.empty()) {
    size_t nearest = 0;
    for (size_t k = 1; k < set.size(); ++k)
      if (std::hypot(set[k].x - rx, set[k].y - ry) <
          std::hypot(set[nearest].x - rx, set[nearest].y - ry))
        nearest = k;
    set.erase(set.begin(), set.begin() + long(nearest));
    std::vector<WorldPoint> line = {{rx, ry}};
    line.insert(line.end(), set.begin(), set.end());
    c.Polyline(line, colors::kWaypoint, 1.0);
    for (const auto& w : set) c.Marker(w.x, w.y, MarkerShape::kCross, 5, colors::kWaypoint);
  }

  std::vector<WorldPoint> path;
  for (int k = 0; k <= t; ++k)
    path.push_back({v_.robot[size_t(k) * 5], v_.robot[size_t(k) * 5 + 1]});
  c.Polyline(path, colors::kPath, 2.0);

  // Groups: a line from each member to its leader, under the bodies.
  for (int i = 0; i < v_.num_peds && size_t(i) < v_.peds_group.size(); ++i) {
    const int leader = int(v_.peds_group[size_t(i)]) - 1;
    if (leader < 0 || leader == i || leader >= v_.num_peds) continue;
    const size_t k = size_t(t) * v_.num_peds + i, kl = size_t(t) * v_.num_peds + leader;
    if (!v_.peds_active[k] || !v_.peds_active[kl]) continue;
    c.Polyline(
        {{v_.peds_xy[2 * k], v_.peds_xy[2 * k + 1]}, {v_.peds_xy[2 * kl], v_.peds_xy[2 * kl + 1]}},
        colors::kGroup, 3.0);
  }
  // Pedestrians: seen ones filled, the others hollow; headings from the last step's motion.
  for (int i = 0; i < v_.num_peds; ++i) {
    const size_t k = size_t(t) * v_.num_peds + i;
    if (!v_.peds_active[k]) continue;
    const double x = v_.peds_xy[2 * k], y = v_.peds_xy[2 * k + 1];
    const bool seen = v_.peds_visible[k] != 0;
    const Rgb color = seen ? colors::kPedestrian : colors::kHiddenPedestrian;
    // The disc the sensor sees (ORCA's radius), light; the body, solid when seen.
    c.Disc(x, y, v_.ped_radius_m, color, seen ? 0.3 : 0.15);
    if (seen) c.Disc(x, y, v_.body_radius_m, color);
    c.Ring(x, y, v_.body_radius_m, color, 2.0);
    if (size_t(i) < v_.peds_model.size() && v_.peds_model[size_t(i)])
      c.Disc(x, y, v_.body_radius_m * 0.4, colors::kFree);
    if (t > 0) {
      const size_t kp = size_t(t - 1) * v_.num_peds + i;
      const double dx = x - v_.peds_xy[2 * kp], dy = y - v_.peds_xy[2 * kp + 1];
      if (std::hypot(dx, dy) > 1e-4) c.Arrow(x, y, std::atan2(dy, dx), 0.5, color, 1.5);
    }
  }
  c.Disc(rx, ry, v_.body_radius_m, colors::kRobot);
  c.Arrow(rx, ry, yaw, 0.6, colors::kRobotHeading, 2.0);

  // Labels: the episode, then the counter; the outcome on the last frame. Font pixels grow
  // with the map's, so small renders keep most of the map visible.
  const int font = c.px_per_cell() >= 4 ? 2 : 1, line_h = 10 * font;
  char line[96];
  std::snprintf(line, sizeof line, "%s  %d PEDS %s  EP %d", v_.scene.c_str(), v_.num_peds,
                v_.mode.c_str(), v_.episode);
  c.Text(3 * font, 3 * font, line, colors::kText, font, &kBanner);
  std::snprintf(line, sizeof line, "STEP %d  T %.1f S", t, t * v_.dt_s);
  c.Text(3 * font, 3 * font + line_h, line, colors::kText, font, &kBanner);
  if (t == v_.rows - 1) {
    const Rgb color = v_.outcome == "success" ? colors::kStart : colors::kCollision;
    if (v_.outcome == "collision") c.Ring(rx, ry, v_.body_radius_m + 0.4, colors::kCollision, 3.0);
    std::string label = v_.outcome;
    for (char& ch : label) ch = char(std::toupper(static_cast<unsigned char>(ch)));
    c.Text(3 * font, 3 * font + 2 * line_h, label, color, font + 1, &kBanner);
  }
  return c.image();
}

int AnimateEpisode(const EpisodeView& view, const std::filesystem::path& out, int every,
                   int px_per_cell) {
  auto anim = OpenAnimation(out, std::max(1, int(std::lround(1.0 / view.dt_s)) / every));
  if (out.has_parent_path()) std::filesystem::create_directories(out.parent_path());
  EpisodePainter painter(view, px_per_cell);
  int frames = 0;
  for (int t = 0; t < view.rows; ++t) {
    if (t % every != 0 && t != view.rows - 1) continue;
    anim->AddFrame(painter.Frame(t));
    ++frames;
  }
  anim->Close();
  return frames;
}

}  // namespace socnav
