// What building one generated layout for an env slot costs, stage by stage (an unlimited scene,
// gen:<kind>:*, builds one per episode that draws it):
//   build/tests/bench_kernels --benchmark_filter=Layout
#include <benchmark/benchmark.h>

#include <string>

#include "envs/astar.h"
#include "envs/config.h"
#include "envs/crowd.h"
#include "envs/episode.h"
#include "envs/generators.h"
#include "envs/obstacles.h"
#include "envs/orca.h"

namespace socnav {
namespace {

const char* const kKinds[] = {"offices", "corridors", "caves", "warehouse"};

GeneratorSpec Spec(const benchmark::State& state, int64_t i) {
  return GeneratorSpec{kKinds[state.range(0)], uint64_t(kUnlimitedFirstSeed + i), 20.0};
}

void LayoutGenerate(benchmark::State& state) {
  int64_t i = 0;
  for (auto _ : state) benchmark::DoNotOptimize(GenerateLayout(Spec(state, i++)));
  state.SetLabel(kKinds[state.range(0)]);
}

void LayoutPlanningMaps(benchmark::State& state) {  // the robot's and the pedestrians'
  const OccupancyGrid grid = GenerateLayout(Spec(state, 0));
  for (auto _ : state) {
    benchmark::DoNotOptimize(BuildPlanningMap(grid, MapsConfig{}.inflation_radius_m));
    benchmark::DoNotOptimize(BuildPlanningMap(grid, CrowdConfig{}.path_inflation_m));
  }
  state.SetLabel(kKinds[state.range(0)]);
}

void LayoutObstacles(benchmark::State& state) {
  const OccupancyGrid grid = GenerateLayout(Spec(state, 0));
  const float reach = OrcaObstacleReach(OrcaConfig{});
  for (auto _ : state) benchmark::DoNotOptimize(BuildObstacleSetFromGrid(grid, reach));
  state.SetLabel(kKinds[state.range(0)]);
}

void LayoutSampleEpisode(benchmark::State& state) {
  const PlanningMap map =
      BuildPlanningMap(GenerateLayout(Spec(state, 0)), MapsConfig{}.inflation_radius_m);
  SocnavConfig c;
  AStarPlanner planner(ParseConnectivity(c.planner.connectivity));
  uint64_t i = 0;
  for (auto _ : state)
    benchmark::DoNotOptimize(SampleEpisode(map, c.episode, c.planner, 0, i++, &planner));
  state.SetLabel(kKinds[state.range(0)]);
}

BENCHMARK(LayoutGenerate)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(LayoutPlanningMaps)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(LayoutObstacles)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);
BENCHMARK(LayoutSampleEpisode)->DenseRange(0, 3)->Unit(benchmark::kMillisecond);

}  // namespace
}  // namespace socnav
