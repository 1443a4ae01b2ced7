#include "learner/replay.h"

#include <unistd.h>

#include <array>
#include <cassert>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

#include "core/error.h"
#include "core/rng.h"
#include "engine/hdf5.h"

namespace socnav {
namespace {

constexpr const char* kReplayFormat = "socnav-replay";
constexpr int64_t kReplayVersion = 2;  // 1: the raw binary file before HDF5
constexpr int kHeaderFields = 11;
constexpr const char* kHeaderNames[kHeaderFields] = {
    "map_cells",  "vector_size",  "capacity", "rows",         "finals", "num_envs",
    "row_writes", "final_writes", "added",    "sample_calls", "serial"};
constexpr uint64_t kSampleStream = 0x5a3b1e;
// Per-row flags. kFlagDemo came later and reuses the byte, so older replay files load as
// holding no demonstrations.
constexpr uint8_t kFlagTerminated = 1, kFlagTruncated = 2, kFlagDemo = 4;

int64_t LocalBytes(const ObsSpec& s) { return (s.map_bytes() + 3) / 4; }
int64_t PedBytes(const ObsSpec& s) { return (s.map_bytes() + 7) / 8; }
// One pending row per env beyond the capacity: the observation whose transition is not known
// yet. With capacity >= num_envs a pending row is never overwritten before its Add.
int64_t RowsOf(const ReplayConfig& c, int num_envs) { return c.capacity + int64_t(num_envs); }
int64_t FinalsOf(const ReplayConfig& c, int num_envs) {
  const int64_t f = c.final_capacity > 0 ? c.final_capacity : c.capacity / 16 + 64;
  return std::max<int64_t>(f, 2 * int64_t(num_envs));
}
// Bytes of one observation and of the per-row bookkeeping (the layout of Store).
int64_t ObsBytes(const ObsSpec& s) {
  return LocalBytes(s) + PedBytes(s) + int64_t(s.vector_size) * 4;
}
constexpr int64_t kRowExtraBytes = 2 * 4 + 4 + 1 + 1 + 8 + 8 + 4 + 4;  // action..pos, members
constexpr int64_t kFinalExtraBytes = 8 + 8;

std::string GiB(int64_t bytes) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.2f GiB", double(bytes) / double(1LL << 30));
  return buf;
}

// Lookup tables: one packed byte to its 4 local-map codes or 8 pedestrian bits.
struct UnpackTables {
  std::array<uint32_t, 256> local;
  std::array<uint64_t, 256> ped;
  UnpackTables() {
    for (int b = 0; b < 256; ++b) {
      uint8_t c[4], p[8];
      for (int i = 0; i < 4; ++i) c[i] = uint8_t((b >> (2 * i)) & 3);
      for (int i = 0; i < 8; ++i) p[i] = uint8_t((b >> i) & 1);
      std::memcpy(&local[size_t(b)], c, 4);
      std::memcpy(&ped[size_t(b)], p, 8);
    }
  }
};
const UnpackTables& Tables() {
  static const UnpackTables t;
  return t;
}

// Streaming 64-bit checksum of everything written or read.
class Hasher {
 public:
  void Update(const void* data, size_t n) {
    const uint8_t* p = static_cast<const uint8_t*>(data);
    for (; n >= 8; n -= 8, p += 8) {
      uint64_t w;
      std::memcpy(&w, p, 8);
      h_ = (h_ ^ w) * 0x100000001b3ULL;
      h_ ^= h_ >> 29;
    }
    for (; n > 0; --n, ++p) h_ = (h_ ^ *p) * 0x100000001b3ULL;
  }
  uint64_t value() const { return Mix64(h_); }

 private:
  uint64_t h_ = 0xcbf29ce484222325ULL;
};

}  // namespace

void PackLocalMap(const uint8_t* codes, int64_t cells, uint8_t* packed) {
  const int64_t full = cells / 4;
  for (int64_t i = 0; i < full; ++i) {
    const uint8_t* c = codes + 4 * i;
    packed[i] = uint8_t((c[0] & 3) | (c[1] & 3) << 2 | (c[2] & 3) << 4 | (c[3] & 3) << 6);
  }
  if (cells % 4) {
    uint8_t b = 0;
    for (int64_t j = 0; j < cells % 4; ++j) b |= uint8_t((codes[4 * full + j] & 3) << (2 * j));
    packed[full] = b;
  }
}

void UnpackLocalMap(const uint8_t* packed, int64_t cells, uint8_t* codes) {
  const auto& t = Tables().local;
  const int64_t full = cells / 4;
  for (int64_t i = 0; i < full; ++i) std::memcpy(codes + 4 * i, &t[packed[i]], 4);
  for (int64_t j = 0; j < cells % 4; ++j) codes[4 * full + j] = (packed[full] >> (2 * j)) & 3;
}

void PackPedMap(const uint8_t* bits, int64_t cells, uint8_t* packed) {
  const int64_t full = cells / 8;
  for (int64_t i = 0; i < full; ++i) {
    const uint8_t* c = bits + 8 * i;
    uint8_t b = 0;
    for (int j = 0; j < 8; ++j) b |= uint8_t((c[j] != 0) << j);
    packed[i] = b;
  }
  if (cells % 8) {
    uint8_t b = 0;
    for (int64_t j = 0; j < cells % 8; ++j) b |= uint8_t((bits[8 * full + j] != 0) << j);
    packed[full] = b;
  }
}

void UnpackPedMap(const uint8_t* packed, int64_t cells, uint8_t* bits) {
  const auto& t = Tables().ped;
  const int64_t full = cells / 8;
  for (int64_t i = 0; i < full; ++i) std::memcpy(bits + 8 * i, &t[packed[i]], 8);
  for (int64_t j = 0; j < cells % 8; ++j) bits[8 * full + j] = (packed[full] >> j) & 1;
}

void ClassifyTransitions(const BatchEnv& env, const ReplayConfig& config, uint8_t* kinds) {
  const int n = env.num_envs();
  for (int e = 0; e < n; ++e) {
    if (env.info()[e] & kInfoPedCollision) {
      kinds[e] = kKindCollision;
      continue;
    }
    const bool ended = env.terminated()[e] || env.truncated()[e];
    const double d = ended ? env.final_nearest_visible_m(e) : env.nearest_visible_m(e);
    kinds[e] = d <= config.near_ped_m ? kKindNearPed : kKindOther;
  }
}

void ReplayBatch::Resize(int batch, const ObsSpec& spec, bool maps, int features) {
  size = batch;
  has_maps = maps;
  const size_t m = maps ? size_t(batch) * size_t(spec.map_bytes()) : 0;
  const size_t v = size_t(batch) * size_t(spec.vector_size);
  local_maps.resize(m);
  ped_maps.resize(m);
  next_local_maps.resize(m);
  next_ped_maps.resize(m);
  vector_obs.resize(v);
  next_vector_obs.resize(v);
  rays.resize(size_t(batch) * size_t(features));
  next_rays.resize(size_t(batch) * size_t(features));
  actions.resize(size_t(batch) * 2);
  rewards.resize(size_t(batch));
  terminated.resize(size_t(batch));
  kinds.resize(size_t(batch));
  demos.resize(size_t(batch));
}

// Flat arrays, allocated uninitialised so that untouched capacity costs no resident memory.
struct ReplayBuffer::Store {
  template <class T>
  static std::unique_ptr<T[]> Make(int64_t n) {
    return std::make_unique_for_overwrite<T[]>(size_t(std::max<int64_t>(n, 1)));
  }
  std::unique_ptr<uint8_t[]> local, ped, flags, kind;
  std::unique_ptr<float[]> vec, action, reward;
  std::unique_ptr<int64_t[]> next;  // >= 0: row of the next observation; < 0: -(final slot + 1)
  std::unique_ptr<uint64_t[]> serial;
  std::unique_ptr<int32_t[]> pos;  // position in members_[kind], -1 when not a transition
  std::unique_ptr<uint8_t[]> f_local, f_ped;
  std::unique_ptr<float[]> f_vec;
  std::unique_ptr<float[]> rays, f_rays;  // [rows or finals, features] when kept
  std::unique_ptr<int64_t[]> f_owner;
  std::unique_ptr<uint64_t[]> f_owner_serial;
};

int64_t ReplayBuffer::RequiredBytes(const ReplayConfig& config, const ObsSpec& spec, int num_envs,
                                    const RaysConfig* rays) {
  const int64_t features =
      rays && spec.map_cells > 0 ? int64_t(RayFeatures(*rays, spec.map_cells).size()) : 0;
  return BytesFor(config, spec, num_envs, features);
}

int64_t ReplayBuffer::BytesFor(const ReplayConfig& config, const ObsSpec& spec, int num_envs,
                               int64_t ray_features) {
  const int64_t features = 4 * ray_features;
  return RowsOf(config, num_envs) * (ObsBytes(spec) + features + kRowExtraBytes) +
         FinalsOf(config, num_envs) * (ObsBytes(spec) + features + kFinalExtraBytes);
}

int64_t ReplayBuffer::AvailableBytes() {
  std::ifstream in("/proc/meminfo");
  std::string key;
  int64_t kb = 0;
  std::string unit;
  while (in >> key >> kb >> unit)
    if (key == "MemAvailable:") return kb * 1024;
  return -1;
}

ReplayBuffer::ReplayBuffer(const ReplayConfig& config, const ObsSpec& spec, int num_envs,
                           const RaysConfig* rays)
    : config_(config), spec_(spec), num_envs_(num_envs) {
  if (num_envs < 1) throw ConfigError("replay: needs at least one env");
  if (config.capacity < num_envs)
    throw ConfigError("replay.capacity=" + std::to_string(config.capacity) +
                      " is below the number of envs (" + std::to_string(num_envs) + ")");
  if (spec.map_cells < 0 || spec.vector_size < 1) throw ConfigError("replay: bad observation spec");
  if (rays && spec.map_cells == 0) throw ConfigError("replay: ray features need ego maps");
  if (rays) rays_ = std::make_unique<RayFeatures>(*rays, spec.map_cells);
  rows_ = RowsOf(config, num_envs);
  if (rows_ >= std::numeric_limits<int32_t>::max())
    throw ConfigError("replay.capacity: at most 2,000,000,000 transitions");
  finals_ = FinalsOf(config, num_envs);
  local_bytes_ = LocalBytes(spec);
  ped_bytes_ = PedBytes(spec);
  const int64_t need = BytesFor(config, spec, num_envs, ray_features());
  const int64_t avail = AvailableBytes();
  if (avail >= 0 && need > avail) {
    const int64_t per = ObsBytes(spec) + 4 * ray_features() + kRowExtraBytes;
    throw ConfigError("replay.capacity=" + std::to_string(config.capacity) + " needs " + GiB(need) +
                      " (" + std::to_string(per) + " bytes per transition) but only " + GiB(avail) +
                      " is available (MemAvailable); lower replay.capacity to at most " +
                      std::to_string(std::max<int64_t>(0, avail * 8 / 10 / per)));
  }
  s_ = std::make_unique<Store>();
  s_->local = Store::Make<uint8_t>(rows_ * local_bytes_);
  s_->ped = Store::Make<uint8_t>(rows_ * ped_bytes_);
  s_->vec = Store::Make<float>(rows_ * spec.vector_size);
  s_->action = Store::Make<float>(rows_ * 2);
  s_->reward = Store::Make<float>(rows_);
  s_->flags = Store::Make<uint8_t>(rows_);
  s_->kind = Store::Make<uint8_t>(rows_);
  s_->next = Store::Make<int64_t>(rows_);
  s_->serial = Store::Make<uint64_t>(rows_);
  s_->pos = Store::Make<int32_t>(rows_);
  s_->f_local = Store::Make<uint8_t>(finals_ * local_bytes_);
  s_->f_ped = Store::Make<uint8_t>(finals_ * ped_bytes_);
  s_->f_vec = Store::Make<float>(finals_ * spec.vector_size);
  s_->f_owner = Store::Make<int64_t>(finals_);
  s_->f_owner_serial = Store::Make<uint64_t>(finals_);
  const int64_t fs = ray_features();
  s_->rays = Store::Make<float>(rows_ * fs);
  s_->f_rays = Store::Make<float>(finals_ * fs);
  std::memset(s_->f_rays.get(), 0, sizeof(float) * size_t(finals_ * fs));
  // The final observations fill one per ended episode, which takes hours at the default
  // capacity: left lazy, their pages made resident memory creep up long after the main ring was
  // full (about 4 KB per episode). Touched now, the run's memory is flat once the ring is full.
  std::memset(s_->f_local.get(), 0, size_t(finals_ * local_bytes_));
  std::memset(s_->f_ped.get(), 0, size_t(finals_ * ped_bytes_));
  std::memset(s_->f_vec.get(), 0, sizeof(float) * size_t(finals_ * spec.vector_size));
  members_.resize(kNumTransitionKinds);
  pending_row_.assign(size_t(num_envs), -1);
  pending_serial_.assign(size_t(num_envs), 0);
}

ReplayBuffer::~ReplayBuffer() = default;

std::string ReplayBuffer::Describe() const {
  const int64_t bytes = BytesFor(config_, spec_, num_envs_, ray_features());
  std::ostringstream s;
  s << "replay: " << config_.capacity << " transitions x "
    << (ObsBytes(spec_) + 4 * ray_features() + kRowExtraBytes)
    << " bytes (maps packed 2+1 bits per cell"
    << (rays_ ? ", " + std::to_string(ray_features()) + " ray features" : std::string()) << ") + "
    << finals_ << " final observations = " << GiB(bytes) << ", sampling " << config_.sampling;
  return s.str();
}

int64_t ReplayBuffer::size() const {
  int64_t n = 0;
  for (const auto& m : members_) n += int64_t(m.size());
  return n;
}

void ReplayBuffer::Unlink(int64_t row) {
  const int32_t p = s_->pos[row];
  if (p < 0) return;
  auto& list = members_[s_->kind[row]];
  const int32_t last = list.back();
  list[size_t(p)] = last;
  s_->pos[last] = p;
  list.pop_back();
  s_->pos[row] = -1;
}

void ReplayBuffer::Link(int64_t row, int kind) {
  s_->kind[row] = uint8_t(kind);
  auto& list = members_[size_t(kind)];
  s_->pos[row] = int32_t(list.size());
  list.push_back(int32_t(row));
}

int64_t ReplayBuffer::NewRow(const ObsView& obs, int env) {
  const int64_t row = row_writes_ % rows_;
  // The oldest row goes; the transition before it (same env) went earlier, so none points here.
  if (row_writes_ >= rows_) Unlink(row);
  ++row_writes_;
  const int64_t cells = spec_.map_bytes();
  if (cells > 0) {
    PackLocalMap(obs.local_maps + env * cells, cells, &s_->local[row * local_bytes_]);
    PackPedMap(obs.ped_maps + env * cells, cells, &s_->ped[row * ped_bytes_]);
  }
  std::memcpy(&s_->vec[row * spec_.vector_size], obs.vector_obs + env * spec_.vector_size,
              sizeof(float) * size_t(spec_.vector_size));
  if (rays_) ComputeRays(obs, env, &s_->rays[row * ray_features()]);
  // What Add fills in later starts defined, so a checkpoint never stores stale bytes for the
  // rows still waiting for their step.
  s_->action[2 * row] = s_->action[2 * row + 1] = 0.0f;
  s_->reward[row] = 0.0f;
  s_->next[row] = 0;
  s_->pos[row] = -1;
  s_->flags[row] = 0;
  s_->serial[row] = ++serial_;
  return row;
}

void ReplayBuffer::Start(const ObsView& obs) {
  for (int e = 0; e < num_envs_; ++e) {
    pending_row_[size_t(e)] = NewRow(obs, e);
    pending_serial_[size_t(e)] = serial_;
  }
}

void ReplayBuffer::Add(const float* actions, const float* rewards, const uint8_t* terminated,
                       const uint8_t* truncated, const ObsView& obs, const ObsView& final_obs,
                       const uint8_t* kinds, const uint8_t* demos) {
  if (pending_row_[0] < 0) throw Error("replay: Add before Start");
  const int64_t cells = spec_.map_bytes();
  for (int e = 0; e < num_envs_; ++e) {
    const int64_t row = pending_row_[size_t(e)];
    const bool alive = s_->serial[row] == pending_serial_[size_t(e)];
    const bool ended = terminated[e] || truncated[e];
    if (alive) {
      s_->action[2 * row] = actions[2 * e];
      s_->action[2 * row + 1] = actions[2 * e + 1];
      s_->reward[row] = rewards[e];
      s_->flags[row] =
          uint8_t((terminated[e] ? kFlagTerminated : 0) | (truncated[e] ? kFlagTruncated : 0) |
                  (demos && demos[e] ? kFlagDemo : 0));
    }
    if (ended && alive) {
      // The next observation is the final one; its slot's previous owner loses its transition.
      const int64_t f = final_writes_++ % finals_;
      if (final_writes_ > finals_) {
        const int64_t owner = s_->f_owner[f];
        if (s_->serial[owner] == s_->f_owner_serial[f]) Unlink(owner);
      }
      if (cells > 0) {
        PackLocalMap(final_obs.local_maps + e * cells, cells, &s_->f_local[f * local_bytes_]);
        PackPedMap(final_obs.ped_maps + e * cells, cells, &s_->f_ped[f * ped_bytes_]);
      }
      std::memcpy(&s_->f_vec[f * spec_.vector_size], final_obs.vector_obs + e * spec_.vector_size,
                  sizeof(float) * size_t(spec_.vector_size));
      if (rays_) ComputeRays(final_obs, e, &s_->f_rays[f * ray_features()]);
      s_->f_owner[f] = row;
      s_->f_owner_serial[f] = s_->serial[row];
      s_->next[row] = -(f + 1);
    }
    const int64_t next = NewRow(obs, e);
    pending_row_[size_t(e)] = next;
    pending_serial_[size_t(e)] = serial_;
    if (!alive) continue;
    if (!ended) s_->next[row] = next;
    Link(row, kinds ? std::min<int>(kinds[e], kNumTransitionKinds - 1) : kKindOther);
    ++added_;
  }
}

void ReplayBuffer::Sample(int batch, ReplayBatch* out, bool maps, ShardPool* pool) {
  const int64_t total = size();
  if (total <= 0) throw Error("replay: Sample from an empty buffer");
  // A buffer with ray features hands them out instead of the maps.
  out->Resize(batch, spec_, maps && !rays_, maps ? ray_features() : 0);
  Rng rng(config_.seed, kSampleStream, uint64_t(sample_calls_++));
  // Class weights: counts (uniform) or counts x priority (the paper's reward-type priorities).
  double w[kNumTransitionKinds];
  const double prio[kNumTransitionKinds] = {config_.priority_other, config_.priority_near_ped,
                                            config_.priority_collision};
  double wsum = 0;
  for (int k = 0; k < kNumTransitionKinds; ++k) {
    w[k] = double(members_[size_t(k)].size()) * (config_.sampling == "uniform" ? 1.0 : prio[k]);
    wsum += w[k];
  }
  if (!(wsum > 0)) throw Error("replay: every stored transition has priority 0");
  // The rows are drawn in order (the stream does not depend on the threads), then copied out,
  // split over the pool's threads: unpacking the maps is most of a sample's time.
  drawn_rows_.resize(size_t(batch));
  drawn_kinds_.resize(size_t(batch));
  for (int b = 0; b < batch; ++b) {
    double u = rng.Uniform() * wsum;
    int k = -1;
    for (int j = 0; j < kNumTransitionKinds; ++j) {
      if (!(w[j] > 0)) continue;
      k = j;
      if (u < w[j]) break;
      u -= w[j];
    }
    const auto& list = members_[size_t(k)];
    drawn_rows_[size_t(b)] = list[size_t(rng.Below(list.size()))];
    drawn_kinds_[size_t(b)] = uint8_t(k);
  }
  if (!pool) {
    CopyRows(0, batch, out->has_maps, out);
    return;
  }
  const int n = pool->shards();
  pool->Run([&](int s) { CopyRows(batch * s / n, batch * (s + 1) / n, out->has_maps, out); });
}

void ReplayBuffer::ComputeRays(const ObsView& obs, int env, float* out) const {
  const int64_t cells = spec_.map_bytes();
  rays_->Compute(obs.local_maps + env * cells, obs.ped_maps + env * cells, 1, out);
}

// The features are not in the file: they follow from the maps, here as Add computed them.
void ReplayBuffer::RecomputeRays() {
  if (!rays_) return;
  const int64_t cells = spec_.map_bytes(), fs = ray_features();
  std::vector<uint8_t> local(static_cast<size_t>(cells)), ped(static_cast<size_t>(cells));
  const ObsView one{local.data(), ped.data(), nullptr};
  auto redo = [&](const uint8_t* packed_local, const uint8_t* packed_ped, float* out) {
    UnpackLocalMap(packed_local, cells, local.data());
    UnpackPedMap(packed_ped, cells, ped.data());
    ComputeRays(one, 0, out);
  };
  for (int64_t r = 0; r < std::min(row_writes_, rows_); ++r)
    redo(&s_->local[r * local_bytes_], &s_->ped[r * ped_bytes_], &s_->rays[r * fs]);
  for (int64_t f = 0; f < std::min(final_writes_, finals_); ++f)
    redo(&s_->f_local[f * local_bytes_], &s_->f_ped[f * ped_bytes_], &s_->f_rays[f * fs]);
}

void ReplayBuffer::CopyRows(int lo, int hi, bool maps, ReplayBatch* out) const {
  const int64_t cells = spec_.map_bytes();
  const int vs = spec_.vector_size;
  for (int b = lo; b < hi; ++b) {
    const int64_t row = drawn_rows_[size_t(b)];
    const int64_t next = s_->next[row];
    const int64_t f = next < 0 ? -next - 1 : -1;
    if (cells > 0 && maps) {
      UnpackLocalMap(&s_->local[row * local_bytes_], cells, &out->local_maps[size_t(b * cells)]);
      UnpackPedMap(&s_->ped[row * ped_bytes_], cells, &out->ped_maps[size_t(b * cells)]);
      const uint8_t* nl = f >= 0 ? &s_->f_local[f * local_bytes_] : &s_->local[next * local_bytes_];
      const uint8_t* np = f >= 0 ? &s_->f_ped[f * ped_bytes_] : &s_->ped[next * ped_bytes_];
      UnpackLocalMap(nl, cells, &out->next_local_maps[size_t(b * cells)]);
      UnpackPedMap(np, cells, &out->next_ped_maps[size_t(b * cells)]);
    }
    std::memcpy(&out->vector_obs[size_t(b * vs)], &s_->vec[row * vs], sizeof(float) * size_t(vs));
    const float* nv = f >= 0 ? &s_->f_vec[f * vs] : &s_->vec[next * vs];
    std::memcpy(&out->next_vector_obs[size_t(b * vs)], nv, sizeof(float) * size_t(vs));
    if (!out->rays.empty()) {
      const int64_t fs = ray_features();
      std::memcpy(&out->rays[size_t(b * fs)], &s_->rays[row * fs], sizeof(float) * size_t(fs));
      const float* nr = f >= 0 ? &s_->f_rays[f * fs] : &s_->rays[next * fs];
      std::memcpy(&out->next_rays[size_t(b * fs)], nr, sizeof(float) * size_t(fs));
    }
    out->actions[size_t(2 * b)] = s_->action[2 * row];
    out->actions[size_t(2 * b + 1)] = s_->action[2 * row + 1];
    out->rewards[size_t(b)] = s_->reward[row];
    out->terminated[size_t(b)] = (s_->flags[row] & kFlagTerminated) ? 1 : 0;
    out->kinds[size_t(b)] = drawn_kinds_[size_t(b)];
    out->demos[size_t(b)] = (s_->flags[row] & kFlagDemo) ? 1 : 0;
  }
}

// The file: HDF5 (engine/hdf5.h), one dataset per array and the counters as attributes, so a
// replay can be inspected with h5ls/h5py; a checksum over the datasets' bytes (attribute
// "checksum") catches corruption that HDF5 itself does not see.
namespace {
constexpr const char* kMemberNames[kNumTransitionKinds] = {"members_other", "members_near_ped",
                                                           "members_collision"};
}  // namespace

void ReplayBuffer::Save(const std::filesystem::path& path) const {
  std::error_code ec;
  if (path.has_parent_path()) std::filesystem::create_directories(path.parent_path(), ec);
  const std::string tmp = path.string() + ".tmp." + std::to_string(::getpid());
  try {
    h5::File f = h5::File::Create(tmp);
    Hasher hash;
    auto put = [&](const char* name, const auto* data, std::vector<size_t> dims) {
      size_t n = 1;
      for (size_t d : dims) n *= d;
      hash.Update(data, n * sizeof(*data));
      f.Write(name, data, dims);
    };
    f.SetAttr("format", kReplayFormat);
    f.SetAttr("version", int64_t(kReplayVersion));
    const int64_t header[] = {spec_.map_cells, spec_.vector_size, config_.capacity, rows_,
                              finals_,         num_envs_,         row_writes_,      final_writes_,
                              added_,          sample_calls_,     int64_t(serial_)};
    for (int i = 0; i < kHeaderFields; ++i) f.SetAttr(kHeaderNames[i], header[i]);
    const size_t n = size_t(num_envs_);
    put("pending_row", pending_row_.data(), {n});
    put("pending_serial", pending_serial_.data(), {n});
    for (int k = 0; k < kNumTransitionKinds; ++k)
      put(kMemberNames[k], members_[size_t(k)].data(), {members_[size_t(k)].size()});
    // Only the rows written so far hold data.
    const size_t r = size_t(std::min(row_writes_, rows_)),
                 fn = size_t(std::min(final_writes_, finals_));
    const size_t vs = size_t(spec_.vector_size), lb = size_t(local_bytes_), pb = size_t(ped_bytes_);
    put("local_maps", s_->local.get(), {r, lb});
    put("ped_maps", s_->ped.get(), {r, pb});
    put("vector_obs", s_->vec.get(), {r, vs});
    put("actions", s_->action.get(), {r, 2});
    put("rewards", s_->reward.get(), {r});
    put("flags", s_->flags.get(), {r});
    put("kinds", s_->kind.get(), {r});
    put("next", s_->next.get(), {r});
    put("serial", s_->serial.get(), {r});
    put("member_pos", s_->pos.get(), {r});
    put("final_local_maps", s_->f_local.get(), {fn, lb});
    put("final_ped_maps", s_->f_ped.get(), {fn, pb});
    put("final_vector_obs", s_->f_vec.get(), {fn, vs});
    put("final_owner", s_->f_owner.get(), {fn});
    put("final_owner_serial", s_->f_owner_serial.get(), {fn});
    f.SetAttr("checksum", int64_t(hash.value()));
    f.Flush();
    f.Close();
  } catch (...) {
    std::remove(tmp.c_str());
    throw;
  }
  if (std::rename(tmp.c_str(), path.c_str()) != 0) {
    std::remove(tmp.c_str());
    throw InputError(path.string(), std::string("rename failed: ") + std::strerror(errno));
  }
}

void ReplayBuffer::Load(const std::filesystem::path& path) {
  const std::string p = path.string();
  std::error_code ec;
  if (!std::filesystem::exists(path, ec)) throw MissingFileError(p, "no such file");
  // Counters go into locals first so a failed load leaves an empty, consistent buffer.
  auto clear = [&] {
    for (auto& m : members_) m.clear();
    row_writes_ = final_writes_ = added_ = sample_calls_ = 0;
    serial_ = 0;
    std::fill(pending_row_.begin(), pending_row_.end(), -1);
  };
  int64_t h[kHeaderFields];
  try {
    const h5::File f = h5::File::Open(path);
    if (!f.HasAttr("format") || f.StringAttr("format") != kReplayFormat)
      throw InputError(p, "not a socnav replay file");
    const int64_t version = f.IntAttr("version");
    if (version != kReplayVersion)
      throw InputError(p, "replay format version " + std::to_string(version) +
                              ", this build reads " + std::to_string(kReplayVersion));
    for (int i = 0; i < kHeaderFields; ++i) h[i] = f.IntAttr(kHeaderNames[i]);
    const int64_t mine[] = {spec_.map_cells, spec_.vector_size, config_.capacity,
                            rows_,           finals_,           num_envs_};
    for (int i = 0; i < 6; ++i)
      if (h[i] != mine[i])
        throw InputError(p, std::string("replay mismatch: ") +
                                (i == 2 ? "replay.capacity" : kHeaderNames[i]) + " is " +
                                std::to_string(h[i]) + " in the file, " + std::to_string(mine[i]) +
                                " here");
    const int64_t row_writes = h[6], final_writes = h[7];
    if (row_writes < 0 || final_writes < 0) throw InputError(p, "corrupt replay header");
    clear();
    Hasher hash;
    auto get = [&](const char* name, auto* data, size_t n) {
      f.ReadTo(name, data, n);
      hash.Update(data, n * sizeof(*data));
    };
    const size_t n = size_t(num_envs_);
    get("pending_row", pending_row_.data(), n);
    get("pending_serial", pending_serial_.data(), n);
    for (int k = 0; k < kNumTransitionKinds; ++k) {
      const std::vector<size_t> shape = f.Shape(kMemberNames[k]);
      if (shape.size() != 1 || shape[0] > size_t(rows_))
        throw InputError(p, "corrupt replay member list");
      members_[size_t(k)].resize(shape[0]);
      get(kMemberNames[k], members_[size_t(k)].data(), shape[0]);
    }
    const size_t r = size_t(std::min(row_writes, rows_)),
                 fn = size_t(std::min(final_writes, finals_));
    const size_t vs = size_t(spec_.vector_size), lb = size_t(local_bytes_), pb = size_t(ped_bytes_);
    get("local_maps", s_->local.get(), r * lb);
    get("ped_maps", s_->ped.get(), r * pb);
    get("vector_obs", s_->vec.get(), r * vs);
    get("actions", s_->action.get(), r * 2);
    get("rewards", s_->reward.get(), r);
    get("flags", s_->flags.get(), r);
    get("kinds", s_->kind.get(), r);
    get("next", s_->next.get(), r);
    get("serial", s_->serial.get(), r);
    get("member_pos", s_->pos.get(), r);
    get("final_local_maps", s_->f_local.get(), fn * lb);
    get("final_ped_maps", s_->f_ped.get(), fn * pb);
    get("final_vector_obs", s_->f_vec.get(), fn * vs);
    get("final_owner", s_->f_owner.get(), fn);
    get("final_owner_serial", s_->f_owner_serial.get(), fn);
    if (!f.HasAttr("checksum") || uint64_t(f.IntAttr("checksum")) != hash.value())
      throw InputError(p, "replay checksum mismatch: the file is corrupt");
  } catch (const InputError&) {
    clear();
    throw;
  }
  row_writes_ = h[6];
  final_writes_ = h[7];
  added_ = h[8];
  sample_calls_ = h[9];
  serial_ = uint64_t(h[10]);
  RecomputeRays();
}

}  // namespace socnav
