// The batched ORCA step on many envs of an indoor map, one core. Counters: time per agent-agent
// neighbour pair (the target: <= 60 ns), per neighbour of either kind (agents and wall
// segments), and per env step.
//   build/tests/bench_kernels --benchmark_filter=Orca
#include <benchmark/benchmark.h>

#include <cmath>
#include <memory>
#include <vector>

#include "core/rng.h"
#include "envs/grid.h"
#include "envs/obstacles.h"
#include "envs/orca.h"

namespace socnav {
namespace {

// A 24 x 24 m plan: a 4 x 4 grid of 6 m rooms with 0.2 m walls, a 1.2 m doorway in every wall,
// and a furniture block in most rooms.
OccupancyGrid MakeIndoorMap() {
  const int n = 240;
  OccupancyGrid g(n, n, 0.1, MapOrigin{-12.0, -12.0, 0.0}, Cell::kFree);
  Rng rng(4);
  for (int cy = 0; cy < n; ++cy) {
    for (int cx = 0; cx < n; ++cx) {
      const bool wall_x = cx % 60 < 2 || cx >= n - 2, wall_y = cy % 60 < 2 || cy >= n - 2;
      const bool door_x = cy % 60 >= 24 && cy % 60 < 36 && cx > 2 && cx < n - 2;
      const bool door_y = cx % 60 >= 24 && cx % 60 < 36 && cy > 2 && cy < n - 2;
      if ((wall_x && !door_x) || (wall_y && !door_y)) g.set(cx, cy, Cell::kOccupied);
    }
  }
  for (int room = 0; room < 16; ++room) {
    if (rng.Below(4) == 0) continue;
    const int x0 = (room % 4) * 60 + 10 + rng.Int(0, 25),
              y0 = (room / 4) * 60 + 10 + rng.Int(0, 25);
    const int w = rng.Int(5, 15), h = rng.Int(5, 15);
    for (int cy = y0; cy < y0 + h; ++cy)
      for (int cx = x0; cx < x0 + w; ++cx) g.set(cx, cy, Cell::kOccupied);
  }
  return g;
}

// Free cell centres at least 0.6 m (in each axis) from any wall.
std::vector<Point2f> SpawnPoints(const OccupancyGrid& g) {
  std::vector<Point2f> pts;
  for (int cy = 0; cy < g.height(); cy += 3)
    for (int cx = 0; cx < g.width(); cx += 3) {
      bool ok = true;
      for (int dy = -6; dy <= 6 && ok; ++dy)
        for (int dx = -6; dx <= 6 && ok; ++dx) ok = g.IsFree(cx + dx, cy + dy);
      if (ok) pts.push_back({float(g.CellCenterX(cx)), float(g.CellCenterY(cy))});
    }
  return pts;
}

void BM_OrcaStep(benchmark::State& state) {
  const int peds = int(state.range(0));
  const bool walls = state.range(1) != 0;
  const int num_envs = 256;
  OrcaConfig cfg;
  const OccupancyGrid grid = MakeIndoorMap();
  ObstacleSetTable table;
  table.Add(std::make_shared<ObstacleSet>(BuildObstacleSetFromGrid(grid, OrcaObstacleReach(cfg))));
  const std::vector<Point2f> spawn = SpawnPoints(grid);
  CrowdState crowd(num_envs, 16);
  OrcaWorkspace workspace(table, crowd, 1);
  std::vector<float> gx(crowd.px.size()), gy(crowd.px.size());
  Rng rng(1);
  // Each env: a cluster of pedestrians in one room (plus the robot, driven externally), with
  // goals in the same or a neighbouring room, so neighbours and walls are both in play.
  for (int e = 0; e < num_envs; ++e) {
    crowd.obstacle_set[e] = walls ? 0 : -1;
    const Point2f centre = spawn[rng.Below(spawn.size())];
    for (int i = 0; i <= peds; ++i) {
      Point2f p;
      do {
        p = spawn[rng.Below(spawn.size())];
      } while (std::hypot(p.x - centre.x, p.y - centre.y) > 4.0f);
      crowd.SetAgent(cfg, e, i, p.x, p.y);
      const Point2f g = spawn[rng.Below(spawn.size())];
      gx[crowd.Slot(e, i)] = g.x;
      gy[crowd.Slot(e, i)] = g.y;
    }
    crowd.external[crowd.Slot(e, 0)] = 1;
  }
  // Warm up into a moving crowd before timing.
  auto set_prefs = [&] {
    for (int e = 0; e < num_envs; ++e)
      for (int i = 1; i <= peds; ++i) {
        const int s = crowd.Slot(e, i);
        float dx = gx[s] - crowd.px[s], dy = gy[s] - crowd.py[s];
        const float len = std::sqrt(dx * dx + dy * dy);
        if (len < 0.3f) {
          const Point2f g = spawn[rng.Below(spawn.size())];
          gx[s] = g.x, gy[s] = g.y;
        }
        const float k = len > 0.5f ? 0.5f / len : 1.0f;
        crowd.pref_vx[s] = dx * k;
        crowd.pref_vy[s] = dy * k;
      }
  };
  for (int w = 0; w < 50; ++w) {
    set_prefs();
    OrcaStep(cfg, table, crowd, workspace);
  }
  int64_t agent_pairs = 0, all_pairs = 0, env_steps = 0;
  for (auto _ : state) {
    state.PauseTiming();
    set_prefs();
    state.ResumeTiming();
    OrcaStep(cfg, table, crowd, workspace);
    for (int e = 0; e < num_envs; ++e) {
      agent_pairs += crowd.agent_pairs[e];
      all_pairs += crowd.agent_pairs[e] + crowd.obstacle_pairs[e];
    }
    env_steps += num_envs;
  }
  using benchmark::Counter;
  state.counters["agent_pair"] = Counter(double(agent_pairs), Counter::kIsRate | Counter::kInvert);
  state.counters["any_neighbour"] = Counter(double(all_pairs), Counter::kIsRate | Counter::kInvert);
  state.counters["env_step"] = Counter(double(env_steps), Counter::kIsRate | Counter::kInvert);
  state.counters["agent_pairs_per_env"] = double(agent_pairs) / double(env_steps);
  state.counters["wall_pairs_per_env"] = double(all_pairs - agent_pairs) / double(env_steps);
}
// Args: pedestrians per env (plus the robot), walls on (1) or off (0: agent pairs only).
BENCHMARK(BM_OrcaStep)
    ->Args({5, 1})
    ->Args({10, 1})
    ->Args({5, 0})
    ->Args({10, 0})
    ->Unit(benchmark::kMicrosecond);

}  // namespace
}  // namespace socnav
