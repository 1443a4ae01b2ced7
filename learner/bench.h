#pragma once
// `socnav bench learner`: SAC updates per second on random replay contents (torch-free header).
#include <string>

#include "learner/config.h"

namespace socnav {

struct LearnerBenchResult {
  double updates_per_s = 0;
  double update_ms = 0;  // mean per update: sampling + preparation + SAC step
  double sample_ms = 0;  // of which replay sampling (unpacking the maps)
  double act_ms = 0;     // one batched stochastic Act for act_batch observations
  int act_batch = 0;
  int updates = 0;
  int64_t parameters = 0;
  double flops_per_update = 0;  // SacLearner::FlopsPerUpdate
  double gflops = 0;            // flops_per_update x updates_per_s, achieved
  double gemm_gflops = 0;       // SacLearner::GemmGflops: the machine's rate at these sizes
};

// Fills a replay with `fill` synthetic transitions (rooms of random size with pedestrians, so
// rays and CNNs do their real work), runs `warmup` updates, then updates for about `seconds`
// (at least `min_updates`) and times a batched Act of `act_batch` observations.
LearnerBenchResult RunLearnerBench(const SacConfig& config, const ObsSpec& spec, double seconds,
                                   int min_updates, int warmup, int fill, int act_batch);

}  // namespace socnav
