#pragma once
// The dynamic-window baseline (protocol.md, "Local planners and baselines"; the paper's DWA as
// summarised in reference-code-notes.md §8), batched over a BatchEnv.
//
// Each decision rolls out every (v, omega) sample of the window as a unicycle arc (heading
// first, then position, as the robot moves) over the horizon, scores it
//   cost = w_h * heading + w_s * speed + w_o * obstacle            (each term in [0, 1])
//   heading  |wrap(bearing of the target from the arc's end - the end heading)| / pi
//   speed    (v_max - v) / (v_max - v_min): 0 at full speed ahead, 1 at full reverse
//   obstacle "inverse" (the code's): clip((1/r - 1/R) / (1/c - 1/R), 0, 1);
//            "linear": clip((R - r) / (R - c), 0, 1)
// with r the arc's clearance (the smallest distance from an arc point to an obstacle cell),
// c = clearance_m and R = obstacle_range_m, rejects arcs with r <= c, and commands the cheapest
// admissible sample (ties go to the later sample, as the code). The action is v / robot v_max,
// omega / robot omega_max.
//
// What it sees: only the robot's sensor, i.e. the egocentric local map's occupied cells and the
// pedestrian map's discs (pedestrians as static obstacles). Unknown cells (outside the cone,
// occluded) are free by default, as in the code, whose DWA map is all free outside a window of
// the true map: with a 90 degree cone, "unknown is an obstacle" would forbid every tight turn.
//
// Deliberate differences from the code (reference-code-notes.md §8), each documented here:
//   * horizon_s / dt_s steps (10), not the code's 11 from float accumulation in `t <= 1`;
//   * the arc's start point (the robot itself) is not part of its clearance, so a robot that
//     is already within clearance_m of something is not frozen;
//   * when no sample is admissible the code stops (0, 0); "escape" (the default) instead takes
//     the sample with the largest clearance, then the largest clearance at its end, so a robot
//     a pedestrian walked up to backs or turns away; "stop" is the code's rule;
//   * the code's stuck rule (best |v| ~ 0 -> omega := -omega_max) is kept (stuck_turn);
//   * R is a config value (the code used the full map height, i.e. almost 1/r);
//   * clearance 0.2 m, not the code's 0.3 m: our robot is a point for walls and global paths
//     keep only the 0.25 m inflation (path cells sit 0.28 m from wall cells), so 0.3 m froze
//     the robot in doorways; pedestrians' discs are 0.5 m, so 0.2 m still keeps 0.7 m from a
//     pedestrian's centre (on generated plans, 0 peds: 0.2 m 60/60 episodes, 0.3 m 57/60);
//   * the target is the first waypoint at least target_lookahead_m (0.5 m) away, searched
//     onward from the waypoint nearest the robot among the next target_search_waypoints past
//     where the robot had got to. The code spaced its waypoints 1.0 m apart and took the next
//     one; ours are 0.5 m apart and the env drops one only within 0.1 m of it, so the env's
//     "next" waypoint can lie behind the robot: Act keeps each env's progress along its path.
//     A 1.0 m lookahead cut corners into door jambs (33/40 episodes vs 40/40 at 0.5 m, both
//     with a 0.25 m clearance).
//
// Exactness and cost. Arcs in the ego frame are the same every step, so they are precomputed:
// every arc point is mapped to its ego cell, and each arc keeps the list of the distinct cells
// it visits out of the union U of all arcs' cells (65 cells for the defaults). Per
// decision the obstacle set is reduced to its boundary cells (a cell of the set with a
// 4-neighbour outside it: the nearest cell of a set to any cell outside it is on its
// boundary), then the exact squared distance (integer, in cells) from every cell of U to the
// nearest boundary cell is taken by brute force, |U| x boundary, vectorised; a U cell inside
// the set has distance 0. Distances are between cell centres, as in the code (hypot of cell
// differences): an arc point's distance is off by at most half a cell diagonal (0.07 m).
// No allocation, lock or exception per decision; scratch buffers are per thread. About 17 us
// per decision on one core here (`socnav bench dwa --json`: 57-59 k decisions/s, 5 peds).
#include <cstddef>
#include <cstdint>
#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "engine/local_policy.h"
#include "envs/batch_env.h"

namespace socnav {

struct DwaConfig {
  int v_samples = 21;        // linear velocities, evenly from -v_max to v_max
  int omega_samples = 37;    // angular velocities, evenly from -omega_max to omega_max
  double horizon_s = 1.0;    // rollout length
  double dt_s = 0.1;         // rollout step
  double max_speed_mps = 0;  // v_max; 0: the robot's (robot.max_speed_mps)
  double max_turn_rps = 0;   // omega_max; 0: the robot's (robot.max_turn_rps)
  bool reverse = true;       // v from -v_max (the code); false: from 0
  double heading_weight = 0.4;
  double speed_weight = 1.0;
  double obstacle_weight = 0.1;
  double clearance_m = 0.2;               // reject arcs that come this close (the code: 0.3)
  double obstacle_range_m = 5.0;          // R: clearance at which the obstacle cost reaches 0
  std::string obstacle_cost = "inverse";  // inverse (the code's) | linear
  bool peds_as_obstacles = true;          // the pedestrian map's discs are obstacles
  bool unknown_is_obstacle = false;       // unknown ego cells are obstacles
  double target_lookahead_m = 0.5;        // head to the first waypoint this far; 0: the next one
  int target_search_waypoints = 10;       // waypoints searched for the one nearest the robot
  std::string no_admissible = "escape";   // escape | stop (the code's (0, 0))
  bool stuck_turn = true;                 // the code's rule: best v ~ 0 -> turn at -omega_max
  template <class V>
  void Visit(V& v) {
    v.Field("v_samples", v_samples, Range{1, 1001});
    v.Field("omega_samples", omega_samples, Range{1, 1001});
    v.Field("horizon_s", horizon_s, Range{1e-3, 100.0});
    v.Field("dt_s", dt_s, Range{1e-4, 10.0});
    v.Field("max_speed_mps", max_speed_mps, Range{0.0, 10.0});
    v.Field("max_turn_rps", max_turn_rps, Range{0.0, 100.0});
    v.Field("reverse", reverse);
    v.Field("heading_weight", heading_weight, Range{0.0, 1e6});
    v.Field("speed_weight", speed_weight, Range{0.0, 1e6});
    v.Field("obstacle_weight", obstacle_weight, Range{0.0, 1e6});
    v.Field("clearance_m", clearance_m, Range{0.0, 10.0});
    v.Field("obstacle_range_m", obstacle_range_m, Range{0.01, 1000.0});
    v.Field("obstacle_cost", obstacle_cost, OneOf{{"inverse", "linear"}});
    v.Field("peds_as_obstacles", peds_as_obstacles);
    v.Field("unknown_is_obstacle", unknown_is_obstacle);
    v.Field("target_lookahead_m", target_lookahead_m, Range{0.0, 100.0});
    v.Field("target_search_waypoints", target_search_waypoints, Range{1, 100000});
    v.Field("no_admissible", no_admissible, OneOf{{"escape", "stop"}});
    v.Field("stuck_turn", stuck_turn);
  }
};

// One decision.
struct DwaDecision {
  int sample = -1;  // index v_index * omega_samples + omega_index; -1: none admissible
  double v_mps = 0, omega_rps = 0;
  float action[2] = {0, 0};  // normalised by the robot's limits, in [-1, 1]
  double cost = 0;           // of the chosen sample (before the stuck rule)
  double clearance_m = 0;    // of the chosen arc (capped at obstacle_range_m)
  bool admissible = false;   // the chosen arc clears clearance_m
  bool stuck_turn = false;   // the stuck rule replaced omega
};

// Per-thread working memory of DwaPlanner::Decide (sized once, reused every decision).
struct DwaScratch {
  std::vector<int32_t> obstacle_row, obstacle_col;  // boundary cells of the obstacle set
  std::vector<float> dist2;                         // per U cell, squared distance in cells
};

class DwaPlanner {
 public:
  // Throws ConfigError when the arcs leave the ego map.
  DwaPlanner(const DwaConfig& config, const RobotConfig& robot, const SensorConfig& sensor);

  // One decision from one env's ego maps (layout: envs/sensor.h) toward a target given in the
  // ego frame (metres).
  DwaDecision Decide(const uint8_t* local_map, const uint8_t* ped_map, double target_x,
                     double target_y, DwaScratch* scratch) const;

  // The target of env `e` in its ego frame (see target_lookahead_m), and the index of the
  // target among env.waypoints(e) (num_waypoints(e) for the goal). `progress` (may be null)
  // is the index the search starts from: the env drops a waypoint only within 0.1 m of it, so
  // Act remembers how far along the path each env's robot has come.
  int EgoTarget(const BatchEnv& env, int e, int progress, double* x, double* y) const;

  // Decides for every env that is not done and writes env.actions(); OpenMP over envs with
  // `threads` threads (0: env.config().env.threads, 0 there: all cores). `decisions` (may be
  // null) receives one entry per env (untouched for a done env).
  void Act(BatchEnv& env, int threads = 0, DwaDecision* decisions = nullptr);

  const DwaConfig& config() const { return config_; }
  int num_samples() const { return int(sample_v_.size()); }
  int num_steps() const { return steps_; }
  int num_arc_cells() const { return int(cell_row_.size()); }  // |U|
  double v_max() const { return v_max_; }
  double omega_max() const { return omega_max_; }
  double sample_v(int i) const { return sample_v_[size_t(i)]; }
  double sample_omega(int i) const { return sample_omega_[size_t(i)]; }
  // The ego cells (row, col) that arc i visits, in order of first visit.
  std::vector<std::pair<int, int>> ArcCells(int i) const;
  // The sample's heading, speed and obstacle terms (each in [0, 1]) for a clearance r and an
  // ego target; the weighted sum is its cost. Exposed for tests.
  void Terms(int i, double clearance_m, double target_x, double target_y, double terms[3]) const;

 private:
  double ObstacleTerm(double clearance_m) const;

  DwaConfig config_;
  int n_ = 0;       // ego map side, cells
  double res_ = 0;  // ego cell side, metres
  int steps_ = 0;
  double v_max_ = 0, omega_max_ = 0;              // the window's limits
  double robot_v_max_ = 0, robot_omega_max_ = 0;  // for normalising the action
  bool linear_cost_ = false, escape_ = true;      // obstacle_cost, no_admissible
  int range_cells_ = 0;                           // R in cells, capped by the map diagonal
  double inv_den_ = 0;                            // 1 / the obstacle term's range
  // Per sample: the command, the arc's end pose in the ego frame, its slice of arc_cells_.
  std::vector<double> sample_v_, sample_omega_;
  std::vector<float> end_x_, end_y_, end_cos_, end_sin_, speed_cost_;
  std::vector<int32_t> arc_begin_;
  std::vector<uint16_t> arc_cells_;  // indices into U
  // U, the union of the arcs' cells.
  std::vector<int32_t> cell_row_, cell_col_;
  std::vector<ptrdiff_t> cell_index_;         // row * n + col
  std::vector<float> cell_rowf_, cell_colf_;  // the same as floats for the distance kernel
  std::vector<double> r_of_d2_;               // clearance (m, capped at R) by squared cells
  std::vector<DwaScratch> scratch_;           // one per thread
  // Per env: how far along its waypoints the robot has come. The index is into the env's
  // remaining waypoints; the episode serial and the target's position tell a new episode or a
  // replaced path (reset to 0) from waypoints the env dropped (shift the index).
  struct Progress {
    uint64_t serial = ~uint64_t(0);
    int remaining = 0, index = 0;
    double x = 0, y = 0;
  };
  std::vector<Progress> progress_;
};

// The "dwa" LocalPolicy (engine/local_policy.h) with an explicit configuration;
// MakeLocalPolicy("dwa", ...) uses DwaConfig's defaults.
std::unique_ptr<LocalPolicy> MakeDwaPolicy(const DwaConfig& dwa, const WorldConfig& world);

}  // namespace socnav
