#pragma once
// What the robot knows of the map (global.map_knowledge: observed): a belief grid over the
// world grid's cells, unknown at the start of an episode and filled in by the robot's own rays.
//
//   MapBelief belief;
//   belief.Reset(map, unknown_cost);        // every cell unknown
//   SensorOutput out;  out.world_seen = belief.seen();  out.rays = rays;
//   sensor.Sense(map.grid, pose, ..., out);  // the rays mark the free cells they cross
//   belief.Observe(map.grid, rays, sensor.num_rays());  // and the cells they stopped in
//   belief.FillCost(&cost);  planner.Plan(cost, ...);
//
// Codes: kBeliefUnknown (no ray has entered the cell), kBeliefFree (a ray crossed it),
// kBeliefOccupied (a ray stopped in it on an occupied world cell). A ray that stops on an
// unknown world cell (a ROS map's unexplored space) leaves it unknown, since nothing was seen
// there, but marks it opaque: the sensor reports it as an obstacle, so the planners avoid it. The
// free cells are marked by the sensor's own traversal of each ray (SensorOutput::world_seen), up to
// where that ray stopped: the range, a pedestrian's disc (the floor before it was seen), or the
// first cell that is not free. So the belief only ever marks cells a ray reached, and it agrees
// with the true map wherever it is known.
//
// The planners' costs follow the PlanningMap's: kBlocked within the map's inflation radius of a
// seen-occupied cell, 1 on seen-free cells and 1 + unknown_cost on unknown ones (optimistic: an
// unseen cell is assumed free, at a price), plus the blurred prior's cost where there is one. The
// blocked band is kept as a bit per cell, stamped once when its wall is first seen (it only grows);
// FillCost writes the float grid on demand, when a plan needs it.
//
// Cost per step: the OR per crossed cell inside the sensor's walk, and a disc stamp per newly
// seen occupied cell. No allocation after the first Reset on the largest map.
#include <cstdint>
#include <vector>

#include "envs/astar.h"
#include "envs/episode.h"
#include "envs/sensor.h"

namespace socnav {

inline constexpr uint8_t kBeliefUnknown = 0;
inline constexpr uint8_t kBeliefFree = kWorldSeenFree;
static_assert(kBeliefFree == 1);
inline constexpr uint8_t kBeliefOccupied = 2;
inline constexpr uint8_t kBeliefBlocked = 4;  // within the inflation radius of a seen wall
inline constexpr uint8_t kBeliefOpaque = 8;   // a ray stopped on it: an unknown world cell

class MapBelief {
 public:
  // Every cell unknown, sized to `map`'s grid (buffers reused when they are large enough).
  void Reset(const PlanningMap& map, double unknown_cost);
  // The same for a bare grid, with the inflation radius of its planning map.
  void Reset(const OccupancyGrid& grid, double inflation_radius_m, double unknown_cost);
  // global.observed_prior blurred (after Reset): unseen cells cost `cost` more times the share
  // of non-free world cells in their block of block_m square (see GlobalPlannerConfig).
  void SetBlurredPrior(const OccupancyGrid& grid, double block_m, double cost);
  // For SensorOutput::world_seen: the sensor marks the free cells its rays cross.
  uint8_t* seen() { return seen_.data(); }
  // Marks the cells where the rays of the same observation stopped on the world.
  void Observe(const OccupancyGrid& grid, const RayStop* rays, int num_rays);

  int width() const { return width_; }
  int height() const { return height_; }
  // kBeliefUnknown, kBeliefFree or kBeliefOccupied.
  uint8_t code(int index) const {
    return (bits_[size_t(index)] & kBeliefOccupied) ? kBeliefOccupied : seen_[size_t(index)];
  }
  bool blocked(int index) const { return (bits_[size_t(index)] & kBeliefBlocked) != 0; }
  // A ray stopped in the cell: seen occupied, or opaque.
  bool stopped_ray(int index) const {
    return (bits_[size_t(index)] & (kBeliefOccupied | kBeliefOpaque)) != 0;
  }
  // The planners' cost grid (see above), written into `out` (its buffer reused).
  void FillCost(CostGrid* out) const;
  // Cells that became blocked (a new wall or its inflation band) in the last Observe.
  int newly_blocked() const { return newly_blocked_; }
  // Cells known free or occupied (a pass over the grid).
  int64_t KnownCells() const;

 private:
  void MarkStop(int32_t index, uint8_t bit);
  int width_ = 0, height_ = 0;
  std::vector<uint8_t> seen_;  // kBeliefFree where a ray crossed (the sensor's plain stores)
  std::vector<uint8_t> bits_;  // kBeliefOccupied | kBeliefBlocked | kBeliefOpaque
  std::vector<float> prior_;   // unseen cells' cost (blurred prior), empty without a prior
  std::vector<int32_t> disc_dx_, disc_dy_;  // the inflation disc's cell offsets
  float unknown_cost_ = 2.0f;
  int newly_blocked_ = 0;
};

// True when the polyline from (x, y) through `waypoints` crosses a cell the belief has seen
// occupied, or a waypoint lies on a blocked cell: the path that was planned no longer holds.
// The polyline is sampled every quarter cell; the inflation band alone does not count between
// waypoints, since a chord between two waypoints may cut a corner of it.
bool PathBlocked(const MapBelief& belief, const OccupancyGrid& grid, double x, double y,
                 const Waypoint* waypoints, int count);

}  // namespace socnav
