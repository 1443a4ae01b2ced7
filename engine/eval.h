#pragma once
// The evaluation protocol (protocol.md, "Training and evaluation"; issue 4): a local planner
// and a global planner over a fixed list of episodes -- every (scene, pedestrian count, mode,
// episode i) of the configured split -- with results that depend only on the episode keys.
//
//   EvalRunConfig config = LoadConfig<EvalRunConfig>("configs/eval/table1.yaml", overrides);
//   EvalOptions options;  options.out_dir = "runs/eval-dwa";
//   EvalResult result = RunEval(config, options);
//
// Outputs in out_dir: config.yaml, episodes.csv, summary.json, table.md (and trajectories.h5
// with eval.trajectories). Progress is appended to episodes.partial.jsonl, so a stopped run
// resumes where it was (engine/eval_folder.h); the folder belongs to one process at a time.
#include <atomic>
#include <cstdint>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/config.h"
#include "engine/dwa.h"
#include "engine/replanner.h"
#include "envs/batch_env.h"

namespace socnav {

struct EvalConfig {
  // Scene set ("auto": igibson when its test maps are found, else proc), split, and an optional
  // explicit list of maps (any LoadMap spec) that replaces the split's.
  std::string scene_set = "auto";
  std::string split = "test";
  std::vector<std::string> scenes;
  std::vector<int> peds = {3, 4, 5, 6, 7, 8, 9, 10};
  std::vector<std::string> modes = {"coop", "uncoop"};
  int episodes = 50;               // per scene, pedestrian count and mode
  uint64_t seed = 123;             // base of every episode key (the reference's eval_seed_start)
  std::string local = "straight";  // MakeLocalPolicy name: straight, random, dwa, sac:<ckpt>
  int num_envs = 16;               // env slots run together (results do not depend on it)
  int threads = 0;                 // OpenMP threads for the env step; 0 = all cores
  bool trajectories = false;       // also write trajectories.h5
  template <class V>
  void Visit(V& v) {
    v.Field("scene_set", scene_set);
    v.Field("split", split, OneOf{{"train", "val", "test"}});
    v.Field("scenes", scenes);
    v.Field("peds", peds, Range{0, 62});
    v.Field("modes", modes);
    v.Field("episodes", episodes, Range{1, 1 << 20});
    v.Field("seed", seed);
    v.Field("local", local);
    v.Field("num_envs", num_envs, Range{1, 4096});
    v.Field("threads", threads, Range{0, 1024});
    v.Field("trajectories", trajectories);
  }
};

// The whole config of `socnav eval`: the world sections (with `global:`) plus `eval:`.
struct EvalRunConfig : WorldConfig {
  EvalConfig eval;
  DwaConfig dwa;  // used when eval.local is "dwa"
  template <class V>
  void Visit(V& v) {
    WorldConfig::Visit(v);
    v.Field("eval", eval);
    v.Field("dwa", dwa);
  }
};

// One entry of the fixed episode list.
struct EvalEpisode {
  int ordinal = 0;    // position in the list (the sort order of every output)
  std::string scene;  // map spec
  int num_peds = 0;
  bool cooperative = true;
  EpisodeKey key;
};

// The validated config with its derived values filled in: the scene set resolved, the world
// sections made consistent with `eval` (env.scenes/split/seed/threads, crowd.peds_min/max),
// global.mode forced to "eval". ConfigError on an invalid combination.
struct ResolvedEval {
  EvalRunConfig config;
  std::vector<std::string> maps;  // the scenes evaluated, in order
  std::string scene_note;         // how the scene set was chosen, for the log
};
ResolvedEval ResolveEvalConfig(const EvalRunConfig& config);

// The world keys that ResolveEvalConfig sets from `eval` are not the user's in an eval config:
// a config tree that sets one (env.scenes, env.split, env.seed, env.threads, crowd.peds_min,
// crowd.peds_max) is refused, naming the eval key to use instead. A check of the user's tree,
// not a Refused key of the config struct: an eval folder's config.yaml records the resolved
// values, and it is read back when a run resumes.
void RefuseKeysEvalSets(const YAML::Node& root);

// Sets sensor.* in a config tree to the settings that its eval.local planner was trained with
// (a `sac:` checkpoint or exported policy records them), so that a user need not repeat them. A
// value the tree sets itself (the file or a key=value override) that differs is refused, naming
// the key. No-op for planners that record none.
void ApplyLocalPolicySensor(YAML::Node& root);
// The same for a policy's recorded sensor settings (YAML of the sensor section), named `policy`
// in the refusal: how an env built for a given policy (Python's VectorEnv(policy=...)) is set.
void ApplyPolicySensor(YAML::Node& root, const std::string& sensor_yaml, const std::string& policy);

// The key index of episode i of (scene, peds): the scene name's hash in the high 32 bits, then
// 12 bits of pedestrian count and 20 bits of i. Independent of the planners and of the mode,
// so every planner -- and both modes -- face the same starts, goals and pedestrian spawns.
uint64_t EvalEpisodeIndex(const std::string& scene, int num_peds, int i);

// Every (scene, peds, mode, i) in that nesting order; `scene` of the key indexes `maps`.
std::vector<EvalEpisode> MakeEpisodeList(const EvalRunConfig& config,
                                         const std::vector<std::string>& maps);

// One finished episode, as the summary needs it.
struct EvalOutcome {
  int ordinal = 0;
  bool success = false, collision = false, timeout = false;
  int steps = 0, psv_steps = 0;
  int num_peds = 0;
  double min_ped_dist_m = -1;  // -1: no pedestrians
  SocialMetrics social;        // the guidelines' metrics (envs/social_metrics.h)
  int replans = 0, discovery_replans = 0;
  double path_ratio = 0;  // path driven / the full-knowledge shortest path (start to goal)
};
// The outcome of a finished episode's record.
EvalOutcome OutcomeOf(int ordinal, const EpisodeRecord& r);

// summary.json's object (sorted keys, percentages rounded to 4 decimals) and table.md.
nlohmann::json Summarize(const EvalRunConfig& config, const std::vector<EvalEpisode>& episodes,
                         const std::vector<EvalOutcome>& outcomes);
std::string FormatTable(const nlohmann::json& summary);

struct EvalOptions {
  std::filesystem::path out_dir;
  bool force = false;                       // overwrite a finished run or one of another config
  bool progress = true;                     // the progress line on stderr
  const std::atomic<bool>* stop = nullptr;  // set (e.g. by a signal handler) to stop cleanly
  int64_t stop_after = -1;                  // tests: stop after this many episodes of this run
};

struct EvalResult {
  bool complete = false;  // false: stopped; episodes.partial.jsonl holds the progress
  int64_t done = 0, total = 0, resumed = 0;
  std::string table_md;    // when complete
  nlohmann::json summary;  // when complete: what summary.json holds
};

// Runs (or resumes) the evaluation. UsageError for an output folder that holds a finished run
// or another config (unless options.force); ConfigError/InputError from the config and maps.
EvalResult RunEval(const EvalRunConfig& config, const EvalOptions& options);

}  // namespace socnav
