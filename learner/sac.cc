// SAC networks, update, inference and checkpoints: the only translation unit with torch.
#include "learner/sac.h"

#include <dlfcn.h>
#include <malloc.h>
#include <openssl/evp.h>
#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "envs/sensor.h"
#include "learner/checkpoint_info.h"
#include "learner/rays.h"

namespace socnav {
namespace {

namespace nn = torch::nn;
using torch::Tensor;

constexpr int kActionDim = 2;
constexpr char kCkptMagic[8] = {'S', 'N', 'S', 'A', 'C', 'C', 'K', 'P'};
constexpr uint32_t kCkptVersion = 1;
constexpr char kPolicyKind[] = "sac_policy";  // an actor-only export
// Noise streams (Rng k1): the learner's updates and acting, a policy copy's acting.
constexpr uint64_t kUpdateStream = 0x0d;
constexpr uint64_t kLearnerActStream = 0xac;
constexpr uint64_t kPolicyActStream = 0x90;

torch::Device ResolveDevice(const std::string& name) {
  if (name == "cuda") {
    if (!torch::cuda::is_available())
      throw ConfigError(
          "learner.device=cuda: this libtorch sees no CUDA device (a CPU-only build or no GPU "
          "visible); use learner.device=cpu");
    return torch::Device(torch::kCUDA, 0);
  }
  return torch::Device(torch::kCPU);
}

// ---------------------------------------------------------------------------------------------
// Encoders. Input: what Prepare put on the device; output: [B, out_dim] features.
struct EncoderInput {
  Tensor local, ped;  // uint8 [B, 1, N, N] codes (map encoders)
  Tensor rays;        // float [B, rays] (rays encoder)
  Tensor vec;         // float [B, V]
};

class EncoderBase : public nn::Module {
 public:
  virtual Tensor Forward(const EncoderInput& in) = 0;
  virtual bool has_weights() const { return false; }
  int64_t out_dim = 0;
};

// Local codes 0/1/2 -> 0 (unknown), +1 (free), -1 (occupied), exactly: 2.5 c - 1.5 c^2.
Tensor DecodeLocal(const Tensor& codes) {
  const Tensor c = codes.to(torch::kFloat);
  return c * (2.5f - 1.5f * c);
}

class VectorEncoder : public EncoderBase {
 public:
  explicit VectorEncoder(const ObsSpec& spec) { out_dim = spec.vector_size; }
  Tensor Forward(const EncoderInput& in) override { return in.vec; }
};

class RaysEncoder : public EncoderBase {
 public:
  RaysEncoder(const ObsSpec& spec, int rays) { out_dim = rays + spec.vector_size; }
  Tensor Forward(const EncoderInput& in) override { return torch::cat({in.rays, in.vec}, 1); }
};

class CnnEncoder : public EncoderBase {
 public:
  CnnEncoder(const ObsSpec& spec, int feature_dim) {
    conv1_ = register_module("conv1", nn::Conv2d(nn::Conv2dOptions(2, 16, 8).stride(4)));
    conv2_ = register_module("conv2", nn::Conv2d(nn::Conv2dOptions(16, 32, 4).stride(2)));
    conv3_ = register_module("conv3", nn::Conv2d(nn::Conv2dOptions(32, 32, 3).stride(1)));
    int s = (spec.map_cells - 8) / 4 + 1;
    s = (s - 4) / 2 + 1;
    s = s - 2;
    if (s < 1) throw ConfigError("learner.encoder=cnn: the maps are too small for its kernels");
    fc_ = register_module("fc", nn::Linear(int64_t(32) * s * s, feature_dim));
    norm_ = register_module("norm", nn::LayerNorm(nn::LayerNormOptions({feature_dim})));
    out_dim = feature_dim + spec.vector_size;
  }
  bool has_weights() const override { return true; }
  Tensor Forward(const EncoderInput& in) override {
    Tensor x = torch::cat({DecodeLocal(in.local), in.ped.to(torch::kFloat)}, 1);
    x = torch::relu(conv1_(x));
    x = torch::relu(conv2_(x));
    x = torch::relu(conv3_(x));
    // LayerNorm + tanh bound the features whatever the conv scale (pixel-SAC practice).
    x = torch::tanh(norm_(fc_(x.flatten(1))));
    return torch::cat({x, in.vec}, 1);
  }

 private:
  nn::Conv2d conv1_{nullptr}, conv2_{nullptr}, conv3_{nullptr};
  nn::Linear fc_{nullptr};
  nn::LayerNorm norm_{nullptr};
};

// The paper's encoder (reference notes 6.1), with our 26-float vector split into its parts.
class PaperEncoder : public EncoderBase {
 public:
  PaperEncoder(const ObsSpec& spec, int feature_dim) {
    if (spec.vector_size != kVectorObsSize)
      throw ConfigError(
          "learner.encoder=paper needs the protocol's 26-float vector observation "
          "(no appended sensor.memory slots)");
    const int64_t f = feature_dim;
    for (int m = 0; m < 2; ++m) {
      const std::string p = m == 0 ? "local_" : "ped_";
      auto& c = cnn_[m];
      c.conv1 = register_module(p + "conv1", nn::Conv2d(nn::Conv2dOptions(1, 64, 5).stride(2)));
      c.conv2 = register_module(p + "conv2", nn::Conv2d(nn::Conv2dOptions(64, 64, 5).stride(1)));
      c.conv3 = register_module(p + "conv3", nn::Conv2d(nn::Conv2dOptions(64, 32, 3).stride(2)));
      int s = (spec.map_cells - 5) / 2 + 1;
      s = s - 4;
      s = (s - 3) / 2 + 1;
      if (s < 1) throw ConfigError("learner.encoder=paper: the maps are too small");
      c.fc = register_module(p + "fc", nn::Linear(int64_t(32) * s * s, f));
    }
    goal_ = register_module("goal", nn::Linear(2, f));
    waypoints_ = register_module("waypoints", nn::Linear(2 * kObsWaypoints, f));
    action_ = register_module("action", nn::Linear(2, f));
    peds_ = register_module("peds", nn::Linear(kObsPeds * kObsPedFields, f));
    fuse_ = register_module("fuse", nn::Linear(6 * f, f));
    out_dim = f;
  }
  bool has_weights() const override { return true; }
  Tensor Forward(const EncoderInput& in) override {
    auto map = [](Cnn& c, const Tensor& x) {
      Tensor y = torch::relu(c.conv1(x));
      y = torch::relu(c.conv2(y));
      y = torch::relu(c.conv3(y));
      return torch::relu(c.fc(y.flatten(1)));
    };
    const Tensor& v = in.vec;
    const Tensor parts[] = {
        torch::relu(goal_(v.narrow(1, kObsGoalOffset, 2))),
        torch::relu(waypoints_(v.narrow(1, kObsWaypointOffset, 2 * kObsWaypoints))),
        map(cnn_[0], DecodeLocal(in.local)),
        torch::relu(action_(v.narrow(1, kObsPrevActionOffset, 2))),
        map(cnn_[1], in.ped.to(torch::kFloat) * -2.f + 1.f),  // free +1, pedestrian -1
        torch::relu(peds_(v.narrow(1, kObsPedOffset, kObsPeds * kObsPedFields)))};
    return torch::relu(fuse_(torch::cat(parts, 1)));
  }

 private:
  struct Cnn {
    nn::Conv2d conv1{nullptr}, conv2{nullptr}, conv3{nullptr};
    nn::Linear fc{nullptr};
  };
  Cnn cnn_[2];
  nn::Linear goal_{nullptr}, waypoints_{nullptr}, action_{nullptr}, peds_{nullptr}, fuse_{nullptr};
};

std::shared_ptr<EncoderBase> MakeEncoder(const SacConfig& c, const ObsSpec& spec) {
  if (c.encoder == "vector") return std::make_shared<VectorEncoder>(spec);
  if (spec.map_cells < 2)
    throw ConfigError("learner.encoder=" + c.encoder +
                      " needs ego maps; this observation has "
                      "none (use learner.encoder=vector)");
  if (c.encoder == "rays")
    return std::make_shared<RaysEncoder>(spec, c.rays.count * RayFeatures::kPerRay);
  if (c.encoder == "cnn") return std::make_shared<CnnEncoder>(spec, c.feature_dim);
  if (c.encoder == "paper") return std::make_shared<PaperEncoder>(spec, c.feature_dim);
  throw ConfigError("learner.encoder: unknown encoder '" + c.encoder + "'");
}

// Host-side preparation: the uint8 maps (or the ray features) and the vector onto the device.
class Preparer {
 public:
  Preparer(const SacConfig& c, const ObsSpec& spec, torch::Device device)
      : spec_(spec), device_(device), encoder_(c.encoder) {
    if (c.encoder == "rays") rays_ = std::make_unique<RayFeatures>(c.rays, spec.map_cells);
  }
  EncoderInput operator()(const ObsView& obs, int n) {
    EncoderInput in;
    const int64_t b = n, cells = spec_.map_cells;
    // from_blob does not copy: clone on the CPU (the caller's buffers change), copy to a GPU.
    auto put = [&](Tensor t) { return device_.is_cpu() ? t.clone() : t.to(device_); };
    in.vec = put(torch::from_blob(const_cast<float*>(obs.vector_obs), {b, spec_.vector_size},
                                  torch::kFloat));
    if (encoder_ == "rays") {
      Tensor r = torch::empty({b, rays_->size()}, torch::kFloat);
      rays_->Compute(obs.local_maps, obs.ped_maps, n, r.data_ptr<float>());
      in.rays = device_.is_cpu() ? r : r.to(device_);
    } else if (encoder_ == "cnn" || encoder_ == "paper") {
      in.local = put(torch::from_blob(const_cast<uint8_t*>(obs.local_maps), {b, 1, cells, cells},
                                      torch::kUInt8));
      in.ped = put(torch::from_blob(const_cast<uint8_t*>(obs.ped_maps), {b, 1, cells, cells},
                                    torch::kUInt8));
    }
    return in;
  }

 private:
  ObsSpec spec_;
  torch::Device device_;
  std::string encoder_;
  std::unique_ptr<RayFeatures> rays_;
};

// ---------------------------------------------------------------------------------------------
// Actor and critics.
nn::Sequential Mlp(int64_t in, const std::vector<int>& hidden, int64_t out) {
  nn::Sequential s;
  for (int h : hidden) {
    s->push_back(nn::Linear(in, h));
    s->push_back(nn::ReLU());
    in = h;
  }
  if (out > 0) s->push_back(nn::Linear(in, out));
  // No hidden layers and no output (the actor's trunk with learner.hidden: []): the identity,
  // as an empty Sequential cannot run forward.
  if (s->is_empty()) s->push_back(nn::Identity());
  return s;
}

// Xavier-uniform weights, zero biases (the reference's actor and critic initialisation).
void XavierInit(nn::Module& m) {
  torch::NoGradGuard guard;
  for (auto& p : m.named_parameters()) {
    if (p.key().find("weight") != std::string::npos)
      nn::init::xavier_uniform_(p.value());
    else
      nn::init::zeros_(p.value());
  }
}

// log pi of a = tanh(u), u = mean + std eps: the Gaussian log density of u minus
// sum log(1 - tanh(u)^2), the latter as 2 (log 2 - u - softplus(-2u)) (exact, stable).
Tensor SquashedLogProb(const Tensor& u, const Tensor& log_std, const Tensor& eps) {
  const double half_log_2pi = 0.5 * std::log(2.0 * M_PI);
  const Tensor gauss = (-0.5 * eps.pow(2) - log_std - half_log_2pi).sum(1, true);
  const Tensor jac = (2.0 * (std::log(2.0) - u - torch::softplus(-2.0 * u))).sum(1, true);
  return gauss - jac;
}

struct ActorImpl : nn::Module {
  ActorImpl(int64_t in, const SacConfig& c)
      : log_std_min(c.log_std_min), log_std_max(c.log_std_max) {
    trunk = register_module("trunk", Mlp(in, c.hidden, 0));
    const int64_t h = c.hidden.empty() ? in : c.hidden.back();
    mean = register_module("mean", nn::Linear(h, kActionDim));
    log_std = register_module("log_std", nn::Linear(h, kActionDim));
    XavierInit(*this);
  }
  std::pair<Tensor, Tensor> Heads(const Tensor& x) {
    const Tensor h = trunk->forward(x);
    return {mean(h), torch::clamp(log_std(h), log_std_min, log_std_max)};
  }
  // Reparameterised sample with given noise: (action, log pi [B, 1]).
  std::pair<Tensor, Tensor> Sample(const Tensor& x, const Tensor& eps) {
    auto [mu, ls] = Heads(x);
    return Squash(mu, ls, eps);
  }
  static std::pair<Tensor, Tensor> Squash(const Tensor& mu, const Tensor& ls, const Tensor& eps) {
    const Tensor u = mu + ls.exp() * eps;
    return {torch::tanh(u), SquashedLogProb(u, ls, eps)};
  }
  nn::Sequential trunk{nullptr};
  nn::Linear mean{nullptr}, log_std{nullptr};
  double log_std_min, log_std_max;
};
TORCH_MODULE(Actor);

struct CriticImpl : nn::Module {
  CriticImpl(int64_t in, const SacConfig& c) {
    q1 = register_module("q1", Mlp(in + kActionDim, c.hidden, 1));
    q2 = register_module("q2", Mlp(in + kActionDim, c.hidden, 1));
    XavierInit(*this);
  }
  std::pair<Tensor, Tensor> forward(const Tensor& feat, const Tensor& action) {
    const Tensor x = torch::cat({feat, action}, 1);
    return {q1->forward(x), q2->forward(x)};
  }
  nn::Sequential q1{nullptr}, q2{nullptr};
};
TORCH_MODULE(Critic);

void HardCopy(const nn::Module& from, nn::Module& to) {
  torch::NoGradGuard guard;
  auto src = from.parameters(), dst = to.parameters();
  for (size_t i = 0; i < src.size(); ++i) dst[i].copy_(src[i]);
  auto sb = from.buffers(), db = to.buffers();
  for (size_t i = 0; i < sb.size(); ++i) db[i].copy_(sb[i]);
}

void Polyak(const nn::Module& from, nn::Module& to, double tau) {
  torch::NoGradGuard guard;
  auto src = from.parameters(), dst = to.parameters();
  for (size_t i = 0; i < src.size(); ++i) dst[i].mul_(1.0 - tau).add_(src[i], tau);
}

// n x dim standard normals from a counter-keyed stream, on the device.
Tensor Noise(uint64_t seed, uint64_t stream, uint64_t call, int64_t n, int64_t dim,
             torch::Device device) {
  Tensor t = torch::empty({n, dim}, torch::kFloat);
  float* p = t.data_ptr<float>();
  Rng rng(seed, stream, call);
  for (int64_t i = 0; i < n * dim; ++i) p[i] = float(rng.Normal());
  return device.is_cpu() ? t : t.to(device);
}

// An update's noise (2b rows: the next actions', then the policy's). With data parallelism rank
// r of N takes its rows of the whole effective batch's draw (2Nb rows), so that N ranks on N
// batch shards draw what one process on their union would.
Tensor UpdateNoise(uint64_t seed, uint64_t call, int64_t b, int rank, int world,
                   torch::Device device) {
  if (world <= 1) return Noise(seed, kUpdateStream, call, 2 * b, kActionDim, device);
  const int64_t all = b * world;
  const Tensor t = Noise(seed, kUpdateStream, call, 2 * all, kActionDim, torch::kCPU);
  const Tensor mine = torch::cat({t.narrow(0, rank * b, b), t.narrow(0, all + rank * b, b)}, 0);
  return mine.to(device);
}

// Data parallelism: the gradients of one optimiser's parameters, flattened into one buffer,
// averaged over the ranks and copied back before the step. A parameter without a gradient gets
// zeros, so every rank applies the same step.
void ReduceGradients(torch::optim::Optimizer& opt, GradientReducer* reducer) {
  if (!reducer) return;
  torch::NoGradGuard guard;
  std::vector<Tensor> grads;
  for (auto& group : opt.param_groups())
    for (auto& p : group.params()) {
      if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
      grads.push_back(p.grad());
    }
  if (grads.empty()) return;
  std::vector<Tensor> flat_parts;
  for (const auto& g : grads) flat_parts.push_back(g.reshape({-1}).to(torch::kCPU, torch::kFloat));
  Tensor flat = torch::cat(flat_parts).contiguous();
  reducer->AllReduceMean(flat.data_ptr<float>(), flat.numel());
  int64_t at = 0;
  for (auto& g : grads) {
    g.copy_(flat.narrow(0, at, g.numel()).view_as(g));
    at += g.numel();
  }
}

// SHA-256 over named tensors: each name, shape and its float32 bytes, in the given order.
std::string Sha256Hex(const std::vector<std::pair<std::string, Tensor>>& tensors) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  for (const auto& [name, t] : tensors) {
    const Tensor c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
    EVP_DigestUpdate(ctx, name.data(), name.size() + 1);  // with its NUL: names stay apart
    for (int64_t d : c.sizes()) EVP_DigestUpdate(ctx, &d, sizeof d);
    EVP_DigestUpdate(ctx, c.data_ptr<float>(), size_t(c.numel()) * sizeof(float));
  }
  unsigned char md[EVP_MAX_MD_SIZE];
  unsigned int len = 0;
  EVP_DigestFinal_ex(ctx, md, &len);
  EVP_MD_CTX_free(ctx);
  std::string hex;
  char b[3];
  for (unsigned int i = 0; i < len; ++i) {
    std::snprintf(b, sizeof b, "%02x", md[i]);
    hex += b;
  }
  return hex;
}

// The named parameters of `modules` (prefixing each with its module's key), in order.
std::vector<std::pair<std::string, Tensor>> NamedParams(
    const std::vector<std::pair<std::string, const nn::Module*>>& modules) {
  std::vector<std::pair<std::string, Tensor>> out;
  for (const auto& [key, m] : modules)
    for (const auto& p : m->named_parameters()) out.emplace_back(key + "." + p.key(), p.value());
  return out;
}

void WriteActions(const Tensor& a, float* out) {
  const Tensor c = a.to(torch::kCPU).contiguous();
  std::memcpy(out, c.data_ptr<float>(), sizeof(float) * size_t(c.numel()));
}

// ---------------------------------------------------------------------------------------------
// Checkpoint header: the architecture part of the config must match; the rest may change.
YAML::Node ArchitectureNode(const SacConfig& c, const ObsSpec& spec) {
  YAML::Node n;
  n["encoder"] = c.encoder;
  n["map_cells"] = spec.map_cells;
  n["vector_size"] = spec.vector_size;
  YAML::Node hidden;
  for (int h : c.hidden) hidden.push_back(h);
  n["hidden"] = hidden;
  if (c.encoder == "cnn" || c.encoder == "paper") n["feature_dim"] = c.feature_dim;
  if (c.encoder == "rays") {
    n["rays.count"] = c.rays.count;
    n["rays.fov_deg"] = c.rays.fov_deg;
    n["rays.range_m"] = c.rays.range_m;
    n["rays.cell_m"] = c.rays.cell_m;
  }
  n["log_std_min"] = c.log_std_min;
  n["log_std_max"] = c.log_std_max;
  return n;
}

std::string Emit(const YAML::Node& n) {
  YAML::Emitter e;
  e << YAML::Flow << n;
  return e.c_str();
}

uint64_t HashBytes(std::string_view s, uint64_t h = 0x9ae16a3b2f90404fULL) {
  for (unsigned char ch : s) h = (h ^ ch) * 0x100000001b3ULL;
  return Mix64(h);
}

std::string Hex(uint64_t v) {
  char b[20];
  std::snprintf(b, sizeof b, "%016llx", static_cast<unsigned long long>(v));
  return b;
}

void PutU64(std::string& s, uint64_t v) { s.append(reinterpret_cast<const char*>(&v), 8); }

// Keys renamed since older checkpoints were written (learner.bc, sensor.memory): an old
// header is read under the new names, so every checkpoint ever written still loads.
void MoveKey(YAML::Node node, const char* old_key, const char* section, const char* key) {
  if (!node.IsMap() || !node[old_key]) return;
  node[section][key] = node[old_key];
  node.remove(old_key);
}

void UpgradeHeader(YAML::Node& header) {
  MoveKey(header["config"], "bc_weight", "bc", "weight");
  MoveKey(header["config"], "bc_decay_updates", "bc", "decay_updates");
  if (header["sensor"]) {
    MoveKey(header["sensor"], "ped_memory_steps", "memory", "steps");
    MoveKey(header["sensor"], "ped_memory_in_slots", "memory", "in_slots");
  }
}

// The container: magic, version, the YAML header, the torch archive, a checksum over both.
std::string WriteContainer(const YAML::Node& header_node, const std::string& body) {
  YAML::Emitter e;
  e << header_node;
  const std::string header = e.c_str();
  std::string out(kCkptMagic, 8);
  out.append(reinterpret_cast<const char*>(&kCkptVersion), 4);
  PutU64(out, header.size());
  out += header;
  PutU64(out, body.size());
  out += body;
  PutU64(out, HashBytes(body, HashBytes(header)));
  return out;
}

struct ParsedCheckpoint {
  YAML::Node header;
  SacConfig config;
  ObsSpec spec;
  std::string payload;
};

// Validates magic, version, lengths and the checksum; parses the header and its config.
ParsedCheckpoint ParseCheckpoint(const std::string& data, const std::string& source) {
  auto fail = [&](const std::string& why) -> void { throw InputError(source, why); };
  if (data.size() < 8 + 4 + 8 || std::memcmp(data.data(), kCkptMagic, 8) != 0)
    fail("not a socnav SAC learner checkpoint");
  uint32_t version;
  std::memcpy(&version, data.data() + 8, 4);
  if (version != kCkptVersion)
    fail("checkpoint format version " + std::to_string(version) + ", this build reads version " +
         std::to_string(kCkptVersion));
  uint64_t header_len, payload_len, hash;
  size_t at = 12;
  std::memcpy(&header_len, data.data() + at, 8);
  at += 8;
  if (header_len > data.size() - at) fail("truncated checkpoint (header)");
  const std::string header_text = data.substr(at, header_len);
  at += header_len;
  if (data.size() - at < 8) fail("truncated checkpoint");
  std::memcpy(&payload_len, data.data() + at, 8);
  at += 8;
  if (payload_len > data.size() - at || data.size() - at - payload_len != 8)
    fail("truncated checkpoint (payload)");
  ParsedCheckpoint p;
  p.payload = data.substr(at, payload_len);
  std::memcpy(&hash, data.data() + at + payload_len, 8);
  if (hash != HashBytes(p.payload, HashBytes(header_text)))
    fail("checkpoint checksum mismatch: the file is corrupt");
  try {
    p.header = YAML::Load(header_text);
    UpgradeHeader(p.header);
    p.config = ConfigFromYaml<SacConfig>(p.header["config"]);
    p.spec.map_cells = p.header["map_cells"].as<int>();
    p.spec.vector_size = p.header["vector_size"].as<int>();
    if (p.header["sensor"]) p.spec.sensor = Emit(p.header["sensor"]);
  } catch (const std::exception& e) {
    fail(std::string("bad checkpoint header: ") + e.what());
  }
  return p;
}

// What differs between the checkpoint's architecture and ours, or "" when they match.
std::string ArchitectureMismatch(const ParsedCheckpoint& p, const SacConfig& c,
                                 const ObsSpec& spec) {
  const YAML::Node theirs = ArchitectureNode(p.config, p.spec), ours = ArchitectureNode(c, spec);
  std::string diff;
  auto add = [&](const std::string& key, const std::string& a, const std::string& b) {
    diff += (diff.empty() ? "" : "; ") + key + " is " + a + " in the checkpoint, " + b + " here";
  };
  for (const auto& kv : ours) {
    const std::string key = kv.first.as<std::string>();
    const std::string mine = Emit(kv.second);
    const std::string other = theirs[key] ? Emit(theirs[key]) : "absent";
    if (mine != other) add(key, other, mine);
  }
  for (const auto& kv : theirs)
    if (!ours[kv.first.as<std::string>()])
      add(kv.first.as<std::string>(), Emit(kv.second), "absent");
  return diff;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
void ApplyTorchThreads(int threads) {
  torch::set_num_threads(std::max(1, threads));
  static std::once_flag once;
  std::call_once(once, [] {
    try {
      torch::set_num_interop_threads(1);
    } catch (const std::exception&) {
      // Already fixed once inter-op work has started; nothing to do.
    }
    // Torch frees and reallocates its large activation and im2col buffers every update; with
    // glibc's defaults each one is a fresh mmap whose pages fault in again (the cnn encoder's
    // update was 7x slower). Keep freed memory in the heap instead.
    mallopt(M_MMAP_THRESHOLD, 32 << 20);
    mallopt(M_TRIM_THRESHOLD, 1 << 30);
    mallopt(M_TOP_PAD, 64 << 20);
    using SetThreads = void (*)(int);
    if (auto f = reinterpret_cast<SetThreads>(dlsym(RTLD_DEFAULT, "openblas_set_num_threads")))
      f(1);
  });
}

bool CudaAvailable() { return torch::cuda::is_available(); }

double SquashedGaussianSample(const float* mean, const float* log_std, const float* eps, int dim,
                              float* action) {
  torch::NoGradGuard guard;
  auto opts = torch::TensorOptions().dtype(torch::kDouble);
  auto vec = [&](const float* p) {
    Tensor t = torch::empty({1, dim}, opts);
    for (int i = 0; i < dim; ++i) t[0][i] = double(p[i]);
    return t;
  };
  const Tensor mu = vec(mean), ls = vec(log_std), e = vec(eps);
  const Tensor u = mu + ls.exp() * e;
  const Tensor a = torch::tanh(u);
  for (int i = 0; i < dim; ++i) action[i] = float(a[0][i].item<double>());
  return SquashedLogProb(u, ls, e).item<double>();
}

// The encoder and actor with their input preparation: what acting needs.
struct SacPolicy::Impl {
  Impl(const SacConfig& c, const ObsSpec& s)
      : config(c), spec(s), device(ResolveDevice(c.device)), prepare(c, s, device) {
    torch::manual_seed(c.seed);
    encoder = MakeEncoder(c, s);
    actor = Actor(encoder->out_dim, c);
    encoder->to(device);
    actor->to(device);
    encoder->eval();
    actor->eval();
  }
  void Act(const ObsView& obs, int n, bool deterministic, uint64_t stream, uint64_t call,
           int mean_rows, float* out) {
    torch::NoGradGuard guard;
    const Tensor feat = encoder->Forward(prepare(obs, n));
    Tensor a;
    if (deterministic) {
      a = torch::tanh(actor->Heads(feat).first);
    } else {
      Tensor eps = Noise(config.seed, stream, call, n, kActionDim, device);
      // Zero noise gives tanh(mean) through the same graph.
      const int m = std::min(mean_rows, n);
      if (m > 0) eps.narrow(0, n - m, m).zero_();
      a = actor->Sample(feat, eps).first;
    }
    WriteActions(a, out);
  }
  SacConfig config;
  ObsSpec spec;
  torch::Device device;
  Preparer prepare;
  std::shared_ptr<EncoderBase> encoder;
  Actor actor{nullptr};
  uint64_t stream = kPolicyActStream, calls = 0;
};

SacPolicy::SacPolicy(std::unique_ptr<Impl> impl) : impl_(std::move(impl)) {}
SacPolicy::~SacPolicy() = default;
void SacPolicy::Act(const ObsView& obs, int n, bool deterministic, float* actions, int mean_rows) {
  impl_->Act(obs, n, deterministic, impl_->stream, impl_->calls++, mean_rows, actions);
}
const SacConfig& SacPolicy::config() const { return impl_->config; }
const ObsSpec& SacPolicy::spec() const { return impl_->spec; }
void SacPolicy::set_noise(uint64_t stream, uint64_t calls) {
  impl_->stream = stream;
  impl_->calls = calls;
}
uint64_t SacPolicy::noise_calls() const { return impl_->calls; }
std::string SacPolicy::ParamsSha256() const {
  return Sha256Hex(
      NamedParams({{"encoder", impl_->encoder.get()}, {"actor", impl_->actor.ptr().get()}}));
}
int64_t SacPolicy::num_parameters() const {
  int64_t n = 0;
  for (const nn::Module* m : {static_cast<const nn::Module*>(impl_->encoder.get()),
                              static_cast<const nn::Module*>(impl_->actor.ptr().get())})
    for (const auto& t : m->parameters()) n += t.numel();
  return n;
}

namespace {
// The encoder and actor of a parsed checkpoint (`device` "": its own), ready to act.
std::unique_ptr<SacPolicy::Impl> LoadPolicyImpl(ParsedCheckpoint p, const std::string& device,
                                                const std::filesystem::path& path) {
  if (!device.empty()) p.config.device = device;
  auto impl = std::make_unique<SacPolicy::Impl>(p.config, p.spec);
  try {
    torch::serialize::InputArchive archive, enc, act;
    std::istringstream in(p.payload);
    archive.load_from(in, impl->device);
    if (impl->encoder->has_weights()) {
      archive.read("encoder", enc);
      impl->encoder->load(enc);
    }
    archive.read("actor", act);
    impl->actor->load(act);
  } catch (const c10::Error& e) {
    throw InputError(path.string(),
                     std::string("bad checkpoint payload: ") + e.what_without_backtrace());
  }
  return impl;
}
}  // namespace

std::unique_ptr<SacPolicy> SacPolicy::FromCheckpoint(const std::filesystem::path& path,
                                                     const std::string& device) {
  return std::unique_ptr<SacPolicy>(
      new SacPolicy(LoadPolicyImpl(ParseCheckpoint(ReadFile(path), path.string()), device, path)));
}

void ExportPolicy(const std::filesystem::path& checkpoint, const std::filesystem::path& out) {
  const ParsedCheckpoint p = ParseCheckpoint(ReadFile(checkpoint), checkpoint.string());
  const std::unique_ptr<SacPolicy::Impl> impl = LoadPolicyImpl(p, "cpu", checkpoint);
  torch::serialize::OutputArchive archive;
  auto put = [&](const char* key, nn::Module& m) {
    torch::serialize::OutputArchive sub;
    m.save(sub);
    archive.write(key, sub);
  };
  if (impl->encoder->has_weights()) put("encoder", *impl->encoder);
  put("actor", *impl->actor);
  std::ostringstream payload;
  archive.save_to(payload);
  // The header keeps what describes the policy (config, observation, counters); the optimiser
  // and noise state stay behind with the learner.
  YAML::Node h = p.header;
  h["kind"] = kPolicyKind;
  h["exported_from"] = checkpoint.filename().string();
  WriteFileAtomic(out, WriteContainer(h, payload.str()));
}

std::string CheckpointSensorYaml(const std::filesystem::path& checkpoint) {
  const ParsedCheckpoint p = ParseCheckpoint(ReadFile(checkpoint), checkpoint.string());
  return p.spec.sensor;
}

// ---------------------------------------------------------------------------------------------
struct SacLearner::Impl {
  Impl(const SacConfig& c, const ObsSpec& s)
      : config(c), spec(s), device(ResolveDevice(c.device)), prepare(c, s, device) {
    if (c.log_std_min >= c.log_std_max)
      throw ConfigError("learner.log_std_min must be below learner.log_std_max");
    torch::manual_seed(c.seed);
    encoder = MakeEncoder(c, s);
    actor = Actor(encoder->out_dim, c);
    critic = Critic(encoder->out_dim, c);
    target_encoder = MakeEncoder(c, s);
    target_critic = Critic(encoder->out_dim, c);
    for (nn::Module* m :
         std::initializer_list<nn::Module*>{encoder.get(), actor.ptr().get(), critic.ptr().get(),
                                            target_encoder.get(), target_critic.ptr().get()})
      m->to(device);
    HardCopy(*encoder, *target_encoder);
    HardCopy(*critic, *target_critic);
    for (auto& p : target_encoder->parameters()) p.set_requires_grad(false);
    for (auto& p : target_critic->parameters()) p.set_requires_grad(false);
    log_alpha = torch::full({1}, std::log(c.init_alpha),
                            torch::TensorOptions().device(device).requires_grad(true));
    std::vector<Tensor> critic_params = critic->parameters();
    for (auto& p : encoder->parameters()) {
      // The reference's frozen encoder: no gradient is computed into it at all.
      if (c.freeze_encoder)
        p.set_requires_grad(false);
      else
        critic_params.push_back(p);
    }
    critic_opt =
        std::make_unique<torch::optim::Adam>(critic_params, torch::optim::AdamOptions(c.critic_lr));
    actor_opt = std::make_unique<torch::optim::Adam>(actor->parameters(),
                                                     torch::optim::AdamOptions(c.actor_lr));
    alpha_opt = std::make_unique<torch::optim::Adam>(std::vector<Tensor>{log_alpha},
                                                     torch::optim::AdamOptions(c.alpha_lr));
  }

  SacLosses Update(const ReplayBatch& batch) {
    const int64_t b = batch.size;
    const EncoderInput in = prepare(batch.obs(), int(b));
    const EncoderInput next_in = prepare(batch.next_obs(), int(b));
    auto host = [&](const float* p, int64_t cols) {
      Tensor t = torch::from_blob(const_cast<float*>(p), {b, cols}, torch::kFloat);
      return device.is_cpu() ? t.clone() : t.to(device);
    };
    const Tensor action = host(batch.actions.data(), kActionDim);
    const Tensor reward = host(batch.rewards.data(), 1);
    Tensor not_done =
        torch::from_blob(const_cast<uint8_t*>(batch.terminated.data()), {b, 1}, torch::kUInt8)
            .to(device)
            .to(torch::kFloat)
            .neg_()
            .add_(1.0);
    const Tensor eps = UpdateNoise(noise_seed, uint64_t(updates), b, dp_rank, dp_world, device);
    const Tensor eps_next = eps.narrow(0, 0, b), eps_pi = eps.narrow(0, b, b);
    const Tensor alpha = log_alpha.detach().exp();
    SacLosses out;
    out.alpha = alpha.item<double>();

    // Critic target: the next action from the actor on the target encoder's features.
    Tensor target;
    {
      torch::NoGradGuard guard;
      const Tensor next_feat = target_encoder->Forward(next_in);
      auto [next_a, next_logp] = actor->Sample(next_feat, eps_next);
      auto [tq1, tq2] = target_critic->forward(next_feat, next_a);
      target = reward + config.gamma * not_done * (torch::min(tq1, tq2) - alpha * next_logp);
    }
    const Tensor feat = encoder->Forward(in);
    auto [q1, q2] = critic->forward(feat, action);
    const Tensor critic_loss = torch::mse_loss(q1, target) + torch::mse_loss(q2, target);
    critic_opt->zero_grad();
    critic_loss.backward();
    ReduceGradients(*critic_opt, reducer);
    critic_opt->step();

    // Actor on detached features, critics frozen (their weights get no gradient).
    const Tensor feat_d = feat.detach();
    for (auto& p : critic->parameters()) p.set_requires_grad(false);
    auto [mu, ls] = actor->Heads(feat_d);
    auto [pi, logp] = ActorImpl::Squash(mu, ls, eps_pi);
    auto [pq1, pq2] = critic->forward(feat_d, pi);
    const Tensor actor_loss = (alpha * logp - torch::min(pq1, pq2)).mean();
    Tensor total_loss = actor_loss;
    const double bc_weight =
        config.bc.decay_updates > 0
            ? config.bc.weight *
                  std::max(0.0, 1.0 - double(updates) / double(config.bc.decay_updates))
            : config.bc.weight;
    out.bc_weight = bc_weight;
    if (bc_weight > 0 &&
        std::find(batch.demos.begin(), batch.demos.end(), 1) != batch.demos.end()) {
      // Q-filtered behaviour cloning: pull tanh(mean) towards the demonstrations the critic
      // rates above it.
      const Tensor mean_a = torch::tanh(mu);
      Tensor keep;
      {
        torch::NoGradGuard guard;
        const Tensor demo =
            torch::from_blob(const_cast<uint8_t*>(batch.demos.data()), {b, 1}, torch::kUInt8)
                .to(device)
                .to(torch::kFloat);
        auto [d1, d2] = critic->forward(feat_d, action);
        auto [m1, m2] = critic->forward(feat_d, mean_a.detach());
        keep = demo * (torch::min(d1, d2) > torch::min(m1, m2)).to(torch::kFloat);
      }
      const double kept = keep.sum().item<double>();
      out.bc_rows = kept / double(b);
      if (kept > 0) {
        const Tensor bc = ((mean_a - action).pow(2).sum(1, true) * keep).sum() / kept;
        total_loss = actor_loss + bc_weight * bc;
        out.bc = bc.item<double>();
      }
    }
    actor_opt->zero_grad();
    total_loss.backward();
    ReduceGradients(*actor_opt, reducer);
    actor_opt->step();
    for (auto& p : critic->parameters()) p.set_requires_grad(true);

    if (config.auto_entropy) {
      const Tensor alpha_loss = -(log_alpha * (logp.detach() + config.target_entropy)).mean();
      alpha_opt->zero_grad();
      alpha_loss.backward();
      ReduceGradients(*alpha_opt, reducer);
      alpha_opt->step();
      out.alpha_loss = alpha_loss.item<double>();
    }
    Polyak(*critic, *target_critic, config.tau);
    if (encoder->has_weights()) Polyak(*encoder, *target_encoder, config.tau);
    ++updates;

    out.critic = critic_loss.item<double>();
    out.actor = actor_loss.item<double>();
    out.entropy = -logp.detach().mean().item<double>();
    out.q_mean = q1.detach().mean().item<double>();
    return out;
  }

  std::string Serialize() const {
    torch::serialize::OutputArchive archive;
    auto put = [&](const char* key, const nn::Module& m) {
      torch::serialize::OutputArchive sub;
      m.save(sub);
      archive.write(key, sub);
    };
    auto put_opt = [&](const char* key, const torch::optim::Optimizer& o) {
      torch::serialize::OutputArchive sub;
      o.save(sub);
      archive.write(key, sub);
    };
    if (encoder->has_weights()) {
      put("encoder", *encoder);
      put("target_encoder", *target_encoder);
    }
    put("actor", *actor);
    put("critic", *critic);
    put("target_critic", *target_critic);
    put_opt("critic_opt", *critic_opt);
    put_opt("actor_opt", *actor_opt);
    put_opt("alpha_opt", *alpha_opt);
    archive.write("log_alpha", log_alpha.detach().to(torch::kCPU));
    std::ostringstream payload;
    archive.save_to(payload);

    YAML::Node h;
    h["format"] = kCkptVersion;
    h["kind"] = "sac_learner";
    h["encoder"] = config.encoder;
    h["map_cells"] = spec.map_cells;
    h["vector_size"] = spec.vector_size;
    if (!spec.sensor.empty()) h["sensor"] = YAML::Load(spec.sensor);
    h["architecture_digest"] = Hex(HashBytes(Emit(ArchitectureNode(config, spec))));
    h["updates"] = updates;
    h["act_calls"] = act_calls;
    h["noise_seed"] = noise_seed;
    YAML::Node cn;
    for (const auto& [k, v] : counters) cn[k] = v;
    h["counters"] = cn;
    h["config"] = YAML::Load(ConfigToYaml(config));
    return WriteContainer(h, payload.str());
  }

  void Deserialize(const std::string& data, const std::string& source) {
    const ParsedCheckpoint p = ParseCheckpoint(data, source);
    const std::string kind = p.header["kind"].as<std::string>("");
    if (kind == kPolicyKind)
      throw InputError(source,
                       "an exported policy (actor only): it acts (sac:) but cannot resume training "
                       "or be averaged; use the run's learner checkpoint");
    if (kind != "sac_learner") throw InputError(source, "not a SAC learner checkpoint");
    const std::string diff = ArchitectureMismatch(p, config, spec);
    if (!diff.empty()) throw InputError(source, "checkpoint does not match: " + diff);
    const std::string obs = ObservationMismatch(p.spec, spec);
    if (!obs.empty())
      throw InputError(source, "checkpoint was trained on another observation: " + obs);
    try {
      torch::serialize::InputArchive archive;
      std::istringstream in(p.payload);
      archive.load_from(in, device);
      auto get = [&](const char* key, nn::Module& m) {
        torch::serialize::InputArchive sub;
        archive.read(key, sub);
        m.load(sub);
      };
      auto get_opt = [&](const char* key, torch::optim::Optimizer& o) {
        torch::serialize::InputArchive sub;
        archive.read(key, sub);
        o.load(sub);
      };
      if (encoder->has_weights()) {
        get("encoder", *encoder);
        get("target_encoder", *target_encoder);
      }
      get("actor", *actor);
      get("critic", *critic);
      get("target_critic", *target_critic);
      get_opt("critic_opt", *critic_opt);
      get_opt("actor_opt", *actor_opt);
      get_opt("alpha_opt", *alpha_opt);
      Tensor la;
      archive.read("log_alpha", la);
      torch::NoGradGuard guard;
      log_alpha.copy_(la.to(device));
    } catch (const c10::Error& e) {
      throw InputError(source,
                       std::string("bad checkpoint payload: ") + e.what_without_backtrace());
    }
    updates = p.header["updates"].as<int64_t>();
    act_calls = p.header["act_calls"].as<uint64_t>();
    noise_seed = p.header["noise_seed"].as<uint64_t>();
    counters.clear();
    for (const auto& kv : p.header["counters"])
      counters[kv.first.as<std::string>()] = kv.second.as<int64_t>();
  }

  SacConfig config;
  ObsSpec spec;
  torch::Device device;
  Preparer prepare;
  std::shared_ptr<EncoderBase> encoder, target_encoder;
  Actor actor{nullptr};
  Critic critic{nullptr}, target_critic{nullptr};
  Tensor log_alpha;
  std::unique_ptr<torch::optim::Adam> critic_opt, actor_opt, alpha_opt;
  int64_t updates = 0;
  uint64_t act_calls = 0;
  uint64_t noise_seed = config.seed;  // the seed of the run that wrote the state (on Load)
  std::map<std::string, int64_t> counters;
  GradientReducer* reducer = nullptr;  // data parallelism (SetDataParallel)
  int dp_rank = 0, dp_world = 1;
};

SacLearner::SacLearner(const SacConfig& config, const ObsSpec& spec)
    : impl_(std::make_unique<Impl>(config, spec)) {}
SacLearner::~SacLearner() = default;

void SacLearner::Act(const ObsView& obs, int n, bool deterministic, float* actions) {
  Impl& m = *impl_;
  torch::NoGradGuard guard;
  const Tensor feat = m.encoder->Forward(m.prepare(obs, n));
  Tensor a;
  if (deterministic) {
    a = torch::tanh(m.actor->Heads(feat).first);
  } else {
    const Tensor eps =
        Noise(m.noise_seed, kLearnerActStream, m.act_calls++, n, kActionDim, m.device);
    a = m.actor->Sample(feat, eps).first;
  }
  WriteActions(a, actions);
}

SacLosses SacLearner::Update(const ReplayBatch& batch) { return impl_->Update(batch); }

std::unique_ptr<SacPolicy> SacLearner::MakePolicy() const {
  auto impl = std::make_unique<SacPolicy::Impl>(impl_->config, impl_->spec);
  std::unique_ptr<SacPolicy> policy(new SacPolicy(std::move(impl)));
  CopyPolicyTo(policy.get());
  return policy;
}

void SacLearner::CopyPolicyTo(SacPolicy* policy) const {
  HardCopy(*impl_->encoder, *policy->impl_->encoder);
  HardCopy(*impl_->actor, *policy->impl_->actor);
}

std::string SacLearner::SaveToString() const { return impl_->Serialize(); }
void SacLearner::LoadFromString(const std::string& data, const std::string& source) {
  impl_->Deserialize(data, source);
}
void SacLearner::Save(const std::filesystem::path& path) const {
  WriteFileAtomic(path, impl_->Serialize());
}
void SacLearner::Load(const std::filesystem::path& path) {
  impl_->Deserialize(ReadFile(path), path.string());
}

void AverageCheckpoints(const std::vector<std::filesystem::path>& inputs,
                        const std::filesystem::path& out) {
  if (inputs.empty()) throw UsageError("average: no checkpoints given");
  const ParsedCheckpoint first = ParseCheckpoint(ReadFile(inputs[0]), inputs[0].string());
  std::vector<std::unique_ptr<SacLearner>> learners;
  for (const auto& path : inputs) {
    learners.push_back(std::make_unique<SacLearner>(first.config, first.spec));
    learners.back()->Load(path);
  }
  auto modules = [](SacLearner::Impl& m) {
    return std::vector<nn::Module*>{m.encoder.get(), m.target_encoder.get(), m.actor.ptr().get(),
                                    m.critic.ptr().get(), m.target_critic.ptr().get()};
  };
  SacLearner& result = *learners.back();
  const std::vector<nn::Module*> into = modules(*result.impl_);
  torch::NoGradGuard guard;
  for (size_t k = 0; k < into.size(); ++k) {
    std::vector<Tensor> dst = into[k]->parameters();
    std::vector<Tensor> mean;
    for (const auto& t : dst) mean.push_back(torch::zeros_like(t));
    for (auto& l : learners) {
      const std::vector<Tensor> p = modules(*l->impl_)[k]->parameters();
      for (size_t i = 0; i < p.size(); ++i) mean[i].add_(p[i], 1.0 / double(learners.size()));
    }
    for (size_t i = 0; i < dst.size(); ++i) dst[i].copy_(mean[i]);
  }
  result.Save(out);
}

int64_t SacLearner::updates() const { return impl_->updates; }
bool SacLearner::uses_maps() const { return impl_->config.encoder != "vector"; }
double SacLearner::alpha() const { return impl_->log_alpha.detach().exp().item<double>(); }
int64_t SacLearner::num_parameters() const {
  int64_t n = 0;
  for (nn::Module* m : std::initializer_list<nn::Module*>{
           impl_->encoder.get(), impl_->actor.ptr().get(), impl_->critic.ptr().get()})
    for (const auto& p : m->parameters()) n += p.numel();
  return n;
}
const SacConfig& SacLearner::config() const { return impl_->config; }
const ObsSpec& SacLearner::spec() const { return impl_->spec; }
std::map<std::string, int64_t>& SacLearner::counters() { return impl_->counters; }

void SacLearner::SetDataParallel(GradientReducer* reducer, int rank, int world_size) {
  impl_->reducer = world_size > 1 ? reducer : nullptr;
  impl_->dp_rank = rank;
  impl_->dp_world = std::max(1, world_size);
}

std::string SacLearner::ParamsSha256() const {
  const Impl& m = *impl_;
  auto named = NamedParams({{"encoder", m.encoder.get()},
                            {"actor", m.actor.ptr().get()},
                            {"critic", m.critic.ptr().get()},
                            {"target_encoder", m.target_encoder.get()},
                            {"target_critic", m.target_critic.ptr().get()}});
  named.emplace_back("log_alpha", m.log_alpha);
  return Sha256Hex(named);
}

// `socnav checkpoint info` (learner/checkpoint_info.h).
nlohmann::json CheckpointInfo(const std::filesystem::path& path) {
  const std::string data = ReadFile(path);
  const ParsedCheckpoint p = ParseCheckpoint(data, path.string());
  const std::string kind = p.header["kind"].as<std::string>("");
  if (kind != "sac_learner" && kind != kPolicyKind)
    throw InputError(path.string(), "unknown checkpoint kind '" + kind + "'");
  nlohmann::json j;
  j["file"] = path.string();
  j["bytes"] = data.size();
  j["kind"] = kind;
  j["format"] = kCkptVersion;
  j["encoder"] = p.config.encoder;
  j["map_cells"] = p.spec.map_cells;
  j["vector_size"] = p.spec.vector_size;
  j["hidden"] = p.config.hidden;
  j["architecture_digest"] = Hex(HashBytes(Emit(ArchitectureNode(p.config, p.spec))));
  j["config_digest"] = Hex(HashBytes(Emit(p.header["config"])));
  nlohmann::json counters = nlohmann::json::object();
  for (const auto& kv : p.header["counters"])
    counters[kv.first.as<std::string>()] = kv.second.as<int64_t>();
  j["counters"] = counters;
  j["env_steps"] = counters.value("env_steps", int64_t(0));
  j["updates"] = p.header["updates"].as<int64_t>(0);
  j["world_size"] = counters.value("world_size", int64_t(1));
  const std::unique_ptr<SacPolicy> policy = SacPolicy::FromCheckpoint(path, "cpu");
  j["policy_sha256"] = policy->ParamsSha256();
  nlohmann::json sizes;
  sizes["policy"] = policy->num_parameters();  // encoder and actor
  if (kind == kPolicyKind) {
    j["params_sha256"] = j["policy_sha256"];
  } else {
    SacConfig c = p.config;
    c.device = "cpu";
    SacLearner learner(c, p.spec);
    learner.LoadFromString(data, path.string());
    j["params_sha256"] = learner.ParamsSha256();
    sizes["learner"] = learner.num_parameters();  // encoder, actor and critics (no targets)
  }
  j["parameters"] = sizes;
  return j;
}

}  // namespace socnav
