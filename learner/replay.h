#pragma once
// The replay buffer of the SAC learner (torch-free).
//
// Storage. One ring of observation rows; a transition lives in the row of its first
// observation and points at the row of its next one, so an observation is stored once even
// though it is the next observation of one transition and the first of another. Only where an
// episode ended (auto-reset: the env's buffers already hold the reset observation) is the next
// observation stored separately, in a smaller ring of final observations. Maps are packed: the
// local map as 2-bit codes (4 cells per byte), the pedestrian map as 1 bit per cell; 100 x 100
// maps take 3,750 bytes per observation, about 3.9 KB per transition with the vector and the
// bookkeeping (RequiredBytes gives the exact figure).
//
// Use with a BatchEnv stepped in lock step with auto-reset:
//
//   ReplayBuffer replay(config.replay, ObsSpecOf(env), env.num_envs());   // checks memory
//   std::printf("%s\n", replay.Describe().c_str());
//   env.Reset();  replay.Start(CurrentObs(env));
//   loop: write env.actions(), copy them to `actions`; env.Step();
//         ClassifyTransitions(env, config.replay, kinds);                // only for reward_type
//         replay.Add(actions, env.rewards(), env.terminated(), env.truncated(), CurrentObs(env),
//                    FinalObs(env), kinds);
//         replay.Sample(batch_size, &batch);  learner.Update(batch);
//
// A transition is sampleable once its next observation is known (immediately after Add).
// Sampling: uniform over stored transitions (with replacement), or the paper's fixed
// priorities by transition kind (probability proportional to the kind's priority). Random
// streams are keyed by (replay.seed, sample call), so a saved and loaded buffer samples the same
// batches as the original.
#include <cstdint>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "envs/batch_env.h"
#include "learner/config.h"
#include "learner/rays.h"
#include "learner/shard_pool.h"

namespace socnav {

// What a transition was, for the paper's prioritisation.
enum TransitionKind : uint8_t { kKindOther = 0, kKindNearPed = 1, kKindCollision = 2 };
inline constexpr int kNumTransitionKinds = 3;

// Kinds of the N transitions of the last env.Step(): a pedestrian collision, else a visible
// pedestrian within config.near_ped_m in the observation after the step (the final one where
// the episode ended), else other.
void ClassifyTransitions(const BatchEnv& env, const ReplayConfig& config, uint8_t* kinds);

// A sampled batch: decoded uint8 codes (never floats), ready for SacLearner::Update.
struct ReplayBatch {
  int size = 0;
  bool has_maps = false;  // the maps were unpacked (obs() shows no maps otherwise)
  std::vector<uint8_t> local_maps, ped_maps, next_local_maps, next_ped_maps;  // [B, cells^2]
  std::vector<float> vector_obs, next_vector_obs;                             // [B, vector_size]
  // [B, features]: the `rays` encoder's features, from a buffer that keeps them (else empty).
  std::vector<float> rays, next_rays;
  std::vector<float> actions;       // [B, 2]
  std::vector<float> rewards;       // [B]
  std::vector<uint8_t> terminated;  // [B] 1: success or collision, the target does not bootstrap
  std::vector<uint8_t> kinds;       // [B] TransitionKind
  std::vector<uint8_t> demos;       // [B] 1: a teacher chose the action (Add's `demos`)
  ObsView obs() const {
    return {has_maps ? local_maps.data() : nullptr, has_maps ? ped_maps.data() : nullptr,
            vector_obs.data()};
  }
  ObsView next_obs() const {
    return {has_maps ? next_local_maps.data() : nullptr, has_maps ? next_ped_maps.data() : nullptr,
            next_vector_obs.data()};
  }
  // Sizes the buffers (keeps their capacity between calls): the maps (has_maps) when `maps`,
  // the ray features when `features` > 0.
  void Resize(int batch, const ObsSpec& spec, bool maps = true, int features = 0);
};

class ReplayBuffer {
 public:
  // Throws ConfigError when the buffer would not fit in MemAvailable (/proc/meminfo). With
  // `rays` (SacLearner::replay_rays(): the learner's encoder is `rays`), the buffer also keeps
  // each observation's ray features, computed once when it is added, and Sample hands them out
  // instead of the maps: the update no longer unpacks and walks two maps per row (a sixth of
  // its time, issue 27).
  ReplayBuffer(const ReplayConfig& config, const ObsSpec& spec, int num_envs,
               const RaysConfig* rays = nullptr);
  ~ReplayBuffer();
  ReplayBuffer(const ReplayBuffer&) = delete;
  ReplayBuffer& operator=(const ReplayBuffer&) = delete;

  // Bytes the buffer allocates, computable before constructing it.
  static int64_t RequiredBytes(const ReplayConfig& config, const ObsSpec& spec, int num_envs,
                               const RaysConfig* rays = nullptr);
  // MemAvailable from /proc/meminfo in bytes (-1 when unreadable).
  static int64_t AvailableBytes();
  // One line: capacity, bytes per transition, total memory, sampling.
  std::string Describe() const;

  // The first observation of every env (after BatchEnv::Reset).
  void Start(const ObsView& obs);
  // One batch step of all N envs: the actions taken, the rewards and flags of the step, the
  // observation now in the env buffers (the reset observation where an env ended), the final
  // observation of each env that ended (read only where terminated|truncated), the kinds
  // (null: all kKindOther) and which actions a teacher chose (null: none; for
  // learner.bc.weight).
  void Add(const float* actions, const float* rewards, const uint8_t* terminated,
           const uint8_t* truncated, const ObsView& obs, const ObsView& final_obs,
           const uint8_t* kinds, const uint8_t* demos = nullptr);

  // Draws `batch` transitions; the buffer must hold at least one (size() > 0). With
  // maps = false the maps are not unpacked (SacLearner::uses_maps() is false: encoder vector);
  // a buffer that keeps ray features gives them instead of the maps.
  // With `pool`, the rows (drawn in order first, so the stream is the same) are copied out on
  // its threads.
  void Sample(int batch, ReplayBatch* out, bool maps = true, ShardPool* pool = nullptr);

  // Transitions that can be sampled now, and transitions added in total.
  int64_t size() const;
  int64_t added() const { return added_; }
  int64_t capacity() const { return config_.capacity; }
  // Ray features per observation kept beside the maps (0: none).
  int ray_features() const { return rays_ ? rays_->size() : 0; }
  const ObsSpec& spec() const { return spec_; }
  int num_envs() const { return num_envs_; }

  // Whole-buffer checkpoint as an HDF5 file (one dataset per array, the counters as
  // attributes, a checksum over the data), written atomically. Load requires a buffer built
  // with the same spec, capacity and env count, and says what differs.
  void Save(const std::filesystem::path& path) const;
  void Load(const std::filesystem::path& path);

 private:
  struct Store;
  void CopyRows(int lo, int hi, bool maps, ReplayBatch* out) const;
  void ComputeRays(const ObsView& obs, int env, float* out) const;
  void RecomputeRays();
  int64_t NewRow(const ObsView& obs, int env);
  void Unlink(int64_t row);
  void Link(int64_t row, int kind);

  // RequiredBytes from the number of ray features each observation keeps (0: none).
  static int64_t BytesFor(const ReplayConfig& config, const ObsSpec& spec, int num_envs,
                          int64_t ray_features);
  ReplayConfig config_;
  ObsSpec spec_;
  int num_envs_ = 0;
  int64_t rows_ = 0, finals_ = 0;
  int64_t local_bytes_ = 0, ped_bytes_ = 0;  // packed bytes per observation
  std::unique_ptr<RayFeatures> rays_;        // null: no ray features kept
  std::unique_ptr<Store> s_;
  std::vector<int64_t> pending_row_;  // per env: the row of its current observation
  std::vector<uint64_t> pending_serial_;
  std::vector<std::vector<int32_t>> members_;  // per kind: rows of complete transitions
  int64_t row_writes_ = 0, final_writes_ = 0, added_ = 0, sample_calls_ = 0;
  std::vector<int64_t> drawn_rows_;  // Sample's drawn rows and their kinds
  std::vector<uint8_t> drawn_kinds_;
  uint64_t serial_ = 0;
};

// Exposed for tests: pack/unpack N*N map codes.
void PackLocalMap(const uint8_t* codes, int64_t cells, uint8_t* packed);
void UnpackLocalMap(const uint8_t* packed, int64_t cells, uint8_t* codes);
void PackPedMap(const uint8_t* bits, int64_t cells, uint8_t* packed);
void UnpackPedMap(const uint8_t* packed, int64_t cells, uint8_t* bits);

}  // namespace socnav
