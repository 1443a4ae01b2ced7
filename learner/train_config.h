#pragma once
// What `socnav train` is configured with (configs/train/*.yaml): the world sections, the
// learner's, the replay's, the loop's, checkpoints, validation and data parallelism.
// Torch-free.
#include <cstdint>
#include <string>
#include <vector>

#include "core/config.h"
#include "engine/dwa.h"
#include "engine/replanner.h"
#include "engine/takeover.h"
#include "envs/batch_env.h"
#include "learner/config.h"
#include "learner/curriculum.h"
#include "learner/dist.h"

namespace socnav {

// How the collector acts beyond sampling the policy, and what it marks for cloning: the
// teaching options, read by the Collector (learner/collector.h) alone. All off by default; none
// is in the protocol.
struct CollectConfig {
  double epsilon_random = 0.0;  // after warm-up: a uniform random action with this probability
  // After warm-up, this fraction of the env slots (the last ones) act with the policy's mean
  // action, as validation and `socnav eval` do, and skip epsilon_random: the replay then holds
  // the states the deterministic policy gets into (a stall it cannot leave, a stand-off), which
  // the sampled policy's noise would have walked out of.
  double mean_action_fraction = 0.0;
  // After warm-up, this fraction of the env slots (those before the mean-action ones) follow
  // the `straight` waypoint follower, skipping epsilon_random: off-policy demonstrations of
  // driving on through a pedestrian who makes way, which the learned policy rarely tries.
  double straight_fraction = 0.0;
  // The teacher of stalled mean-action slots (engine/takeover.h): a slot whose robot has not
  // got 0.3 m away from where it was in teacher.stall_steps steps is driven by `straight`
  // (teacher.mode straight), or backs out of a pedestrian's way and hands back (yield, aside).
  TakeoverConfig teacher;
  // Added to the reward of the transition on which a teacher takes a slot over (0: none): with
  // it the teacher's rescue does not make stalling look free to the critic.
  double takeover_penalty = 0.0;
  // Which transitions are marked as demonstrations for learner.bc (cloning): `takeovers` (the
  // steps the teacher drove) or `teachers` (those and the straight_fraction slots).
  std::string demos = "takeovers";
  template <class V>
  void Visit(V& v) {
    v.Field("epsilon_random", epsilon_random, Range{0.0, 1.0});
    v.Field("mean_action_fraction", mean_action_fraction, Range{0.0, 1.0});
    v.Field("straight_fraction", straight_fraction, Range{0.0, 1.0});
    v.Field("teacher", teacher);
    v.Field("takeover_penalty", takeover_penalty, Range{-1000.0, 1000.0});
    v.Field("demos", demos, OneOf{{"takeovers", "teachers"}});
  }
};

struct TrainLoopConfig {
  std::string name;  // run folder name under runs/; "" = the config file's stem
  int num_envs = 32;
  double updates_per_step = 0.02;  // SAC updates per collected env transition
  int64_t warmup_steps = 10000;    // uniform random actions, and no update before the replay
                                   // holds this many transitions
  CollectConfig collect;           // beyond sampling the policy: read by the Collector alone
  int64_t log_interval = 10000;    // env steps between metrics.jsonl lines
  int policy_sync_updates = 20;    // updates between weight copies into the collection policy
  int64_t budget_steps = 0;        // stop at this many env steps in total (0: no limit)
  double budget_minutes = 0;       // stop after this much wall-clock time this session (0: none)
  uint64_t seed = 0;               // random actions
  // The thread budget (0: every core), shared by need: unless set explicitly, env.threads and
  // learner.torch_threads both get all of it, and each side sleeps while it waits for the other.
  int threads = 0;
  // Updates run on the collecting thread, interleaved at updates_per_step, and the global planner
  // uses its fixed-latency (eval) mode: a run is then a pure function of its config, and a
  // resumed run (with checkpoint.replay) continues exactly as the uninterrupted one would.
  // Slower on two or more cores, since collection and learning no longer overlap.
  bool synchronous = false;
  CurriculumConfig curriculum;  // learner/curriculum.h
  template <class V>
  void Visit(V& v) {
    v.Field("name", name);
    v.Field("num_envs", num_envs, Range{1, 4096});
    v.Field("updates_per_step", updates_per_step, Range{0.0, 100.0});
    v.Field("warmup_steps", warmup_steps, Range{0, 1e12});
    v.Field("collect", collect);
    // Where the collection options lived before train.collect.
    for (const char* k : {"epsilon_random", "mean_action_fraction", "straight_fraction", "teacher",
                          "takeover_penalty"})
      v.Moved(k, std::string("train.collect.") + k);
    v.Moved("takeover_steps", "train.collect.teacher.stall_steps");
    v.Moved("takeover", "train.collect.teacher.mode");
    for (const char* k : {"yield_radius_m", "yield_back_m", "yield_clear_m", "yield_max_steps",
                          "yield_aside_clear_m"})
      v.Moved(k, std::string("train.collect.teacher.") + k);
    v.Moved("bc_demos", "train.collect.demos");
    v.Field("log_interval", log_interval, Range{1, 1e12});
    v.Field("policy_sync_updates", policy_sync_updates, Range{1, 1e9});
    v.Field("budget_steps", budget_steps, Range{0, 1e15});
    v.Field("budget_minutes", budget_minutes, Range{0.0, 1e7});
    v.Field("seed", seed);
    v.Field("threads", threads, Range{0, 1024});
    v.Field("synchronous", synchronous);
    v.Field("curriculum", curriculum);
  }
};

struct CheckpointConfig {
  int64_t interval_steps = 100000;  // env steps between checkpoints (0: only at the end)
  int keep_last = 3;
  bool replay = false;  // also store the replay buffer (large: ~3.9 KB/transition)
  template <class V>
  void Visit(V& v) {
    v.Field("interval_steps", interval_steps, Range{0, 1e15});
    v.Field("keep_last", keep_last, Range{1, 1e6});
    v.Field("replay", replay);
  }
};

// Validation through engine/eval (the `socnav eval` code path) on the val split of env.scenes:
// `sac:<checkpoint>` acting deterministically, fixed episode keys.
struct ValidationConfig {
  int64_t interval_steps = 200000;  // env steps between validations (0: none)
  int episodes = 10;                // per val scene, pedestrian count and mode
  std::vector<int> peds = {3};
  std::vector<std::string> modes = {"coop"};
  uint64_t seed = 1000;
  int num_envs = 16;
  // Local planners validated once per run on the same episodes, as references for the curve
  // (validation.jsonl lines with "baseline"); [] for none.
  std::vector<std::string> baselines = {"straight"};
  template <class V>
  void Visit(V& v) {
    v.Field("interval_steps", interval_steps, Range{0, 1e15});
    v.Field("episodes", episodes, Range{1, 1 << 20});
    v.Field("peds", peds, Range{0, 62});
    v.Field("modes", modes);
    v.Field("seed", seed);
    v.Field("num_envs", num_envs, Range{1, 4096});
    v.Field("baselines", baselines);
  }
};

// The whole config of `socnav train`. The training schedule's defaults: 1-5 cooperative
// pedestrians per episode on the train split; threads from the one budget train.threads.
struct TrainConfig : WorldConfig {
  SacConfig learner;
  ReplayConfig replay;
  TrainLoopConfig train;
  CheckpointConfig checkpoint;
  ValidationConfig validation;
  DwaConfig dwa;    // for a `dwa` validation baseline
  DistConfig dist;  // data-parallel runs (learner/dist.h)
  TrainConfig() {
    env.split = "train";
    env.threads = 0;  // with learner.torch_threads: from train.threads (ResolveTrainConfig)
    crowd.peds_min = 1;
    crowd.peds_max = 5;
    crowd.mode = "coop";
  }
  template <class V>
  void Visit(V& v) {
    WorldConfig::Visit(v);
    v.Field("learner", learner);
    v.Field("replay", replay);
    v.Field("train", train);
    v.Field("checkpoint", checkpoint);
    v.Field("validation", validation);
    v.Field("dwa", dwa);
    v.Field("dist", dist);
  }
};

// Validated copy with the derived values (global.mode "train", env.split "train", the name).
TrainConfig ResolveTrainConfig(const TrainConfig& config, const std::string& config_path);

// What a run's config changes from the protocol's values (the built-in defaults; see
// ../shared/docs/protocol.md): "key: ours (protocol: theirs)", one per differing key, sorted.
// The operational keys (names, threads, seeds, budgets, log and checkpoint intervals, folders,
// devices, data parallelism) are left out: they do not change what is trained.
std::vector<std::string> ProtocolDifferences(const TrainConfig& config);

// config.yaml's text: ProtocolDifferences as a comment block, then the resolved config.
std::string RunConfigYaml(const TrainConfig& config);

}  // namespace socnav
