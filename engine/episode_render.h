#pragma once
// Frames of an evaluated episode from trajectories.h5 (engine/trajectories.h), for
// `socnav render-episode` and the evaluation report:
//   - the map, cropped to its free part and a margin (the unknown or occupied cells all round
//     are left out);
//   - the robot with its field of view, and a dot where each sensor ray stopped on a wall or a
//     pedestrian (lines for a subset of them);
//   - pedestrians the sensor sees (filled magenta) and those it does not (hollow grey), with
//     headings; those the social force model moves carry a white dot;
//   - the waypoints in force, the path so far, start and goal, and a step / time counter;
//   - when PPP plans, its soft cost field of the pedestrians seen in that step (PppGaussian,
//     with the run's global.ppp values), as a heat ramp;
//   - on the last frame, the outcome, with a red ring where a collision happened;
//   - with global.map_knowledge observed, the robot's belief under the true map: cells no ray
//     has reached yet greyed out, walls it has seen in blue (replayed from the recorded poses
//     and pedestrians through the run's sensor, as the env built it).
// Files written before `peds_visible` was recorded draw every pedestrian as seen.
#include <filesystem>
#include <string>
#include <vector>

#include "engine/hdf5.h"
#include "engine/render.h"
#include "envs/global_planner.h"
#include "envs/grid.h"
#include "envs/map_belief.h"
#include "envs/sensor.h"

namespace socnav {

struct EpisodeView {
  int episode = 0;
  std::string scene, mode, outcome, planner;       // outcome: success | collision | timeout
  int num_peds = 0, rows = 0;                      // rows: steps + 1 (row 0 is the start)
  std::vector<float> robot;                        // [rows, 5] x, y, yaw, v, omega
  std::vector<float> peds_xy;                      // [rows, P, 2]
  std::vector<uint8_t> peds_active, peds_visible;  // [rows, P]
  std::vector<uint8_t> peds_model;                 // [P] 1: moved by SFM (a dot on its body)
  std::vector<uint8_t> peds_group;                 // [P] its group's leader, 1-based; 0 alone
  std::vector<float> waypoints;                    // [R, 3] step, x, y
  double goal_x = 0, goal_y = 0, goal_radius_m = 0.3;
  double ped_radius_m = 0.5, body_radius_m = 0.15, dt_s = 0.1, inflation_radius_m = 0.25;
  double fov_deg = 90, range_m = 5;
  int num_rays = 80;
  bool ppp = false;  // the run's global planner is PPP: frames draw its cost field
  PppConfig ppp_config;
  bool observed = false;  // global.map_knowledge observed: frames draw the belief
  SensorConfig sensor;    // the run's (for the belief's replay)
  OccupancyGrid grid;
};

// Reads episode `episode` of an open trajectories file, reloading its map by scene name (from
// `maps_dir`, or the folder the run used when empty). UsageError for an episode not in it,
// InputError for a file that is not a trajectories file.
EpisodeView LoadEpisodeView(const h5::File& file, int episode, const std::string& maps_dir = "");
// The episodes of the file, in order, with their outcomes.
std::vector<std::pair<int, std::string>> ListEpisodes(const h5::File& file);

class EpisodePainter {
 public:
  // px_per_cell 0: 4, fewer for big maps.
  explicit EpisodePainter(const EpisodeView& view, int px_per_cell = 0);
  // The picture of row t (0 .. rows - 1), valid until the next call: frames are drawn into one
  // reused canvas (a fresh one per frame cost more in page faults than the drawing).
  const Image& Frame(int t);

 private:
  void DrawPppField(Canvas& c, int t) const;
  // Observed: replays the belief up to row t and repaints base_'s cells that changed.
  void AdvanceBelief(int t);
  const EpisodeView& v_;
  std::vector<uint8_t> inflated_;
  Canvas base_, frame_;
  // Observed only: the true map untinted, the belief, and the code each cell is painted with.
  Canvas map_;
  Sensor sensor_;
  MapBelief belief_;
  std::vector<uint8_t> painted_;
  int belief_row_ = -1;
};

// Writes the episode as an animation (.gif or .mp4, engine/animation.h) of every `every`-th
// step and the last, at real time divided by `every`, creating its folder; the frame count.
int AnimateEpisode(const EpisodeView& view, const std::filesystem::path& out, int every,
                   int px_per_cell = 0);

// The bounding box of the grid's free cells, with a margin: the part of a map worth drawing.
CellWindow KnownWindow(const OccupancyGrid& grid, int margin_cells);

}  // namespace socnav
