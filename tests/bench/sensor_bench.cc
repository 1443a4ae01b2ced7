// One full observation (both ego maps and the vector part) per iteration, on indoor maps with
// pedestrians near the robot:
//   build/tests/bench_kernels --benchmark_filter=Sense
#include <benchmark/benchmark.h>

#include <cmath>
#include <cstdint>
#include <filesystem>
#include <map>
#include <random>
#include <string>
#include <vector>

#include "envs/grid_ops.h"
#include "envs/map_belief.h"
#include "envs/map_loaders.h"
#include "envs/sensor.h"

namespace socnav {
namespace {

// Robot poses and pedestrians sampled on a map's free space (0.3 m clearance), cycled through
// so that each iteration looks at a different scene.
struct Scenes {
  OccupancyGrid grid;
  std::vector<RobotPose> poses;
  std::vector<float> x, y, vx, vy, radius;
  std::vector<uint8_t> active;
  int peds = 0;
};

Scenes MakeScenes(OccupancyGrid grid, int peds, int count = 512) {
  Scenes s;
  s.grid = std::move(grid);
  s.peds = peds;
  const std::vector<uint8_t> free = InflatedFreeMask(s.grid, 0.3);
  std::vector<int> cells;
  for (int i = 0; i < s.grid.size(); ++i)
    if (free[i]) cells.push_back(i);
  std::mt19937 rng(1);
  std::uniform_int_distribution<size_t> pick(0, cells.size() - 1);
  std::uniform_real_distribution<double> angle(-3.14159, 3.14159), off(-2.5, 2.5);
  auto centre = [&](int i, double* x, double* y) {
    *x = s.grid.CellCenterX(i % s.grid.width());
    *y = s.grid.CellCenterY(i / s.grid.width());
  };
  for (int k = 0; k < count; ++k) {
    double rx, ry;
    centre(cells[pick(rng)], &rx, &ry);
    s.poses.push_back({rx, ry, angle(rng)});
    // Pedestrians on free cells within a few metres, mostly ahead of and around the robot.
    for (int i = 0; i < peds; ++i) {
      double px = rx, py = ry;
      for (int tries = 0; tries < 100; ++tries) {
        const double cx = rx + off(rng) + 2.0 * std::cos(s.poses.back().yaw);
        const double cy = ry + off(rng) + 2.0 * std::sin(s.poses.back().yaw);
        int gx, gy;
        if (s.grid.WorldToCell(cx, cy, &gx, &gy) && free[s.grid.Index(gx, gy)]) {
          px = cx, py = cy;
          break;
        }
      }
      s.x.push_back(float(px));
      s.y.push_back(float(py));
      s.vx.push_back(float(0.5 * std::cos(angle(rng))));
      s.vy.push_back(float(0.5 * std::sin(angle(rng))));
      s.radius.push_back(0.3f);
      s.active.push_back(1);
    }
  }
  return s;
}

// belief: also a map belief (global.map_knowledge observed) marked by the rays, as the env does.
void RunSense(benchmark::State& state, const Scenes& s, bool maps = true, bool belief = false) {
  const Sensor sensor(SensorConfig{});
  MapBelief map_belief;
  std::vector<RayStop> rays(size_t(sensor.num_rays()));
  if (belief) map_belief.Reset(s.grid, 0.25, 0.25);
  const int n = sensor.map_cells();
  std::vector<uint8_t> local(n * n), ped(n * n);
  std::vector<float> vec(kVectorObsSize);
  const Waypoint goal{s.poses[0].x + 3, s.poses[0].y};
  const Waypoint wps[3] = {{goal.x - 2, goal.y}, {goal.x - 1.5, goal.y}, {goal.x - 1, goal.y}};
  const float act[2] = {0.5f, -0.2f};
  size_t k = 0;
  int64_t visible = 0;
  for (auto _ : state) {
    const size_t i = k++ % s.poses.size();
    const size_t p0 = i * s.peds;
    const PedView view{s.x.data() + p0,
                       s.y.data() + p0,
                       s.vx.data() + p0,
                       s.vy.data() + p0,
                       s.radius.data() + p0,
                       s.active.data() + p0,
                       s.peds};
    SensorOutput out{maps ? local.data() : nullptr, maps ? ped.data() : nullptr, vec.data(),
                     nullptr};
    if (belief) out.rays = rays.data(), out.world_seen = map_belief.seen();
    const SensorResult r = sensor.Sense(s.grid, s.poses[i], view, goal, wps, 3, act, out);
    if (belief) map_belief.Observe(s.grid, rays.data(), sensor.num_rays());
    visible += r.num_visible;
    benchmark::DoNotOptimize(local.data());
    benchmark::DoNotOptimize(ped.data());
    benchmark::ClobberMemory();
  }
  state.counters["rays"] = sensor.num_rays();
  state.counters["visible_peds"] = benchmark::Counter(double(visible) / double(state.iterations()));
  state.counters["obs_per_s"] =
      benchmark::Counter(double(state.iterations()), benchmark::Counter::kIsRate);
}

void BM_SenseProcPlan(benchmark::State& state) {
  // One scene set per pedestrian count, built once.
  static std::map<int, Scenes> sets;
  const int peds = int(state.range(0));
  if (!sets.count(peds)) sets.emplace(peds, MakeScenes(LoadMap("proc:1", ""), peds));
  RunSense(state, sets.at(peds));
}
BENCHMARK(BM_SenseProcPlan)->Arg(0)->Arg(5)->Arg(10)->Unit(benchmark::kMicrosecond);

void BM_SenseIgibson(benchmark::State& state) {
  static const std::filesystem::path dir = ResolveMapsDir("");
  if (!std::filesystem::exists(dir / "Beechwood_0.png")) {
    state.SkipWithError("no iGibson maps");
    return;
  }
  static const Scenes s = MakeScenes(LoadMap("Beechwood_0", dir), 5);
  RunSense(state, s);
}
BENCHMARK(BM_SenseIgibson)->Unit(benchmark::kMicrosecond);

// The same observations with the map belief marked (issue 31: a few us at most on top).
void BM_SenseIgibsonObserved(benchmark::State& state) {
  static const std::filesystem::path dir = ResolveMapsDir("");
  if (!std::filesystem::exists(dir / "Beechwood_0.png")) {
    state.SkipWithError("no iGibson maps");
    return;
  }
  static const Scenes s = MakeScenes(LoadMap("Beechwood_0", dir), 5);
  RunSense(state, s, true, true);
}
BENCHMARK(BM_SenseIgibsonObserved)->Unit(benchmark::kMicrosecond);

// Visibility and the vector part only (no ego maps): what the world traversal costs.
void BM_SenseVisibilityOnly(benchmark::State& state) {
  static const Scenes s = MakeScenes(LoadMap("proc:1", ""), 5);
  RunSense(state, s, false);
}
BENCHMARK(BM_SenseVisibilityOnly)->Unit(benchmark::kMicrosecond);

// The worst case: open floor, every ray runs to the full range.
void BM_SenseOpen(benchmark::State& state) {
  static const Scenes s = MakeScenes(OccupancyGrid(300, 300, 0.1, MapOrigin{}, Cell::kFree), 5);
  RunSense(state, s);
}
BENCHMARK(BM_SenseOpen)->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace socnav
