#include "learner/bench.h"

#include <chrono>
#include <cmath>
#include <vector>

#include "core/rng.h"
#include "envs/sensor.h"
#include "learner/replay.h"
#include "learner/sac.h"

namespace socnav {
namespace {

using Clock = std::chrono::steady_clock;
double Ms(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

// One synthetic observation: free space inside the 90-degree cone up to a random wall distance,
// a wall ring behind it, unknown elsewhere; up to 3 pedestrian discs inside the free space.
void SyntheticObs(const ObsSpec& spec, Rng& rng, uint8_t* local, uint8_t* ped, float* vec) {
  const int n = spec.map_cells;
  const double half = 0.5 * n, wall = rng.Uniform(10, half - 1);
  for (int r = 0; r < n; ++r) {
    for (int c = 0; c < n; ++c) {
      const double x = c + 0.5 - half, y = r + 0.5 - half;
      const double d = std::hypot(x, y), a = std::atan2(y, x);
      uint8_t code = kEgoUnknown;
      if (std::fabs(a) <= M_PI / 4) code = d < wall ? kEgoFree : d < wall + 2 ? kEgoOccupied : 0;
      local[r * n + c] = code;
      ped[r * n + c] = 0;
    }
  }
  const int peds = int(rng.Below(4));
  for (int k = 0; k < peds; ++k) {
    const double d = rng.Uniform(3, wall), a = rng.Uniform(-M_PI / 4, M_PI / 4);
    const double px = d * std::cos(a) + half, py = d * std::sin(a) + half;
    for (int r = std::max(0, int(py) - 3); r < std::min(n, int(py) + 4); ++r)
      for (int c = std::max(0, int(px) - 3); c < std::min(n, int(px) + 4); ++c)
        if (std::hypot(c + 0.5 - px, r + 0.5 - py) <= 3) ped[r * n + c] = 1;
  }
  for (int i = 0; i < spec.vector_size; ++i) vec[i] = float(rng.Uniform(-1, 1));
}

}  // namespace

LearnerBenchResult RunLearnerBench(const SacConfig& config, const ObsSpec& spec, double seconds,
                                   int min_updates, int warmup, int fill, int act_batch) {
  ApplyTorchThreads(config.torch_threads);
  SacLearner learner(config, spec);
  // Filled as one env stepping `fill` times: an episode ends every 100 steps. It keeps what
  // training's replay keeps for this learner (the `rays` encoder's features).
  ReplayConfig rc;
  rc.capacity = fill;
  ReplayBuffer replay(rc, spec, 1, learner.replay_rays());
  const size_t m = size_t(spec.map_bytes()), v = size_t(spec.vector_size);
  std::vector<uint8_t> local(m), ped(m), f_local(m), f_ped(m);
  std::vector<float> vec(v), f_vec(v);
  Rng rng(7);
  SyntheticObs(spec, rng, local.data(), ped.data(), vec.data());
  replay.Start({local.data(), ped.data(), vec.data()});
  for (int i = 0; i < fill; ++i) {
    const float action[2] = {float(rng.Uniform(-1, 1)), float(rng.Uniform(-1, 1))};
    const float reward = float(rng.Uniform(-1, 1));
    const uint8_t ended = (i % 100) == 99, zero = 0;
    SyntheticObs(spec, rng, f_local.data(), f_ped.data(), f_vec.data());
    SyntheticObs(spec, rng, local.data(), ped.data(), vec.data());
    replay.Add(action, &reward, &ended, &zero, {local.data(), ped.data(), vec.data()},
               {f_local.data(), f_ped.data(), f_vec.data()}, nullptr);
  }

  ReplayBatch batch;
  for (int i = 0; i < warmup; ++i) {
    replay.Sample(config.batch_size, &batch, learner.uses_maps(), learner.pool());
    learner.Update(batch);
  }
  LearnerBenchResult r;
  double sample_ms = 0;
  const auto t0 = Clock::now();
  auto now = t0;
  while (r.updates < min_updates || Ms(t0, now) < 1000.0 * seconds) {
    const auto s0 = Clock::now();
    replay.Sample(config.batch_size, &batch, learner.uses_maps(), learner.pool());
    sample_ms += Ms(s0, Clock::now());
    learner.Update(batch);
    ++r.updates;
    now = Clock::now();
  }
  const double total_ms = Ms(t0, now);
  r.update_ms = total_ms / r.updates;
  r.updates_per_s = 1000.0 * r.updates / total_ms;
  r.sample_ms = sample_ms / r.updates;
  r.parameters = learner.num_parameters();
  r.flops_per_update = learner.FlopsPerUpdate();
  r.gflops = r.flops_per_update * r.updates_per_s / 1e9;
  r.gemm_gflops = learner.GemmGflops(std::min(3.0, std::max(0.2, seconds / 4)));

  // Batched inference as the collector runs it, on observations as the env hands them out.
  r.act_batch = std::min(act_batch, config.batch_size);
  const size_t na = size_t(r.act_batch);
  std::vector<uint8_t> act_local(na * m), act_ped(na * m);
  std::vector<float> act_vec(na * v), actions(2 * na);
  for (size_t i = 0; i < na; ++i)
    SyntheticObs(spec, rng, &act_local[i * m], &act_ped[i * m], &act_vec[i * v]);
  const ObsView act_obs{act_local.data(), act_ped.data(), act_vec.data()};
  learner.Act(act_obs, r.act_batch, false, actions.data());
  const int reps = 20;
  const auto a0 = Clock::now();
  for (int i = 0; i < reps; ++i) learner.Act(act_obs, r.act_batch, false, actions.data());
  r.act_ms = Ms(a0, Clock::now()) / reps;
  return r;
}

}  // namespace socnav
