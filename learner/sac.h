#pragma once
// Soft Actor-Critic for the local planner (torch-free header; the torch code is learner/sac.cc
// and learner/networks.cc).
//
// Networks. An observation encoder (SacConfig::encoder) feeds a tanh-squashed Gaussian actor
// (log sigma clamped to [log_std_min, log_std_max]) and twin Q critics with Polyak-averaged
// targets (the target encoder too, when the encoder has weights). The encoder learns through
// the critic loss only; the actor reads its features detached. Automatic entropy tuning drives
// the policy entropy to target_entropy (-|A| = -2). Adam for actor, critics (+ encoder) and
// alpha. A transition that ended by the time limit bootstraps from its final observation
// (replay: terminated = 0); success and collision do not (terminated = 1).
//
// Encoders ("rays" is the default: it learns the most per hour on these CPUs, see the README):
//   rays    ranges along a fan of rays through the ego maps (learner/rays.h) + the vector; no
//           learned encoder weights, so the actor and the critics see the same inputs.
//   cnn     a strided CNN over both maps stacked as 2 channels (16c k8 s4, 32c k4 s2, 32c k3,
//           linear -> feature_dim, LayerNorm, tanh) + the vector.
//   paper   the paper's per-map CNN (conv 1->64 k5 s2, 64->64 k5, 64->32 k3 s2, linear -> 256)
//           and per-part vector branches, fused to 256; for parity, too slow to train on a CPU.
//   vector  the vector observation only.
// Maps enter as uint8 codes and are decoded inside the encoder (local: free +1, unknown 0,
// occupied -1; pedestrians 0/1).
//
// The training loop:
//   ApplyTorchThreads(cfg.learner.torch_threads);
//   SacLearner learner(cfg.learner, ObsSpecOf(env));          // or learner.Load(ckpt)
//   auto policy = learner.MakePolicy();                        // for the collection thread
//   collection: policy->Act(CurrentObs(env), env.num_envs(), false, env.actions());
//   learner thread: replay.Sample(cfg.learner.batch_size, &batch); learner.Update(batch);
//                   every K updates, under the loop's lock: learner.CopyPolicyTo(policy.get());
//   learner.counters()["env_steps"] = ...; learner.Save(dir / "learner.ckpt");
//   evaluation (`sac:<ckpt>`): SacPolicy::FromCheckpoint(ckpt)->Act(obs, n, true, actions).
// A learner is used from one thread at a time; a SacPolicy may run on another thread while the
// learner updates (they share no tensors).
#include <cstdint>
#include <filesystem>
#include <map>
#include <memory>
#include <string>
#include <vector>

#include "learner/config.h"
#include "learner/replay.h"
#include "learner/shard_pool.h"

namespace socnav {

// Sets torch's intra-op and inter-op threads to 1 (once per process) and OpenBLAS to 1 thread
// when libopenblas is loaded (threaded OpenBLAS beside torch's OpenMP oversubscribes the cores;
// scripts also export OPENBLAS_NUM_THREADS=1), and makes glibc keep freed large blocks (torch's
// per-update buffers) instead of unmapping them. A learner's own threads (learner.torch_threads)
// split each update's batch instead (SacLearner). `threads` is accepted for callers that pass
// the learner's count. Call it once at start-up, before any torch work.
void ApplyTorchThreads(int threads);
bool CudaAvailable();

struct SacLosses {
  double critic = 0;  // sum of both critics' mean squared TD errors
  double actor = 0;   // mean of alpha log pi - min Q
  double alpha_loss = 0;
  double alpha = 0;      // the alpha used in this update
  double entropy = 0;    // mean -log pi of the sampled actions
  double q_mean = 0;     // mean Q1 on the batch
  double bc = 0;         // learner.bc.weight: the mean squared distance on the rows it pulled
  double bc_rows = 0;    // the fraction of the batch it pulled (demonstrations the critic rated
                         // above the policy's mean action)
  double bc_weight = 0;  // the cloning weight of this update (learner.bc.decay_updates)
};

// Inference only: the encoder and actor of a learner (a copy), e.g. for collection or `eval`.
class SacPolicy {
 public:
  // Builds the networks the checkpoint's header describes and loads their weights. `device`
  // "" uses the checkpoint's learner.device.
  static std::unique_ptr<SacPolicy> FromCheckpoint(const std::filesystem::path& path,
                                                   const std::string& device = "");
  ~SacPolicy();
  // Actions of n observations into actions[n, 2]: tanh(mean) when deterministic, else a sample
  // (noise keyed by (seed, stream, call)). When sampling, the last `mean_rows` rows still take
  // tanh(mean) (their noise is drawn and dropped, so the other rows do not depend on it).
  void Act(const ObsView& obs, int n, bool deterministic, float* actions, int mean_rows = 0);
  const SacConfig& config() const;
  const ObsSpec& spec() const;
  // The noise stream, so that collection is reproducible and resumable.
  void set_noise(uint64_t stream, uint64_t calls);
  uint64_t noise_calls() const;
  // SHA-256 (hex) of the encoder and actor parameters, and their count.
  std::string ParamsSha256() const;
  int64_t num_parameters() const;

  struct Impl;

 private:
  explicit SacPolicy(std::unique_ptr<Impl> impl);
  friend class SacLearner;
  std::unique_ptr<Impl> impl_;
};

// `socnav export`: the networks acting needs (encoder and actor) of a learner checkpoint, with
// its header (config, observation settings, counters) under kind `sac_policy`, written
// atomically to `out`. A few hundred KB for the rays encoder; `sac:` loads it as it is.
void ExportPolicy(const std::filesystem::path& checkpoint, const std::filesystem::path& out);

// The sensor.* settings (YAML) a checkpoint or exported policy was trained with; "" for a
// checkpoint written before they were recorded.
std::string CheckpointSensorYaml(const std::filesystem::path& checkpoint);

// Weight averaging over checkpoints of one run (stochastic weight averaging, as in Izmailov et
// al. 2018): every network weight (encoder, actor, critics, targets) is the mean over
// `inputs`; the rest (optimisers, alpha, counters) is the last input's. `inputs` must share
// one architecture (Load says what differs otherwise). Written atomically to `out`, a learner
// checkpoint that `sac:` and --resume read.
void AverageCheckpoints(const std::vector<std::filesystem::path>& inputs,
                        const std::filesystem::path& out);

// Data-parallel training (learner/dist.h): the mean of a flattened gradient over the ranks, in
// place. Called from the thread that runs SacLearner::Update.
class GradientReducer {
 public:
  virtual ~GradientReducer() = default;
  virtual void AllReduceMean(float* data, int64_t n) = 0;
};

class SacLearner {
 public:
  // Resets torch's global seed to config.seed to draw the initial weights. Throws ConfigError
  // for an encoder that does not fit the spec or an unavailable device.
  SacLearner(const SacConfig& config, const ObsSpec& spec);
  ~SacLearner();
  SacLearner(const SacLearner&) = delete;
  SacLearner& operator=(const SacLearner&) = delete;

  // As SacPolicy::Act, with the learner's current networks.
  void Act(const ObsView& obs, int n, bool deterministic, float* actions);
  // One gradient step of the critics (with the Polyak update of the targets, which nothing
  // reads until the next update), the actor and alpha. The batch is split into
  // config().torch_threads row shards that run in parallel; their gradients sum to the
  // one-batch gradient (the same maths, up to float summation order), and the optimiser steps
  // split the parameters over the same threads.
  SacLosses Update(const ReplayBatch& batch);

  std::unique_ptr<SacPolicy> MakePolicy() const;
  void CopyPolicyTo(SacPolicy* policy) const;

  // The whole learner state (networks, targets, optimisers, alpha, counters) in one file,
  // written atomically: a header (format version, encoder, observation sizes, architecture
  // digest, the config) and a checksum over everything. Load refuses a file that is not a
  // learner checkpoint, is corrupt or truncated, or was built for another architecture or
  // observation, saying what does not match; optimiser settings (learning rates) may differ.
  void Save(const std::filesystem::path& path) const;
  void Load(const std::filesystem::path& path);
  std::string SaveToString() const;
  void LoadFromString(const std::string& data, const std::string& source);

  // Floating-point operations of one update in the actor's and critics' linear layers, counted
  // from their shapes at the configured batch: per row 4 A + 12 C, with A the actor's and C one
  // critic's forward pass (the target pass A + 2C; the critics' forward and backward 6C; the
  // actor's forward and backward 3A, through the critics 4C). An encoder's own layers and the
  // cloning term are not counted.
  double FlopsPerUpdate() const;
  // The float32 GEMM rate (GFLOP/s) of this machine at the learner's largest layer
  // (batch x hidden times hidden x hidden), each of the update's threads multiplying its
  // shard's rows at once, for about `seconds`: the ceiling FlopsPerUpdate() x updates/s is
  // measured against.
  double GemmGflops(double seconds);
  // The update's threads, for work beside it (ReplayBuffer::Sample's copy-out).
  ShardPool* pool();
  // Whether the encoder reads the maps (replay.Sample(..., learner.uses_maps()) skips them).
  bool uses_maps() const;
  // What the replay should keep per observation for this learner's updates: the `rays`
  // encoder's settings (ReplayBuffer's `rays`), else null.
  const RaysConfig* replay_rays() const;
  int64_t updates() const;
  double alpha() const;
  int64_t num_parameters() const;
  const SacConfig& config() const;
  const ObsSpec& spec() const;
  // Counters the training loop keeps with the learner (env steps, episodes, ...); saved and
  // loaded with it.
  std::map<std::string, int64_t>& counters();

  // Data parallelism over `world_size` ranks: Update averages each optimiser step's gradient
  // with `reducer` before stepping, and rank `rank` draws its rows of the update noise of the
  // whole effective batch (so N ranks on N batch shards equal one process on their union).
  void SetDataParallel(GradientReducer* reducer, int rank, int world_size);
  // SHA-256 (hex) of the network parameters (encoder, actor, critics, targets, log alpha):
  // what `socnav checkpoint info` prints as params_sha256.
  std::string ParamsSha256() const;

 private:
  friend void AverageCheckpoints(const std::vector<std::filesystem::path>&,
                                 const std::filesystem::path&);
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

// For tests: the actor's squashed-Gaussian sample for one observation, dim <= 8: the action
// tanh(mean + exp(log_std) eps) into action[dim]; returns log pi(action).
double SquashedGaussianSample(const float* mean, const float* log_std, const float* eps, int dim,
                              float* action);

}  // namespace socnav
