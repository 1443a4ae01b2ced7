#include "envs/sensor.h"

#include <gtest/gtest.h>

#include <cmath>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

namespace socnav {
namespace {

constexpr double kPi = std::numbers::pi;
constexpr int kN = 100;

// An open floor of `w` x `h` cells at 0.1 m, origin (0, 0).
OccupancyGrid Open(int w = 200, int h = 200) {
  return OccupancyGrid(w, h, 0.1, MapOrigin{}, Cell::kFree);
}

// Pedestrians as plain vectors, viewed like the crowd's arrays.
struct Peds {
  std::vector<float> x, y, vx, vy, radius;
  std::vector<uint8_t> active;
  void Add(double px, double py, double r = 0.3, double pvx = 0, double pvy = 0) {
    x.push_back(float(px));
    y.push_back(float(py));
    vx.push_back(float(pvx));
    vy.push_back(float(pvy));
    radius.push_back(float(r));
    active.push_back(1);
  }
  PedView View() const {
    return {x.data(), y.data(), vx.data(), vy.data(), radius.data(), active.data(), int(x.size())};
  }
};

// One observation with every output kept.
struct Obs {
  std::vector<uint8_t> local = std::vector<uint8_t>(kN * kN);
  std::vector<uint8_t> ped = std::vector<uint8_t>(kN * kN);
  std::vector<float> vec = std::vector<float>(kVectorObsSize);
  std::vector<float> dist;
  SensorResult result;
  uint8_t L(int row, int col) const { return local[row * kN + col]; }
};

Obs SenseAt(const Sensor& sensor, const OccupancyGrid& grid, RobotPose pose, const Peds& peds = {},
            Waypoint goal = {0, 0}, std::vector<Waypoint> wps = {},
            std::vector<float> act = {0, 0}) {
  Obs o;
  o.dist.resize(peds.x.size());
  o.result = sensor.Sense(grid, pose, peds.View(), goal, wps.data(), int(wps.size()), act.data(),
                          {o.local.data(), o.ped.data(), o.vec.data(), o.dist.data()});
  return o;
}

// Ego coordinates (m) of a cell centre.
double CenterX(int col) { return (col - kN / 2 + 0.5) * 0.1; }
double CenterY(int row) { return (row - kN / 2 + 0.5) * 0.1; }

// True when no point of ego cell (row, col) lies within `half_fov` of the heading.
bool CellOutsideCone(int row, int col, double half_fov) {
  const double x0 = (col - kN / 2) * 0.1, y0 = (row - kN / 2) * 0.1;
  if (x0 + 0.1 <= 0) return true;
  // The cone's edges are the rays at +-half_fov; a cell misses the cone when all its corners
  // lie strictly beyond the same edge.
  int above = 0, below = 0;
  for (double cx : {x0, x0 + 0.1})
    for (double cy : {y0, y0 + 0.1}) {
      above += -std::sin(half_fov) * cx + std::cos(half_fov) * cy > 1e-9;   // left of +edge
      below += std::sin(-half_fov) * cx - std::cos(-half_fov) * cy > 1e-9;  // right of -edge
    }
  return above == 4 || below == 4;
}

int CountCode(const std::vector<uint8_t>& m, uint8_t code) {
  int n = 0;
  for (uint8_t v : m) n += v == code;
  return n;
}

TEST(SensorConfigTest, DerivedRaysLeaveNoGapAtRange) {
  SensorConfig config;
  EXPECT_EQ(config.DerivedNumRays(), 80);
  const double step = (kPi / 2) / (config.DerivedNumRays() - 1);
  EXPECT_LT(step * config.range_m, config.map_resolution_m);
  config.num_rays = 135;
  EXPECT_EQ(Sensor(config).num_rays(), 135);
  EXPECT_EQ(kVectorObsSize, 26);
  EXPECT_EQ(VectorObsSize(), kVectorObsSize);
}

TEST(SensorConfigTest, ReadsFromYaml) {
  YAML::Node root = YAML::Load("fov_deg: 120\nnum_rays: 50\n");
  const auto config = ConfigFromYaml<SensorConfig>(root);
  EXPECT_EQ(config.fov_deg, 120);
  EXPECT_EQ(config.num_rays, 50);
  EXPECT_THROW(ConfigFromYaml<SensorConfig>(YAML::Load("fov: 120\n")), ConfigError);
}

// The textbook Amanatides-Woo traversal (one axis step at a time), as the oracle for CastRay.
double OracleCast(const OccupancyGrid& g, double x, double y, double angle, double max_m) {
  const double dx = std::cos(angle), dy = std::sin(angle), res = g.resolution();
  const double gx = (x - g.origin().x) / res, gy = (y - g.origin().y) / res;
  int cx = int(std::floor(gx)), cy = int(std::floor(gy));
  const int sx = dx > 0 ? 1 : -1, sy = dy > 0 ? 1 : -1;
  double tx = dx != 0 ? ((cx + (dx > 0)) - gx) / dx : INFINITY;
  double ty = dy != 0 ? ((cy + (dy > 0)) - gy) / dy : INFINITY;
  const double dtx = std::abs(1 / dx), dty = std::abs(1 / dy);
  double t = 0;
  while (t * res < max_m) {
    if (!g.IsFree(cx, cy)) return t * res;
    if (tx < ty) {
      t = tx, tx += dtx, cx += sx;
    } else {
      t = ty, ty += dty, cy += sy;
    }
  }
  return -1;
}

TEST(SensorTest, CastRayMatchesAmanatidesWoo) {
  OccupancyGrid grid(60, 45, 0.1, MapOrigin{-1.0, 2.0}, Cell::kFree);
  std::mt19937 rng(11);
  std::uniform_real_distribution<double> u(0, 1);
  for (int i = 0; i < grid.size(); ++i)
    if (u(rng) < 0.04) grid.mutable_cells()[i] = u(rng) < 0.5 ? Cell::kOccupied : Cell::kUnknown;
  int hits = 0, misses = 0;
  for (int k = 0; k < 20000; ++k) {
    const double x = -1.0 + 6.0 * u(rng), y = 2.0 + 4.5 * u(rng);
    const double angle = (2 * u(rng) - 1) * kPi, max_m = 3.0 * u(rng);
    const double want = OracleCast(grid, x, y, angle, max_m);
    const double got = CastRay(grid, x, y, angle, max_m);
    if (want < 0) {
      EXPECT_EQ(got, -1) << x << " " << y << " " << angle << " " << max_m;
      ++misses;
    } else {
      EXPECT_NEAR(got, want, 1e-7) << x << " " << y << " " << angle << " " << max_m;
      ++hits;
    }
  }
  EXPECT_GT(hits, 5000);
  EXPECT_GT(misses, 2000);
  // Axis-aligned and diagonal rays from cell corners, and a start outside the grid.
  EXPECT_NEAR(CastRay(Open(30, 30), 1.0, 1.0, 0.0, 5.0), 2.0, 1e-9);
  EXPECT_NEAR(CastRay(Open(30, 30), 1.0, 1.0, kPi, 5.0), 1.0, 1e-9);
  EXPECT_NEAR(CastRay(Open(30, 30), 1.0, 1.0, -kPi / 2, 5.0), 1.0, 1e-9);
  EXPECT_EQ(CastRay(Open(30, 30), 1.0, 1.0, 0.0, 1.5), -1);
  EXPECT_EQ(CastRay(Open(30, 30), -0.5, 1.0, 0.0, 5.0), 0);
}

// A wall 2 m ahead (world column 70, ego column 70): occupied exactly there, free before it
// inside the cone, unknown behind it and outside the cone.
TEST(SensorTest, WallAtKnownDistance) {
  OccupancyGrid grid = Open();
  for (int cy = 0; cy < grid.height(); ++cy) grid.set(70, cy, Cell::kOccupied);
  const Sensor sensor(SensorConfig{});
  const Obs o = SenseAt(sensor, grid, {5.0, 10.0, 0.0});
  for (int row = 0; row < kN; ++row) {
    for (int col = 0; col < kN; ++col) {
      const uint8_t v = o.L(row, col);
      SCOPED_TRACE(testing::Message() << "row " << row << " col " << col);
      if (col > 70 || col < 50) {
        EXPECT_EQ(v, kEgoUnknown);
      }
      if (col == 70 && row >= 30 && row < 70) {
        EXPECT_EQ(v, kEgoOccupied);
      }
      if (v == kEgoOccupied) {
        EXPECT_EQ(col, 70);
      }
      if (col < 70 && CellOutsideCone(row, col, kPi / 4)) {
        EXPECT_EQ(v, kEgoUnknown);
      }
      const double angle = std::atan2(CenterY(row), CenterX(col));
      if (col >= 50 && col < 70 && std::abs(angle) < kPi / 4 - 0.02) {
        EXPECT_EQ(v, kEgoFree);
      }
    }
  }
}

// The same wall on a finer world grid (0.05 m): the ego map does not depend on it.
TEST(SensorTest, WallOnFinerWorldGrid) {
  OccupancyGrid grid(400, 400, 0.05, MapOrigin{}, Cell::kFree);
  for (int cy = 0; cy < grid.height(); ++cy) grid.set(140, cy, Cell::kOccupied);  // x = 7.0 m
  const Sensor sensor(SensorConfig{});
  const Obs o = SenseAt(sensor, grid, {5.0, 10.0, 0.0});
  for (int row = 30; row < 70; ++row) EXPECT_EQ(o.L(row, 70), kEgoOccupied) << row;
  for (int row = 0; row < kN; ++row)
    for (int col = 0; col < kN; ++col)
      if (o.L(row, col) == kEgoOccupied) {
        EXPECT_EQ(col, 70);
      }
}

// Unknown world cells and the grid's edge stop rays like walls.
TEST(SensorTest, UnknownAndOutsideCountAsOccupied) {
  OccupancyGrid grid = Open(80, 200);  // the grid ends at x = 8.0 m
  for (int cy = 0; cy < grid.height(); ++cy) grid.set(60, cy, Cell::kUnknown);  // x = 6.0 m
  const Sensor sensor(SensorConfig{});
  const Obs wall = SenseAt(sensor, grid, {5.0, 10.0, 0.0});
  for (int row = 45; row < 55; ++row) EXPECT_EQ(wall.L(row, 60), kEgoOccupied) << row;
  const Obs edge = SenseAt(sensor, Open(80, 200), {5.0, 10.0, 0.0});
  for (int row = 30; row < 70; ++row) EXPECT_EQ(edge.L(row, 80), kEgoOccupied) << row;
  EXPECT_EQ(edge.L(50, 81), kEgoUnknown);
}

TEST(SensorTest, PedestrianBehindWallIsInvisible) {
  OccupancyGrid grid = Open();
  for (int cy = 0; cy < grid.height(); ++cy) grid.set(70, cy, Cell::kOccupied);
  Peds peds;
  peds.Add(8.0, 10.0);  // 3 m ahead, the wall at 2 m
  const Sensor sensor(SensorConfig{});
  const Obs o = SenseAt(sensor, grid, {5.0, 10.0, 0.0}, peds, {9, 10});
  EXPECT_EQ(o.result.visible_mask, 0u);
  EXPECT_EQ(o.result.num_visible, 0);
  EXPECT_TRUE(std::isinf(o.result.nearest_visible_dist_m));
  EXPECT_TRUE(std::isinf(o.dist[0]));
  EXPECT_EQ(CountCode(o.ped, 1), 0);
  for (int j = 0; j < kObsPeds; ++j) {
    const float* f = &o.vec[kObsPedOffset + kObsPedFields * j];
    EXPECT_EQ(f[0], 1.0f);
    EXPECT_EQ(f[1], 0.0f);
    EXPECT_EQ(f[2], 0.0f);
    EXPECT_EQ(f[3], -1.0f);
  }
}

// A pedestrian ahead and to the left is visible and drawn as a disc at its ego position, for
// an unrotated and a rotated robot.
TEST(SensorTest, PedestrianInFrontIsDrawnAtItsEgoPosition) {
  const OccupancyGrid grid = Open();
  const Sensor sensor(SensorConfig{});
  for (double yaw : {0.0, 0.7, -2.5}) {
    SCOPED_TRACE(yaw);
    const double ex = 2.0, ey = 0.5, r = 0.3;  // ego position of the pedestrian
    const double px = 10.0, py = 10.0;
    Peds peds;
    peds.Add(10.0, 10.0);  // a pedestrian behind the robot: invisible
    peds.Add(px + std::cos(yaw) * ex - std::sin(yaw) * ey,
             py + std::sin(yaw) * ex + std::cos(yaw) * ey, r, -std::sin(yaw) * 1.0,
             std::cos(yaw) * 1.0);  // walking to the robot's left
    peds.x[0] = float(px - 3 * std::cos(yaw));
    peds.y[0] = float(py - 3 * std::sin(yaw));
    const Obs o = SenseAt(sensor, grid, {px, py, yaw}, peds, {px, py});
    EXPECT_EQ(o.result.visible_mask, 2u);
    EXPECT_EQ(o.result.num_visible, 1);
    EXPECT_EQ(o.result.nearest[0], 1);
    EXPECT_EQ(o.result.nearest[1], -1);
    EXPECT_NEAR(o.result.nearest_visible_dist_m, std::hypot(ex, ey), 1e-5);
    EXPECT_NEAR(o.dist[1], std::hypot(ex, ey), 1e-5);
    EXPECT_TRUE(std::isinf(o.dist[0]));
    // The disc: cells whose centre is within r of (ex, ey), allowing float32 positions.
    int wrong = 0;
    for (int row = 0; row < kN; ++row)
      for (int col = 0; col < kN; ++col) {
        const double d = std::hypot(CenterX(col) - ex, CenterY(row) - ey);
        if (std::abs(d - r) < 1e-4) continue;
        wrong += o.ped[row * kN + col] != (d < r ? 1 : 0);
      }
    EXPECT_EQ(wrong, 0);
    EXPECT_GT(CountCode(o.ped, 1), 20);
    const float* f = &o.vec[kObsPedOffset];
    EXPECT_NEAR(f[0], 2 * std::hypot(ex, ey) / 5.0 - 1, 1e-5);
    EXPECT_NEAR(f[1], std::atan2(ey, ex) / kPi, 1e-5);
    EXPECT_GT(f[1], 0);
    EXPECT_NEAR(f[2], 0.5, 1e-5);  // heading +90 degrees relative to the robot
    EXPECT_EQ(f[3], 1.0f);
    EXPECT_EQ(o.vec[kObsPedOffset + kObsPedFields + 3], -1.0f);
  }
}

// Outside the 90 degree cone nothing is seen: a pedestrian 60 degrees off the heading and every
// ego cell that does not meet the cone.
TEST(SensorTest, NothingVisibleOutsideFieldOfView) {
  const OccupancyGrid grid = Open();
  const Sensor sensor(SensorConfig{});
  Peds peds;
  for (double a : {60.0, -60.0, 100.0, 180.0}) {
    const double rad = a * kPi / 180;
    peds.Add(10 + 2.0 * std::cos(rad + 0.4), 10 + 2.0 * std::sin(rad + 0.4), 0.3);
  }
  const Obs o = SenseAt(sensor, grid, {10.0, 10.0, 0.4}, peds);
  EXPECT_EQ(o.result.visible_mask, 0u);
  EXPECT_EQ(CountCode(o.ped, 1), 0);
  int seen_outside = 0;
  const Obs yaw0 = SenseAt(sensor, grid, {10.0, 10.0, 0.0});
  for (int row = 0; row < kN; ++row)
    for (int col = 0; col < kN; ++col)
      if (CellOutsideCone(row, col, kPi / 4)) seen_outside += yaw0.L(row, col) != kEgoUnknown;
  EXPECT_EQ(seen_outside, 0);
}

// In open space every ego cell whose centre is in the cone and within range minus a cell is
// seen, for any yaw and sub-cell position; nothing beyond the range is.
TEST(SensorTest, NoGapsAtRange) {
  const OccupancyGrid grid = Open();
  const Sensor sensor(SensorConfig{});
  for (double yaw : {0.0, 0.3, kPi / 4, 1.234, -2.9}) {
    for (double off : {0.0, 0.037}) {
      SCOPED_TRACE(testing::Message() << "yaw " << yaw << " off " << off);
      const Obs o = SenseAt(sensor, grid, {10.0 + off, 10.0 - off, yaw});
      int gaps = 0, beyond = 0;
      for (int row = 0; row < kN; ++row)
        for (int col = 0; col < kN; ++col) {
          const double x = CenterX(col), y = CenterY(row), d = std::hypot(x, y);
          const bool in_cone = std::abs(std::atan2(y, x)) <= kPi / 4;
          if (in_cone && d <= 4.9) gaps += o.L(row, col) != kEgoFree;
          if (d > 5.0 + 0.08) beyond += o.L(row, col) != kEgoUnknown;
        }
      EXPECT_EQ(gaps, 0);
      EXPECT_EQ(beyond, 0);
      EXPECT_EQ(CountCode(o.local, kEgoOccupied), 0);
    }
  }
}

// A near pedestrian hides one behind it.
TEST(SensorTest, PedestrianOccludesPedestrian) {
  const OccupancyGrid grid = Open();
  const Sensor sensor(SensorConfig{});
  Peds peds;
  peds.Add(14.0, 10.0);  // 4 m ahead, hidden
  peds.Add(12.0, 10.0);  // 2 m ahead
  peds.Add(12.0, 11.5);  // 2.5 m away, to the left, visible
  const Obs o = SenseAt(sensor, grid, {10.0, 10.0, 0.0}, peds);
  EXPECT_EQ(o.result.visible_mask, 6u);
  EXPECT_EQ(o.result.nearest[0], 1);
  EXPECT_EQ(o.result.nearest[1], 2);
  EXPECT_NEAR(o.result.nearest_visible_dist_m, 2.0, 1e-6);
  // The hidden one is not drawn: nothing near ego (4, 0).
  for (int row = 45; row < 55; ++row)
    for (int col = 88; col < 94; ++col) EXPECT_EQ(o.ped[row * kN + col], 0);
  // The cells behind the near one, on the axis, are unknown.
  EXPECT_EQ(o.L(50, 80), kEgoUnknown);
  EXPECT_EQ(o.L(50, 65), kEgoFree);
  // Inactive pedestrians are not seen and do not occlude.
  peds.active[1] = 0;
  const Obs o2 = SenseAt(sensor, grid, {10.0, 10.0, 0.0}, peds);
  EXPECT_EQ(o2.result.visible_mask, 5u);
}

// A robot inside a pedestrian's disc sees it (and nothing else).
TEST(SensorTest, RobotInsidePedestrianSeesIt) {
  const Sensor sensor(SensorConfig{});
  Peds peds;
  peds.Add(10.1, 10.0);
  const Obs o = SenseAt(sensor, Open(), {10.0, 10.0, 0.0}, peds);
  EXPECT_EQ(o.result.visible_mask, 1u);
}

// Rotating the world and the robot by 90 degrees together gives the same ego maps.
OccupancyGrid Rotate90(const OccupancyGrid& g) {
  // World (x, y) -> (-y, x): cell (cx, cy) -> (H - 1 - cy, cx), origin (-H res, 0).
  OccupancyGrid out(g.height(), g.width(), g.resolution(),
                    MapOrigin{-g.origin().y - g.height() * g.resolution(), g.origin().x});
  for (int cy = 0; cy < g.height(); ++cy)
    for (int cx = 0; cx < g.width(); ++cx) out.set(g.height() - 1 - cy, cx, g.at(cx, cy));
  return out;
}

TEST(SensorTest, RotationConsistency) {
  // Rooms: random wall segments and boxes on an open floor.
  OccupancyGrid grid = Open(160, 140);
  std::mt19937 rng(7);
  std::uniform_int_distribution<int> ux(0, 159), uy(0, 139), len(5, 40);
  for (int k = 0; k < 25; ++k) {
    const int x = ux(rng), y = uy(rng), l = len(rng);
    for (int i = 0; i < l; ++i) {
      if (k % 2) {
        if (x + i < 160) grid.set(x + i, y, Cell::kOccupied);
      } else if (y + i < 140) {
        grid.set(x, y + i, Cell::kOccupied);
      }
    }
  }
  for (int cx = 70; cx < 90; ++cx) grid.set(cx, 70, Cell::kFree);  // keep the robot's spot clear
  Peds peds;
  peds.Add(9.1, 7.6, 0.3, 0.5, 0.2);
  peds.Add(10.3, 5.2, 0.25, -0.4, 0.1);
  peds.Add(6.0, 9.5, 0.3);
  const Sensor sensor(SensorConfig{});
  RobotPose pose{7.53, 7.01, 0.31};
  Waypoint goal{12, 3};
  const Obs base = SenseAt(sensor, grid, pose, peds, goal);
  ASSERT_GT(CountCode(base.local, kEgoOccupied), 20);
  OccupancyGrid g = grid;
  Peds p = peds;
  for (int turn = 1; turn <= 3; ++turn) {
    SCOPED_TRACE(turn);
    g = Rotate90(g);
    pose = {-pose.y, pose.x, pose.yaw + kPi / 2};
    goal = {-goal.y, goal.x};
    for (size_t i = 0; i < p.x.size(); ++i) {
      p.x[i] = -std::exchange(p.y[i], p.x[i]);
      p.vx[i] = -std::exchange(p.vy[i], p.vx[i]);
    }
    const Obs o = SenseAt(sensor, g, pose, p, goal);
    int local_diff = 0, ped_diff = 0;
    for (int i = 0; i < kN * kN; ++i) {
      local_diff += o.local[i] != base.local[i];
      ped_diff += o.ped[i] != base.ped[i];
    }
    EXPECT_LE(local_diff, 5);  // boundary cells where rounding may pick the other side
    EXPECT_LE(ped_diff, 2);
    EXPECT_EQ(o.result.visible_mask, base.result.visible_mask);
    for (int k = 0; k < kVectorObsSize; ++k) EXPECT_NEAR(o.vec[k], base.vec[k], 2e-5) << k;
  }
}

TEST(SensorTest, VectorObservation) {
  const OccupancyGrid grid = Open();
  const Sensor sensor(SensorConfig{});
  // The goal 7.5 m to the robot's left: distance 0 (half of 15 m), bearing +0.5.
  const RobotPose pose{10.0, 10.0, 0.0};
  Obs o = SenseAt(sensor, grid, pose, {}, {10.0, 17.5}, {}, {0.3f, -2.0f});
  EXPECT_NEAR(o.vec[0], 0.0, 1e-6);
  EXPECT_NEAR(o.vec[1], 0.5, 1e-6);
  // No waypoints: all five are the goal (distance saturates at 2.5 m).
  for (int k = 0; k < kObsWaypoints; ++k) {
    EXPECT_EQ(o.vec[kObsWaypointOffset + 2 * k], 1.0f);
    EXPECT_NEAR(o.vec[kObsWaypointOffset + 2 * k + 1], 0.5, 1e-6);
  }
  EXPECT_FLOAT_EQ(o.vec[kObsPrevActionOffset], 0.3f);
  EXPECT_EQ(o.vec[kObsPrevActionOffset + 1], -1.0f);
  // Two waypoints, to the right: the second repeats; bearings negative.
  o = SenseAt(sensor, grid, pose, {}, {20, 10}, {{10.5, 9.5}, {11.0, 9.0}}, {std::nanf(""), 0.5f});
  EXPECT_NEAR(o.vec[2], 2 * std::hypot(0.5, 0.5) / 2.5 - 1, 1e-6);
  EXPECT_NEAR(o.vec[3], -0.25, 1e-6);
  for (int k = 1; k < kObsWaypoints; ++k) {
    EXPECT_NEAR(o.vec[kObsWaypointOffset + 2 * k], 2 * std::hypot(1.0, 1.0) / 2.5 - 1, 1e-6);
    EXPECT_NEAR(o.vec[kObsWaypointOffset + 2 * k + 1], -0.25, 1e-6);
  }
  EXPECT_NEAR(o.vec[1], 0.0, 1e-9);
  EXPECT_EQ(o.vec[kObsPrevActionOffset], 0.0f);  // NaN reads as 0
  // Random scenes: every value in [-1, 1]; visible pedestrians sorted nearest first.
  std::mt19937 rng(3);
  std::uniform_real_distribution<double> u(0.0, 20.0), ua(-kPi, kPi), uv(-1.5, 1.5);
  for (int trial = 0; trial < 50; ++trial) {
    Peds peds;
    for (int i = 0; i < 8; ++i) peds.Add(10 + uv(rng) * 3, 10 + uv(rng) * 3, 0.3, uv(rng), uv(rng));
    std::vector<Waypoint> wps;
    for (int i = 0; i < trial % 7; ++i) wps.push_back({u(rng), u(rng)});
    const Obs r = SenseAt(sensor, grid, {10, 10, ua(rng)}, peds, {u(rng), u(rng)}, wps,
                          {float(uv(rng)), float(uv(rng))});
    for (float v : r.vec) {
      EXPECT_GE(v, -1.0f);
      EXPECT_LE(v, 1.0f);
    }
    for (int j = 1; j < kObsPeds; ++j)
      if (r.result.nearest[j] >= 0) {
        EXPECT_LE(r.dist[r.result.nearest[j - 1]], r.dist[r.result.nearest[j]]);
      }
    int visible = 0;
    for (size_t i = 0; i < peds.x.size(); ++i) visible += r.result.visible_mask >> i & 1;
    EXPECT_EQ(visible, r.result.num_visible);
  }
}

// Null outputs are skipped; visibility is still computed.
TEST(SensorTest, OutputsAreOptional) {
  const Sensor sensor(SensorConfig{});
  Peds peds;
  peds.Add(12.0, 10.0);
  const SensorResult r =
      sensor.Sense(Open(), {10, 10, 0}, peds.View(), {15, 10}, nullptr, 0, nullptr, SensorOutput{});
  EXPECT_EQ(r.visible_mask, 1u);
  EXPECT_NEAR(r.nearest_visible_dist_m, 2.0, 1e-6);
}

}  // namespace
}  // namespace socnav
