#pragma once
// Data-parallel training over torch.distributed's c10d (issue 18); torch-free header.
//
// A run of N ranks: every rank is a normal training process (its own envs, replay shard,
// collection and learner threads); rank 0 hosts the rendezvous (a c10d TCPStore at
// MASTER_ADDR:MASTER_PORT) and alone writes the run folder. Two Gloo process groups on that
// store: `grad`, used by the learner threads only (the SAC gradients, one flattened all-reduce
// per optimiser step), and `ctl`, used by the collection threads only (stop flags, metrics,
// checksums, the initial state). Collectives of one group are issued from one thread in the
// same order on every rank, so the two threads never interleave their sequence numbers.
//
// Liveness. Every rank bumps a heartbeat counter in the store (its own client, its own thread)
// twice a second. When a collective fails (a peer's socket closed, or dist.timeout_s passed),
// the rank looks for failure notes and stale heartbeats in the store and names the rank that
// went away; an unreachable store means rank 0 is gone.
//
// Launch: DistEnvFromEnvironment() reads torchrun's variables (RANK, WORLD_SIZE, LOCAL_RANK,
// LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT), else Slurm's (SLURM_PROCID, SLURM_NTASKS,
// SLURM_LOCALID, the first host of SLURM_JOB_NODELIST, a port from SLURM_JOB_ID unless
// MASTER_PORT is set); LaunchLocalRanks() is `--nprocs N`.
#include <cstdint>
#include <functional>
#include <memory>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/error.h"
#include "learner/sac.h"

namespace socnav {

// The `dist:` config section.
struct DistConfig {
  // Seconds a rank waits for a collective, the rendezvous or a peer before it stops with an
  // error naming the rank it lost.
  double timeout_s = 60;
  // At the end of the run every rank writes its final networks to <run folder>/rank<k>.ckpt
  // (`socnav checkpoint info` shows their params_sha256: they must agree).
  bool save_all_ranks = false;
  template <class V>
  void Visit(V& v) {
    v.Field("timeout_s", timeout_s, Range{1.0, 86400.0});
    v.Field("save_all_ranks", save_all_ranks);
  }
};

// A lost peer, an unreachable rendezvous, a checksum mismatch: one line, exit status 2.
class DistError : public Error {
 public:
  using Error::Error;
};

struct DistEnv {
  int rank = 0, world_size = 1, local_rank = 0, local_world_size = 1;
  std::string master_addr = "127.0.0.1";
  int master_port = 29500;
  std::string source;  // "torchrun", "slurm" or "" (one process)
  bool enabled() const { return world_size > 1; }
};

// From the variables named above; `getenv` is std::getenv unless a test passes its own.
// UsageError for inconsistent or malformed values (RANK without WORLD_SIZE, RANK >= WORLD_SIZE,
// no MASTER_ADDR, a bad port).
using GetenvFn = std::function<const char*(const char*)>;
DistEnv DistEnvFromEnvironment(const GetenvFn& getenv = nullptr);
// "host[5-9,11],other" -> "host5"; "node[001-004]" -> "node001"; "a,b" -> "a".
std::string FirstSlurmHost(const std::string& nodelist);

class DistGroup : public GradientReducer {
 public:
  // Joins the group: rank 0 starts the store and waits for the others, the others connect
  // (retrying) for up to timeout_s. DistError naming MASTER_ADDR:MASTER_PORT on failure.
  DistGroup(const DistEnv& env, double timeout_s);
  ~DistGroup() override;
  DistGroup(const DistGroup&) = delete;
  DistGroup& operator=(const DistGroup&) = delete;

  int rank() const { return env_.rank; }
  int size() const { return env_.world_size; }
  const DistEnv& env() const { return env_; }

  // The learner thread (`grad` group): the mean over ranks, in place; timed for EndUpdate.
  void AllReduceMean(float* data, int64_t n) override;
  // Closes one update's all-reduce time (the sum of its calls since the last EndUpdate).
  void EndUpdate();
  // The median of the per-update all-reduce times so far, in ms (0 before any).
  double MedianAllreduceMs();

  // The collection thread (`ctl` group).
  void SumInPlace(double* data, int n);
  void MaxInPlace(int64_t* data, int n);
  // Rank 0's `data` on every rank.
  std::string Broadcast(const std::string& data);
  // Stops with a DistError unless every rank passes the same `value` (what: for the message).
  void CheckSame(const std::string& value, const std::string& what);
  // Every rank waits until rank 0 has passed the same `tag` (which it does at once): for work
  // only rank 0 does (validation, checkpoints), however long it takes while rank 0 is alive.
  void WaitForRoot(const std::string& tag);
  // A failure of this rank, for the others' messages (best effort; rank 0 lingers a moment so
  // they can read it before its store goes away).
  void ReportFailure(const std::string& what);
  // The normal end: every rank checks in, rank 0 waits for them before its store goes away.
  void Finalize();

  struct Impl;

 private:
  [[noreturn]] void Lost(const std::exception& e, const char* during);
  DistEnv env_;
  std::unique_ptr<Impl> impl_;
};

// `socnav train|bench train ... --nprocs N`: starts N copies of this process's command line
// (less --nprocs) as ranks on 127.0.0.1 (a free port; RANK, WORLD_SIZE, LOCAL_RANK,
// LOCAL_WORLD_SIZE, MASTER_ADDR, MASTER_PORT), forwards SIGINT and SIGTERM to them (SIGUSR1
// as SIGTERM) and
// waits. Returns 0 when every rank succeeded, else the first failing rank's status (a rank
// killed by a signal: 128 + the signal), after giving the others `grace_s` to stop by themselves.
int LaunchLocalRanks(int nprocs, double grace_s);
// A port the kernel just handed out on 127.0.0.1 (free now, so a rendezvous can bind it).
int FreeLoopbackPort();

}  // namespace socnav
