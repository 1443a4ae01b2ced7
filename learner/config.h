#pragma once
// The learner's configuration (`learner` and `replay` sections), torch-free so the training
// loop, the CLI and the checkpoint header can read it without compiling torch. Defaults are the
// paper's SAC values (../shared/docs/protocol.md, "SAC") except the encoder (see learner/sac.h).
#include <cstdint>
#include <string>
#include <utility>
#include <vector>

#include "core/config.h"
#include "envs/observation.h"

namespace socnav {

// Parameters of the `rays` encoder: rays cast from the robot through the ego maps.
// Only `count` is configured here: the rest is the sensor's (sensor.fov_deg, sensor.range_m,
// sensor.map_resolution_m), copied in by ResolveTrainConfig and kept in checkpoints.
struct RaysConfig {
  int count = 45;         // rays, equally spaced over fov_deg (both ends included)
  double fov_deg = 90.0;  // the sensor's field of view; nothing is known outside it
  double range_m = 5.0;   // ranges are normalised by this and saturate at it
  double cell_m = 0.1;    // ego map resolution
  template <class V>
  void Visit(V& v) {
    v.Field("count", count, Range{1, 1024});
    v.Moved("fov_deg", "sensor.fov_deg");
    v.Moved("range_m", "sensor.range_m");
    v.Moved("cell_m", "sensor.map_resolution_m");
  }
};

// Q-filtered behaviour cloning (Nair et al. 2018, "Overcoming exploration in RL with
// demonstrations"), not in the protocol: on the replay's demonstration transitions whose action
// the critic rates above the policy's mean action, the actor loss gains `weight` x the mean
// squared distance from tanh(mean) to that action. The critic alone only moves the actor along
// the gradient near its own action, so a teacher's manoeuvre far from it (backing away from a
// pedestrian) is otherwise never taken up.
struct BcConfig {
  double weight = 0.0;  // 0: plain SAC
  // 0: `weight` for the whole run. N: the weight falls linearly from `weight` at update 0 to 0
  // at update N and stays off after (cloning for a fast start, then SAC alone).
  int64_t decay_updates = 0;
  template <class V>
  void Visit(V& v) {
    v.Field("weight", weight, Range{0.0, 1e6});
    v.Field("decay_updates", decay_updates, Range{0, 1e12});
    v.Moved("demos", "train.collect.demos");  // the collector marks them
  }
};

struct SacConfig {
  // Observation encoder: "rays" (ranges along rays, no learned encoder), "cnn" (strided CNN over
  // both maps), "paper" (the paper's per-map CNN, for parity; too slow to train on a CPU),
  // "vector" (the vector observation only; for tests and ablations).
  std::string encoder = "rays";
  std::string device = "cpu";  // "cpu" or "cuda" (refused with a message when unavailable)
  int torch_threads = 0;       // the learner's threads: each update's batch is split over them
                               // (torch itself runs 1 thread; OpenBLAS 1); 0: 1, or in
                               // `socnav train` all of train.threads
  uint64_t seed = 0;           // initial weights and the policy's noise streams
  double gamma = 0.99;
  double tau = 0.005;  // Polyak factor of the target critics (and target encoder)
  int batch_size = 256;
  std::vector<int> hidden = {256, 256};  // actor and each critic
  int feature_dim = 256;                 // output of the learned map encoders (cnn, paper)
  double actor_lr = 3e-4;
  double critic_lr = 3e-4;  // critics and the encoder
  double alpha_lr = 3e-4;
  double init_alpha = 1.0;  // log alpha starts at log(init_alpha); the paper's log alpha 0
  bool auto_entropy = true;
  double target_entropy = -2.0;  // -|A|
  double log_std_min = -20.0;
  double log_std_max = 2.0;
  bool freeze_encoder = false;  // the reference's frozen random encoder (not in any optimiser)
  BcConfig bc;                  // behaviour cloning from demonstrations; off by default
  RaysConfig rays;
  template <class V>
  void Visit(V& v) {
    v.Field("encoder", encoder, OneOf{{"rays", "cnn", "paper", "vector"}});
    v.Field("device", device, OneOf{{"cpu", "cuda"}});
    v.Field("torch_threads", torch_threads, Range{0, 256});
    v.Field("seed", seed);
    v.Field("gamma", gamma, Range{0.0, 1.0});
    v.Field("tau", tau, Range{0.0, 1.0});
    v.Field("batch_size", batch_size, Range{1, 1 << 20});
    v.Field("hidden", hidden, Range{1, 1 << 16});
    v.Field("feature_dim", feature_dim, Range{1, 1 << 16});
    v.Field("actor_lr", actor_lr, Range{0.0, 1.0});
    v.Field("critic_lr", critic_lr, Range{0.0, 1.0});
    v.Field("alpha_lr", alpha_lr, Range{0.0, 1.0});
    v.Field("init_alpha", init_alpha, Range{1e-8, 1e3});
    v.Field("auto_entropy", auto_entropy);
    v.Field("target_entropy", target_entropy, Range{-100.0, 100.0});
    v.Field("log_std_min", log_std_min, Range{-50.0, 10.0});
    v.Field("log_std_max", log_std_max, Range{-50.0, 10.0});
    v.Field("freeze_encoder", freeze_encoder);
    v.Field("bc", bc);
    v.Moved("bc_weight", "learner.bc.weight");
    v.Moved("bc_decay_updates", "learner.bc.decay_updates");
    v.Field("rays", rays);
  }
};

struct ReplayConfig {
  int64_t capacity = 1'500'000;  // transitions
  // "uniform", or "reward_type": the paper's fixed priorities by what the transition was.
  std::string sampling = "uniform";
  double priority_collision = 4.0;  // a pedestrian collision
  double priority_near_ped = 3.5;   // a visible pedestrian within near_ped_m after the step
  double priority_other = 2.5;
  double near_ped_m = 1.0;  // reward.ped_avoidance_radius_m, copied in by ResolveTrainConfig
  // Ended-episode observations kept (the next observation of a terminal transition);
  // 0: derived, capacity / 16 + 64 (episodes end at least every few dozen steps on average).
  int64_t final_capacity = 0;
  uint64_t seed = 0;  // the sampling stream
  template <class V>
  void Visit(V& v) {
    v.Field("capacity", capacity, Range{1, 1e10});
    v.Field("sampling", sampling, OneOf{{"uniform", "reward_type"}});
    v.Field("priority_collision", priority_collision, Range{0.0, 1e6});
    v.Field("priority_near_ped", priority_near_ped, Range{0.0, 1e6});
    v.Field("priority_other", priority_other, Range{0.0, 1e6});
    v.Moved("near_ped_m", "reward.ped_avoidance_radius_m");
    v.Field("final_capacity", final_capacity, Range{0, 1e10});
    v.Field("seed", seed);
  }
};

}  // namespace socnav
