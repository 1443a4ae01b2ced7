#pragma once
// The vectorised environment: N env slots, each on a scene of a scene set with its own crowd,
// stepped together (OpenMP over envs) and writing straight into preallocated batch buffers.
//
//   BatchEnv env(config, /*num_envs=*/64);
//   env.Reset();                         // every slot starts an episode
//   for (;;) {
//     fill env.actions() (num_envs x 2, in [-1, 1]);
//     env.Step();
//     read env.local_maps() / ped_maps() / vector_obs(), rewards(), terminated(), truncated();
//     an env that ended was reset already: its last observation is in final_*();
//     env.finished() lists the records of the episodes that ended in this step.
//   }
//
// Random streams are keyed by (seed, env slot, episode) (or by an explicit EpisodeKey), so the
// result of an env never depends on the thread count or on which other envs share the batch.
// A NaN or out-of-range action is clamped (NaN -> 0) and counted, never propagated; a broken
// state (a NaN position) resets that env and is counted.
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/rng.h"
#include "envs/config.h"
#include "envs/crowd.h"
#include "envs/episode.h"
#include "envs/global_planner.h"
#include "envs/layout_prefetch.h"
#include "envs/map_belief.h"
#include "envs/orca.h"
#include "envs/rewards.h"
#include "envs/robot.h"
#include "envs/sensor.h"
#include "envs/sfm.h"
#include "envs/social_metrics.h"

namespace socnav {

struct EnvConfig {
  std::string scenes = "proc";  // a scene set or one map (envs/scenes.h, ResolveScenes)
  std::string split = "train";
  std::string scene_schedule =
      "random";  // random: uniform per episode; slot: slot i on scene i % S
  uint64_t seed = 0;
  int threads = 0;  // OpenMP threads for the step; 0 = all cores
  template <class V>
  void Visit(V& v) {
    v.Field("scenes", scenes);
    v.Field("split", split, OneOf{{"train", "val", "test"}});
    v.Field("scene_schedule", scene_schedule, OneOf{{"random", "slot"}});
    v.Field("seed", seed);
    v.Field("threads", threads, Range{0, 1024});
  }
};

// Everything the environment reads: the map/planning/robot sections plus the env's own.
struct WorldConfig : SocnavConfig {
  EnvConfig env;
  CrowdConfig crowd;
  OrcaConfig orca;
  SfmConfig sfm;  // crowd.model sfm or mix
  SensorConfig sensor;
  RewardConfig reward;
  // Global planning: the env reads map_knowledge, the replanner (engine/replanner.h) the rest.
  GlobalPlannerConfig global;
  template <class V>
  void Visit(V& v) {
    SocnavConfig::Visit(v);
    v.Field("env", env);
    v.Field("crowd", crowd);
    v.Field("orca", orca);
    v.Field("sfm", sfm);
    v.Field("sensor", sensor);
    v.Field("reward", reward);
    v.Field("global", global);
  }
};

// The world's cross-field checks, done once: BatchEnv's constructor runs them, and the run
// kinds' resolve steps (ResolveTrainConfig, ResolveEvalConfig) through it. ConfigError naming
// the keys.
void CheckWorldConfig(const WorldConfig& config);

// What an episode is made of. The training schedule derives it from (seed, slot, episode);
// evaluation passes a fixed list so every planner faces identical episodes.
struct EpisodeKey {
  int scene = 0;  // index into BatchEnv::scene_names()
  int num_peds = 0;
  bool cooperative = true;
  uint64_t seed = 0;  // with `index`, keys every random stream of the episode
  uint64_t index = 0;
};

// The per-episode record (protocol.md; one row of episodes.csv).
struct EpisodeRecord {
  bool success = false;
  bool ped_collision = false;
  bool timeout = false;  // the time limit (or a broken state, see below) ended it
  bool broken = false;   // a NaN state ended it (counted as a timeout)
  int steps = 0;
  int psv_steps = 0;  // steps with a pedestrian within psv_radius_m
  int wall_contacts = 0;
  int random_actions = 0;       // steps the stuck rule replaced the action
  int clamped_actions = 0;      // actions with NaN or out-of-range entries
  double path_length_m = 0;     // distance the robot travelled
  double geodesic_m = 0;        // the sampled start-goal path length
  double min_ped_dist_m = 1e9;  // closest robot-pedestrian centre distance
  int replans = 0;              // global plans that became the waypoints (SetWaypoints)
  int discovery_replans = 0;    // of them, those a newly seen wall triggered (map_knowledge)
  SocialMetrics social;         // the guidelines' metrics (envs/social_metrics.h), at the end
  bool cooperative = true;
  int num_peds = 0;
  std::string scene;
  uint64_t seed = 0, index = 0;
  int env = 0;  // the slot it ran in
};

// Per-step info flags (BatchEnv::info()).
enum InfoFlag : uint8_t {
  kInfoWallContact = 1,
  kInfoRandomAction = 2,
  kInfoActionClamped = 4,
  kInfoSuccess = 8,
  kInfoPedCollision = 16,
  kInfoTimeout = 32,
  kInfoBrokenReset = 64,  // a NaN state was found; the env was reset
};

class BatchEnv {
 public:
  // Loads every map of the configured split (maps via LoadMap). Throws on bad config or maps.
  BatchEnv(const WorldConfig& config, int num_envs);
  // A batch over explicit maps (specs as LoadMap accepts), e.g. one map for `socnav rollout`.
  BatchEnv(const WorldConfig& config, int num_envs, const std::vector<std::string>& maps);
  ~BatchEnv();

  int num_envs() const { return num_envs_; }
  int map_cells() const { return sensor_->map_cells(); }
  // Floats per vector observation: kVectorObsSize, plus the memory slots when they are appended
  // (SensorConfig::VectorSize).
  int vector_size() const { return vector_size_; }
  int capacity() const { return capacity_; }
  const std::vector<std::string>& scene_names() const { return scene_names_; }
  const WorldConfig& config() const { return config_; }

  // Starts a new episode in every slot (training schedule), or in one slot with a given key.
  void Reset();
  void ResetEnv(int env, const EpisodeKey& key);
  // The training schedule's key for the next episode of `env`.
  EpisodeKey ScheduledKey(int env) const;
  // With auto_reset off, an env that ended stays ended (done() set) until ResetEnv; evaluation
  // uses this to hand out fixed episodes.
  void set_auto_reset(bool on) { auto_reset_ = on; }
  // The largest pedestrian count the training schedule draws (crowd.peds_max at the start;
  // clamped to [crowd.peds_min, capacity() - 1]): a curriculum raises it as training goes.
  void set_peds_max(int peds_max);
  int peds_max() const { return peds_max_; }

  // Steps every env that is not ended, reading actions().
  void Step();

  // Batch buffers (row-major, env first).
  float* actions() { return actions_.data(); }                      // [N, 2]
  const uint8_t* local_maps() const { return local_maps_.data(); }  // [N, cells, cells]
  const uint8_t* ped_maps() const { return ped_maps_.data(); }      // [N, cells, cells]
  const float* vector_obs() const { return vector_obs_.data(); }    // [N, vector_size()]
  const float* rewards() const { return rewards_.data(); }          // [N]
  const uint8_t* terminated() const { return terminated_.data(); }  // [N] success or collision
  const uint8_t* truncated() const { return truncated_.data(); }    // [N] time limit
  const uint8_t* info() const { return info_.data(); }              // [N] InfoFlag bits
  const uint8_t* done() const { return done_.data(); }              // [N] ended, awaiting reset
  // The last observation of an env that ended in this step (valid where terminated|truncated).
  const uint8_t* final_local_maps() const { return final_local_maps_.data(); }
  const uint8_t* final_ped_maps() const { return final_ped_maps_.data(); }
  const float* final_vector_obs() const { return final_vector_obs_.data(); }
  // Records of the episodes that ended in the last Step, in env order.
  const std::vector<EpisodeRecord>& finished() const { return finished_; }

  // Read-only views for planners, renderers and tests.
  const CrowdState& crowd() const { return crowd_; }
  // Whether the social force model moves crowd slot k (CrowdState::Slot), else ORCA.
  bool ped_uses_sfm(int slot) const { return ped_sfm_[size_t(slot)] != 0; }
  // Crowd slot k's group (crowd.group_lambda): its leader's index within the env, -1 alone.
  int ped_group(int slot) const { return paths_.group[size_t(slot)]; }
  const RobotState& robot(int env) const { return robots_[env]; }
  // Centre distance from env's robot to its nearest active pedestrian, seen or not (1e9: none).
  double NearestPedestrianDistance(int env) const;
  // Centre distance to the nearest pedestrian the robot's sensor sees in the current
  // observation, and in the final observation of an env that ended in the last Step (1e9: none).
  float nearest_visible_m(int env) const { return slots_[env].nearest_visible_m; }
  float final_nearest_visible_m(int env) const { return final_nearest_visible_[env]; }
  // That pedestrian's index into crowd() (CrowdState::Slot(env, i)); -1 when there is none.
  int NearestPedestrian(int env) const;
  const PlanningMap& map_of(int env) const { return *slots_[env].world.map; }
  // The same map, shared: a replan in flight holds it, as an unlimited scene's slot may be on
  // another layout by the time the plan is done.
  std::shared_ptr<const PlanningMap> shared_map_of(int env) const { return slots_[env].world.map; }
  // A fixed scene's map; ConfigError for an unlimited entry (gen:<kind>:*), which has a layout
  // per episode (map_of its env's).
  const PlanningMap& map(int scene) const;
  bool scene_is_unlimited(int scene) const { return !scenes_[size_t(scene)].map; }
  // Unlimited scenes: layouts built ahead by the background thread, and on the spot at reset.
  int64_t layouts_prefetched() const { return prefetch_ ? prefetch_->prefetched() : 0; }
  int64_t layouts_built_at_reset() const { return prefetch_ ? prefetch_->built_on_take() : 0; }
  const EpisodeRecord& record(int env) const { return slots_[env].record; }
  // The remaining waypoints of env (next first) and the goal.
  int num_waypoints(int env) const { return slots_[env].wp_count - slots_[env].wp_next; }
  const Waypoint* waypoints(int env) const;
  Waypoint goal(int env) const { return slots_[env].goal; }
  // Replaces the remaining waypoints (a global planner's new path); the goal stays the true goal.
  // The vector observation's goal and waypoint slots are rewritten to match, so the next action
  // sees the waypoints that the next reward is computed on. Counted in the episode's record as
  // a replan, and as a discovery replan when a newly seen wall caused it.
  void SetWaypoints(int env, const Waypoint* waypoints, int count, bool discovery = false);
  // global.map_knowledge observed: what env's robot has seen of its map this episode (null with
  // full knowledge). Its first waypoints were planned on it after the first observation.
  bool observed() const { return !beliefs_.empty(); }
  const MapBelief* belief(int env) const { return observed() ? &beliefs_[size_t(env)] : nullptr; }
  // Observed: the remaining path crosses a cell seen occupied since it was planned; a global
  // planner replans (engine/replanner.h).
  bool path_blocked(int env) const { return slots_[env].path_blocked; }
  // Bit i: pedestrian i (crowd slot i + 1) was visible to the robot's sensor in the last step.
  uint64_t visible_mask(int env) const { return slots_[env].visible_mask; }
  // Steps taken in the current episode of env, and a number that changes with every episode
  // started in the batch (so asynchronous work for an ended episode can be recognised as stale).
  int episode_steps(int env) const { return slots_[env].record.steps; }
  uint64_t episode_serial(int env) const { return slots_[env].serial; }

  // Episodes ended because their state went bad (NaN), over the env's life.
  int64_t broken_resets() const { return broken_resets_; }

  static constexpr int kMaxWaypoints = 256;

 private:
  struct Slot {
    int scene = 0;
    SceneWorld world;      // the scene's (a fixed scene's shared world, or the slot's own layout)
    uint64_t episode = 0;  // episodes started in this slot
    uint64_t serial = 0;   // unique over the batch: slot-major counter
    EpisodeKey key;
    Rng rng;  // the episode's stream (pedestrians, random actions)
    Waypoint goal{0, 0};
    int wp_next = 0, wp_count = 0;
    float prev_action[2] = {0, 0};
    uint64_t visible_mask = 0;
    float nearest_visible_m = 1e9f;
    bool path_blocked = false;
    EpisodeRecord record;
    SocialTally social;
  };
  void Init(const std::vector<std::string>& maps);
  // The planning maps and obstacles of one map (a spec LoadMap accepts), checked by sampling an
  // episode on it; InputError naming the map otherwise. `per_episode`: a slot's own layout.
  SceneWorld BuildWorld(const std::string& spec, bool per_episode) const;
  // The episode `key` on *world; a slot's own layout that the sampler rejects is replaced by
  // the next seed's (up to 8 tries).
  EpisodeSpec SampleOn(const EpisodeKey& key, SceneWorld* world, AStarPlanner* planner) const;
  // The world the episode `key` runs on.
  SceneWorld WorldFor(int env, const EpisodeKey& key);
  // Auto reset: starts building the layout of env's next episode when its scene is unlimited.
  void PrefetchNext(int env);
  void StepEnv(int env, int thread);
  void EndEpisode(int env);
  void Observe(int env);
  // Observed: the episode's first waypoints, planned on the belief of its first observation.
  void PlanOnBelief(int env, int thread);
  void ReplaceWaypoints(int env, const Waypoint* waypoints, int count);
  // sensor.memory.steps: ages env's memory by a step, stores the pedestrians visible now
  // and writes the memory slots of its vector observation.
  void Remember(int env, const RobotPose& pose, uint64_t visible);
  bool BrokenState(int env) const;
  // The least time to collision between env's robot and its pedestrians (bit i of `among`:
  // pedestrian i), at their velocities.
  double LeastTimeToCollision(int env, uint64_t among = ~uint64_t(0)) const;

  WorldConfig config_;
  int num_envs_ = 0, capacity_ = 0, threads_ = 1, vector_size_ = kVectorObsSize;
  int peds_max_ = 0;
  bool auto_reset_ = true;
  std::vector<std::string> scene_names_;
  std::vector<double> scene_cdf_;  // cumulative scene weights; empty: uniform
  // One per scene; an unlimited scene's is empty but for its name (gen:<kind>:*).
  std::vector<SceneWorld> scenes_;
  // Sets 0 .. scenes-1 are the scenes'; scenes + env is env's own layout (unlimited scenes).
  ObstacleSetTable obstacles_;
  std::unique_ptr<LayoutPrefetcher> prefetch_;  // only with an unlimited scene
  std::unique_ptr<Sensor> sensor_;
  CrowdState crowd_;
  PedPaths paths_;
  std::vector<uint8_t> ped_sfm_;  // per crowd slot: 1 where the social force model moves it
  SfmFactors sfm_factors_;        // sfm.preset's
  // crowd.model, read once: whether ORCA and the social force model move anyone.
  bool uses_orca_ = true, uses_sfm_ = false;
  std::unique_ptr<OrcaWorkspace> workspace_;
  std::vector<AStarPlanner> planners_;  // one per thread
  std::vector<RobotState> robots_;
  std::vector<Slot> slots_;
  std::vector<Waypoint> waypoints_;  // [N, kMaxWaypoints]
  // Where each pedestrian was last seen, [N, capacity_ - 1] (sensor.memory.steps; else
  // empty); age memory.steps + 1 is "forgotten" (or never seen).
  struct PedMemory {
    float x = 0, y = 0, vx = 0, vy = 0;
    int age = 0;
  };
  std::vector<PedMemory> memory_;
  // global.map_knowledge observed (else empty): a belief per env, the rays of its last
  // observation [N, num_rays], and per-thread buffers for the first plan on it.
  std::vector<MapBelief> beliefs_;
  std::vector<RayStop> ray_stops_;
  std::vector<GridPath> belief_paths_;
  std::vector<CostGrid> belief_costs_;
  std::vector<std::vector<Waypoint>> belief_waypoints_;

  std::vector<float> actions_, vector_obs_, rewards_, final_vector_obs_, final_nearest_visible_;
  std::vector<uint8_t> local_maps_, ped_maps_, final_local_maps_, final_ped_maps_;
  std::vector<uint8_t> terminated_, truncated_, info_, done_, ended_now_;
  std::vector<EpisodeRecord> finished_, final_records_;
  int64_t broken_resets_ = 0;
};

}  // namespace socnav
