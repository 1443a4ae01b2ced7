#pragma once
// The robot's sensing: ray casting over the field of view, the egocentric local map and
// pedestrian map, and the normalised vector observation (../shared/docs/protocol.md,
// "Sensing and observation").
//
// Frames. World: the occupancy grid's frame (envs/grid.h). Ego: the robot at the origin, +x along
// its heading, +y to its left (counter-clockwise), metres. Angles (bearings, headings) are
// measured from ego +x toward ego +y, so a point to the robot's left has a positive bearing.
//
// Ego maps. Both maps are N x N bytes (N = map_cells, 100 by default) at map_resolution_m
// (0.1 m), stored row-major: index = row * N + col. The column runs along ego +x (ahead), the
// row along ego +y (left). The robot sits at the geometric centre of the array, i.e. ego cell
// (row, col) covers x in [(col - N/2) res, (col + 1 - N/2) res) and y likewise with row; with
// N = 100 the robot is at the shared corner of cells (49..50, 49..50) and the map spans exactly
// [-5, 5] m in both axes. Ahead of the robot is col >= N/2, to its left row >= N/2.
//
// Local map codes (uint8): kEgoUnknown 0 (not seen: outside the cone, occluded or beyond a hit),
// kEgoFree 1 (a ray crossed it), kEgoOccupied 2 (a ray stopped in it on an occupied or unknown
// world cell, or beyond the grid's edge). A cell that one ray crosses and another stops in is
// occupied. The local map shows the static world only: pedestrians are in the pedestrian map
// (1 on the disc of each visible pedestrian, 0 elsewhere); a ray that stops on a pedestrian
// leaves the cells before the disc free and everything behind it unknown.
//
// Rays. num_rays rays at equal angular steps from -fov/2 to +fov/2 about the heading. Each ray is
// traversed exactly (Amanatides-Woo) through the world grid, which decides where it stops: the
// first occupied/unknown/outside cell, the first pedestrian disc it meets, or range_m. The same
// ray is traversed exactly through the ego grid; that traversal depends only on the config, so it
// is precomputed once (cells and exit distances per ray) and each call only walks it up to the
// stop distance. No image is rotated and no gaps open at range: the default ray count keeps
// neighbouring rays less than one ego cell apart at full range.
//
// Cost: one memset of each map, one world DDA and one table walk per ray, one ray-disc test per
// ray and nearby pedestrian. No allocation, lock, exception or virtual call per call; a Sensor is
// immutable after construction and may be shared by threads.
#include <algorithm>
#include <cstdint>
#include <limits>
#include <vector>

#include "core/config.h"
#include "envs/astar.h"
#include "envs/grid.h"

namespace socnav {

inline constexpr uint8_t kEgoUnknown = 0;
inline constexpr uint8_t kEgoFree = 1;
inline constexpr uint8_t kEgoOccupied = 2;

// The most rays a sensor casts (the derived count is 80 for the defaults).
inline constexpr int kMaxRays = 4096;
// The most pedestrians one call can see (the width of SensorResult::visible_mask).
inline constexpr int kMaxSensedPeds = 64;

// Vector observation layout (floats, every value in [-1, 1]):
//   [0]      goal distance      n(d; 0, goal_dist_scale_m)
//   [1]      goal bearing       bearing / pi, in (-1, 1]
//   [2 + 2k] waypoint k distance n(d; 0, waypoint_dist_scale_m), k = 0..4 (next first)
//   [3 + 2k] waypoint k bearing  bearing / pi
//   [12, 13] previous action    (linear, angular), clamped to [-1, 1]
//   [14 + 4j] pedestrian j distance  n(d; 0, ped_dist_scale_m), j = 0..2, nearest first
//   [15 + 4j] pedestrian j bearing   bearing / pi
//   [16 + 4j] pedestrian j heading   (heading of its velocity - robot yaw) / pi; 0 when still
//   [17 + 4j] pedestrian j flag      +1 visible, -1 "none"
// with n(x; lo, hi) = clip(2 (x - lo) / (hi - lo) - 1, -1, 1). Waypoints are padded by repeating
// the last one (the goal when none is given). Missing pedestrians are "none": distance 1 (at or
// beyond range), bearing 0, heading 0, flag -1.
// Not in the protocol: with sensor.memory.steps > 0 the BatchEnv appends a memory block,
//   [26 + 4j .. 29 + 4j] memory slot j, j = 0..2: the 3 nearest of the pedestrians visible now
//                        or seen in the last N steps, encoded as a pedestrian slot with the
//                        flag 1 - 2 age / (N + 1) (see PedMemoryConfig).
inline constexpr int kObsWaypoints = 5;
inline constexpr int kObsPeds = 3;
inline constexpr int kObsPedFields = 4;
inline constexpr int kObsGoalOffset = 0;
inline constexpr int kObsWaypointOffset = 2;
inline constexpr int kObsPrevActionOffset = kObsWaypointOffset + 2 * kObsWaypoints;
inline constexpr int kObsPedOffset = kObsPrevActionOffset + 2;
constexpr int VectorObsSize() { return kObsPedOffset + kObsPeds * kObsPedFields; }
inline constexpr int kVectorObsSize = VectorObsSize();  // 26

// The kObsPeds nearest of the items offered, nearest first (of equal distances, the one offered
// first): the pedestrian slots' order.
template <class T>
struct NearestPeds {
  T item[kObsPeds];
  double dist[kObsPeds];
  int count = 0;
  void Offer(const T& t, double d) {
    int pos = count;
    for (; pos > 0 && dist[pos - 1] > d; --pos) {
      if (pos < kObsPeds) item[pos] = item[pos - 1], dist[pos] = dist[pos - 1];
    }
    if (pos >= kObsPeds) return;
    item[pos] = t, dist[pos] = d;
    count = std::min(count + 1, kObsPeds);
  }
};

// A pedestrian slot of the vector observation that holds no pedestrian ("none").
inline void WriteNoPedestrian(float* f) { f[0] = 1.0f, f[1] = 0.0f, f[2] = 0.0f, f[3] = -1.0f; }

// Not in the protocol (`sensor.memory`, steps 0: off). N > 0: a memory for the stand-offs with a
// pedestrian beside the robot, out of the 90 degree view. A pedestrian seen in the last N steps
// keeps competing for 3 memory slots at the place and heading it was last seen (as seen from
// the robot's pose now), its flag fading with the age a (steps since seen) as 1 - 2 a / (N + 1),
// so +1 is still "visible" and -1 "none". The slots are appended after the protocol's 26 floats,
// which stay as they are; in_slots writes them over the protocol's pedestrian slots instead (the
// first design, which changes the protocol's observation). The BatchEnv keeps the memory (the
// Sensor is stateless); a checkpoint records these settings and evaluation applies them.
struct PedMemoryConfig {
  int steps = 0;
  bool in_slots = false;
  template <class V>
  void Visit(V& v) {
    v.Field("steps", steps, Range{0, 1e6});
    v.Field("in_slots", in_slots);
  }
};

struct SensorConfig {
  double fov_deg = 90.0;
  double range_m = 5.0;
  int map_cells = 100;                 // N: both ego maps are N x N
  double map_resolution_m = 0.1;       // ego cell side
  int num_rays = 0;                    // 0: derived (DerivedNumRays), else this many
  double goal_dist_scale_m = 15.0;     // goal distance at which the observation saturates at +1
  double waypoint_dist_scale_m = 2.5;  // 5 waypoints x 0.5 m, as the reference
  double ped_dist_scale_m = 5.0;       // pedestrian distance scale; the range by default
  PedMemoryConfig memory;              // not in the protocol; off by default
  template <class V>
  void Visit(V& v) {
    v.Field("fov_deg", fov_deg, Range{1.0, 360.0});
    v.Field("range_m", range_m, Range{0.05, 100.0});
    v.Field("map_cells", map_cells, Range{2, 256});
    v.Field("map_resolution_m", map_resolution_m, Range{0.005, 10.0});
    v.Field("num_rays", num_rays, Range{0, kMaxRays});
    v.Field("goal_dist_scale_m", goal_dist_scale_m, Range{0.01, 1e6});
    v.Field("waypoint_dist_scale_m", waypoint_dist_scale_m, Range{0.01, 1e6});
    v.Field("ped_dist_scale_m", ped_dist_scale_m, Range{0.01, 1e6});
    v.Field("memory", memory);
    v.Moved("ped_memory_steps", "sensor.memory.steps");
    v.Moved("ped_memory_in_slots", "sensor.memory.in_slots");
  }
  // The first float of the memory slots: after the protocol's 26, or on its pedestrian slots.
  int MemoryOffset() const { return memory.in_slots ? kObsPedOffset : kVectorObsSize; }
  // Floats per vector observation: the protocol's 26, and the memory slots where they end past
  // them.
  int VectorSize() const {
    return memory.steps > 0 ? std::max(kVectorObsSize, MemoryOffset() + kObsPeds * kObsPedFields)
                            : kVectorObsSize;
  }
  // The smallest ray count whose neighbouring rays are at most one ego cell apart at range:
  // ceil(fov_rad * range / res) + 1 (80 for the defaults). A Sensor caps it at kMaxRays.
  int DerivedNumRays() const;
  int ResolvedNumRays() const { return num_rays > 0 ? num_rays : DerivedNumRays(); }
};

// Pedestrians as views into the crowd's structure-of-arrays state (no copy): entry i is
// x[i], y[i], ... for i < count. `radius` is required (metres); `active` may be null (all
// active); vx/vy may be null (heading 0). Only the first kMaxSensedPeds entries are sensed; the
// robot's own crowd slot must not be among them.
struct PedView {
  const float* x = nullptr;
  const float* y = nullptr;
  const float* vx = nullptr;
  const float* vy = nullptr;
  const float* radius = nullptr;
  const uint8_t* active = nullptr;
  int count = 0;
};

struct RobotPose {
  double x = 0, y = 0, yaw = 0;
};

// Where one ray stopped: its distance from the robot and what stopped it.
enum class RayStopKind : uint8_t { kRange = 0, kWorld = 1, kPedestrian = 2 };
struct RayStop {
  float dist_m = 0;  // the range, the distance to a pedestrian's disc, or to the first cell
                     // that is not free (an occupied or unknown world cell, or the grid's edge)
  RayStopKind kind = RayStopKind::kRange;
  int32_t world_cell = -1;  // kWorld: the world cell it stopped in (-1: the grid's edge);
                            // filled when SensorOutput::world_seen is given
};

// The value SensorOutput::world_seen gets on every free world cell a ray crossed.
inline constexpr uint8_t kWorldSeenFree = 1;

// Caller-owned outputs; any pointer may be null to skip that output.
struct SensorOutput {
  uint8_t* local_map = nullptr;  // N * N codes, layout above
  uint8_t* ped_map = nullptr;    // N * N, 1 on visible pedestrians' discs
  float* vector_obs = nullptr;   // kVectorObsSize floats
  float* ped_dist_m = nullptr;   // PedView::count floats: centre distance if visible, else +inf
  RayStop* rays = nullptr;       // num_rays() stops, in ray order (the map belief reads them)
  // World-grid-sized bytes: each free world cell a ray entered before its stop is set to
  // kWorldSeenFree, by the very traversal that decides where the ray stops.
  uint8_t* world_seen = nullptr;
};

struct SensorResult {
  uint64_t visible_mask = 0;  // bit i: pedestrian i is visible (its disc is hit by a ray)
  int num_visible = 0;
  // Centre-to-centre distance of the nearest visible pedestrian; +inf when none.
  float nearest_visible_dist_m = std::numeric_limits<float>::infinity();
  int nearest[kObsPeds] = {-1, -1, -1};  // the nearest visible pedestrians, nearest first
};

// Exact traversal of one ray through the world grid from (x, y) along `angle` (world, radians):
// the distance in metres at which it enters the first cell that is not free (outside the grid
// counts as occupied; 0 when it starts in one), or -1 when there is none within max_m. This is
// the traversal every sensor ray uses.
double CastRay(const OccupancyGrid& grid, double x, double y, double angle, double max_m);

class Sensor {
 public:
  explicit Sensor(const SensorConfig& config);

  // Renders one observation for a robot at `pose` on `grid`. `waypoints` are the next ones in
  // order (may be empty); `prev_action` holds 2 floats (null: zeros).
  SensorResult Sense(const OccupancyGrid& grid, const RobotPose& pose, const PedView& peds,
                     const Waypoint& goal, const Waypoint* waypoints, int num_waypoints,
                     const float* prev_action, const SensorOutput& out) const;

  // The goal and waypoint slots of the vector observation (v: its first float), as Sense
  // writes them; BatchEnv::SetWaypoints rewrites them when a replan changes the waypoints.
  void EncodeWaypoints(const RobotPose& pose, const Waypoint& goal, const Waypoint* waypoints,
                       int num_waypoints, float* v) const;

  // One pedestrian slot of the vector observation (kObsPedFields floats at f) for a pedestrian
  // at world (x, y) moving at (vx, vy), seen from `pose`, with `flag` (Sense writes +1).
  void EncodePedestrian(const RobotPose& pose, double x, double y, double vx, double vy, float flag,
                        float* f) const;

  const SensorConfig& config() const { return config_; }
  int num_rays() const { return num_rays_; }
  int map_cells() const { return n_; }
  // Ray r's unit direction in the world for a robot at yaw (cos, sin): the very direction
  // Sense traverses, so a second walk along it (the map belief's) visits the same cells.
  void RayDirection(int r, double cos_yaw, double sin_yaw, double* dx, double* dy) const {
    *dx = cos_yaw * ray_cos_[size_t(r)] - sin_yaw * ray_sin_[size_t(r)];
    *dy = sin_yaw * ray_cos_[size_t(r)] + cos_yaw * ray_sin_[size_t(r)];
  }

 private:
  SensorConfig config_;
  int n_ = 0;
  int num_rays_ = 0;
  double range_m_ = 0;
  double first_angle_ = 0, angle_step_ = 0;
  // Per ray: direction in the ego frame and its slice [ray_begin_[r], ray_begin_[r + 1]) of the
  // ego traversal: the ego cell indices in order and the distance (m) at which the ray leaves
  // each one.
  std::vector<double> ray_cos_, ray_sin_;
  std::vector<int32_t> ray_begin_;
  std::vector<uint16_t> ego_cell_;
  std::vector<float> ego_exit_m_;
};

}  // namespace socnav
