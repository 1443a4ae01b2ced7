#pragma once
// ORCA crowds (van den Berg, Guy, Lin, Manocha, "Reciprocal n-body collision avoidance", 2011)
// with the semantics of the RVO2 library, batched over envs as structure of arrays.
//
// Per agent, as RVO2's Agent::computeNeighbors + computeNewVelocity:
//  * obstacle neighbours: segments the agent faces (it is on their right, the free side) within
//    (time_horizon_obst * max_speed + radius), sorted by distance squared (ties: segment id);
//  * agent neighbours: the max_neighbors nearest active agents within neighbor_dist, sorted by
//    distance squared, ties in slot order (RVO2's insertion, the range shrinking once full);
//  * obstacle half-planes (convex / non-convex vertices, "already covered", foreign legs,
//    cut-off circles), agent half-planes (collision case uses 1/dt), linear programs 1-3; LP3
//    keeps obstacle lines hard and relaxes agent lines when the program is infeasible.
// Arithmetic is float, like RVO2, so trajectories can be compared with it.
//
// How to set up and run a batch:
//
//   ObstacleSetTable table;                        // once per map, shared by every env on it
//   int map_id = table.Add(std::make_shared<ObstacleSet>(
//       BuildObstacleSetFromGrid(grid, OrcaObstacleReach(config))));
//   CrowdState crowd(num_envs, /*capacity=*/16);
//   OrcaWorkspace workspace(table, crowd);          // per-thread scratch, allocated once
//   crowd.ClearEnv(e);                              // every slot inactive, zeroed
//   crowd.obstacle_set[e] = map_id;                 // or -1: no static obstacles
//   crowd.SetAgent(config, e, i, x, y);             // slot i active, at rest, config radius/speed
//   crowd.SetAgent(config, e, 0, rx, ry);           // cooperative robot: an agent that others
//   crowd.external[crowd.Slot(e, 0)] = 1;           //   avoid, driven by you (set px/py/vx/vy)
//   crowd.active[crowd.Slot(e, 0)] = 0;             // uncooperative robot: invisible instead
//   each step: set pref_vx/pref_vy of the pedestrians, the robot's px/py/vx/vy, then
//   OrcaStep(config, table, crowd, workspace);      // reads px/py/vx/vy after the step
//
// An externally driven slot is never moved or given a velocity by ORCA; its vx/vy is the
// velocity the others see. With revert_into_walls, a move whose end lies in a non-free cell of
// the env's grid is undone (the position stays, the new velocity is kept, `reverted` is set),
// as in the paper's code.
#include <cstdint>
#include <vector>

#include "core/config.h"
#include "envs/obstacles.h"

namespace socnav {

struct OrcaConfig {
  double neighbor_dist = 5.0;
  int max_neighbors = 10;
  double time_horizon = 2.0;
  double time_horizon_obst = 2.0;
  double radius = 0.5;
  double max_speed = 0.5;
  double pref_speed = 0.5;
  double dt = 0.1;
  bool revert_into_walls = false;  // the paper's variant: a move into an occupied cell is undone
  bool wall_segments = true;       // walls reach ORCA as segments (false: ORCA sees none)
  template <class V>
  void Visit(V& v) {
    v.Field("neighbor_dist", neighbor_dist, Range{0.0, 100.0});
    v.Field("max_neighbors", max_neighbors, Range{0, 1000});
    v.Field("time_horizon", time_horizon, Range{1e-3, 100.0});
    v.Field("time_horizon_obst", time_horizon_obst, Range{1e-3, 100.0});
    v.Field("radius", radius, Range{0.0, 10.0});
    v.Field("max_speed", max_speed, Range{0.0, 100.0});
    v.Field("pref_speed", pref_speed, Range{0.0, 100.0});
    v.Field("dt", dt, Range{1e-4, 10.0});
    v.Field("revert_into_walls", revert_into_walls);
    v.Field("wall_segments", wall_segments);
  }
};

// The obstacle neighbour range of an agent with the config's radius and speed: the reach an
// ObstacleSet's index must be built for (an agent with a larger range falls back to a scan).
inline float OrcaObstacleReach(const OrcaConfig& c) {
  return float(c.time_horizon_obst * c.max_speed + c.radius);
}

// The per-agent fields, declared once: the declarations below, allocation and ClearEnv use this
// list.
#define SOCNAV_CROWD_FLOAT_FIELDS(X) \
  X(px) X(py) X(vx) X(vy) X(pref_vx) X(pref_vy) X(radius) X(max_speed) X(new_vx) X(new_vy)
#define SOCNAV_CROWD_BYTE_FIELDS(X) X(active) X(external) X(reverted)

// The batched crowd: flat arrays indexed env * capacity + i.
class CrowdState {
 public:
  CrowdState(int num_envs, int capacity);

  int num_envs() const { return num_envs_; }
  int capacity() const { return capacity_; }
  int Slot(int env, int i) const { return env * capacity_ + i; }

#define SOCNAV_DECLARE_FIELD(name) std::vector<float> name;
  SOCNAV_CROWD_FLOAT_FIELDS(SOCNAV_DECLARE_FIELD)
#undef SOCNAV_DECLARE_FIELD
#define SOCNAV_DECLARE_FIELD(name) std::vector<uint8_t> name;
  SOCNAV_CROWD_BYTE_FIELDS(SOCNAV_DECLARE_FIELD)
#undef SOCNAV_DECLARE_FIELD

  // Per env: the index into the ObstacleSetTable (-1: none), and the neighbour counts of the
  // last OrcaComputeVelocities (agent-agent and agent-segment pairs), for benchmarks and logs.
  std::vector<int32_t> obstacle_set;
  std::vector<int32_t> agent_pairs, obstacle_pairs;

  // All slots of `env` inactive and zeroed.
  void ClearEnv(int env);
  // Slot i of env: active, not external, at (x, y), at rest, with the config's radius and speed.
  void SetAgent(const OrcaConfig& config, int env, int i, float x, float y);

 private:
  int num_envs_, capacity_;
};

// A directed line: the half-plane of allowed velocities lies to its left.
struct OrcaLine {
  float px, py, dx, dy;
};

// Scratch for one thread: neighbour lists and half-planes, sized once; it grows only when a set
// with more segments than any before shows up (an env slot's new layout).
struct OrcaScratch {
  OrcaScratch(int capacity, int max_segments);
  // Room for a set of `segments` segments.
  void Fit(int segments);
  std::vector<float> agent_dist_sq;
  std::vector<int32_t> agent_ids;
  std::vector<float> obst_dist_sq;
  std::vector<int32_t> obst_ids;
  std::vector<OrcaLine> lines;
  std::vector<OrcaLine> proj_lines;
  int max_segments;
};

// One OrcaScratch per OpenMP thread.
class OrcaWorkspace {
 public:
  OrcaWorkspace(const ObstacleSetTable& table, const CrowdState& state, int num_threads = 0);
  int num_threads() const { return int(scratch_.size()); }
  OrcaScratch& scratch(int thread) { return scratch_[thread]; }

 private:
  std::vector<OrcaScratch> scratch_;
};

// Phase 1: new_vx/new_vy of every active, non-external agent of envs [env_begin, env_end) from
// the current positions and velocities (nothing else is written but the pair counts).
void OrcaComputeVelocities(const OrcaConfig& config, const ObstacleSetTable& table,
                           CrowdState& state, int env_begin, int env_end, OrcaScratch& scratch);

// Phase 2: velocity := new velocity, position += velocity * dt (or reverted, see above).
void OrcaCommit(const OrcaConfig& config, const ObstacleSetTable& table, CrowdState& state,
                int env_begin, int env_end);

// Both phases over all envs, OpenMP over envs (each env is independent).
void OrcaStep(const OrcaConfig& config, const ObstacleSetTable& table, CrowdState& state,
              OrcaWorkspace& workspace);

}  // namespace socnav
