// The SAC learner: its update, inference copies, checkpoints (the payload; the container is
// learner/checkpoint_format.cc) and weight averaging. Networks: learner/networks.h; tensor
// helpers (devices, noise, gradient all-reduce, digests): learner/tensor_util.h.
#include "learner/sac.h"

#include <dlfcn.h>
#include <malloc.h>
#include <torch/torch.h>
#include <yaml-cpp/yaml.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstring>
#include <mutex>
#include <sstream>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "envs/sensor.h"
#include "learner/checkpoint_format.h"
#include "learner/networks.h"
#include "learner/optim_step.h"
#include "learner/shard_pool.h"
#include "learner/tensor_util.h"

namespace socnav {
namespace {

namespace nn = torch::nn;
using torch::Tensor;

// Noise streams (Rng k1): the learner's updates and acting, a policy copy's acting.
constexpr uint64_t kUpdateStream = 0x0d;
constexpr uint64_t kLearnerActStream = 0xac;
constexpr uint64_t kPolicyActStream = 0x90;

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

}  // namespace

// ---------------------------------------------------------------------------------------------
void ApplyTorchThreads(int threads) {
  // The learner's threads split its batch (SacLearner's shards); torch's intra-op pool stays at
  // one thread. Its GEMMs call the BLAS, kept at one thread (below), so extra intra-op threads
  // only split the small element-wise ops, and their fork-join costs more than it saves: two
  // made an update slower (issue 27).
  (void)threads;
  torch::set_num_threads(1);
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
    critic_params = critic->parameters();
    for (auto& p : encoder->parameters()) {
      // The reference's frozen encoder: no gradient is computed into it at all.
      if (c.freeze_encoder)
        p.set_requires_grad(false);
      else
        critic_params.push_back(p);
    }
    critic_opt =
        std::make_unique<torch::optim::Adam>(critic_params, torch::optim::AdamOptions(c.critic_lr));
    actor_params = actor->parameters();
    actor_opt =
        std::make_unique<torch::optim::Adam>(actor_params, torch::optim::AdamOptions(c.actor_lr));
    alpha_opt = std::make_unique<torch::optim::Adam>(std::vector<Tensor>{log_alpha},
                                                     torch::optim::AdamOptions(c.alpha_lr));
    std::vector<std::pair<Tensor, Tensor>> targets;
    auto pair_up = [&](const nn::Module& from, const nn::Module& to) {
      const std::vector<Tensor> src = from.parameters(), dst = to.parameters();
      for (size_t i = 0; i < src.size(); ++i) targets.emplace_back(src[i], dst[i]);
    };
    pair_up(*critic, *target_critic);
    if (encoder->has_weights()) pair_up(*encoder, *target_encoder);
    critic_step =
        std::make_unique<ShardedAdamStep>(critic_opt.get(), critic_params, targets, pool.shards());
    actor_step = std::make_unique<ShardedAdamStep>(
        actor_opt.get(), actor_params, std::vector<std::pair<Tensor, Tensor>>{}, pool.shards());
  }

  // One update, its batch split into row shards that run on the pool's threads (torch's own
  // intra-op pool is 1 thread: its GEMMs do not split, see ApplyTorchThreads). Each loss is a
  // sum over rows divided by the whole batch size, so the shards' gradients add up to the
  // gradient of the one-batch loss: the maths of the plain update, up to float summation order.
  SacLosses Update(const ReplayBatch& batch) {
    const int64_t b = batch.size;
    const int k = int(std::min<int64_t>(pool.shards(), b));
    const Tensor eps = UpdateNoise(noise_seed, uint64_t(updates), b, dp_rank, dp_world, device);
    const Tensor alpha = log_alpha.detach().exp();
    SacLosses out;
    out.alpha = alpha.item<double>();
    const double bc_weight =
        config.bc.decay_updates > 0
            ? config.bc.weight *
                  std::max(0.0, 1.0 - double(updates) / double(config.bc.decay_updates))
            : config.bc.weight;
    out.bc_weight = bc_weight;
    const bool bc =
        bc_weight > 0 && std::find(batch.demos.begin(), batch.demos.end(), 1) != batch.demos.end();

    std::vector<UpdateShard> shards(static_cast<size_t>(k));
    for (int s = 0; s < k; ++s) {
      shards[s].first = b * s / k;
      shards[s].rows = b * (s + 1) / k - shards[s].first;
    }
    // The critics: target, TD losses and their gradients, per shard.
    pool.Run([&](int s) {
      if (s < k) CriticShard(batch, eps, alpha, b, shards[s]);
    });
    // With the Polyak average of the targets: nothing reads them before the next update.
    critic_step->Run(pool, TakeGradients(shards), reducer, config.tau);

    // The actor on detached features, critics frozen (their weights get no gradient).
    for (auto& p : critic->parameters()) p.set_requires_grad(false);
    pool.Run([&](int s) {
      if (s < k) ActorShard(batch, eps, alpha, b, bc, shards[s]);
    });
    // Q-filtered cloning divides by the rows it keeps over the whole batch.
    double kept = 0;
    for (const auto& sh : shards) kept += sh.kept;
    if (bc) out.bc_rows = kept / double(b);
    pool.Run([&](int s) {
      if (s >= k) return;
      UpdateShard& sh = shards[s];
      Tensor loss = sh.actor_sum / double(b);
      if (bc && kept > 0) loss = loss + (bc_weight / kept) * sh.bc_sum;
      sh.grads = torch::autograd::grad({loss}, actor_params, {}, false, false, true);
    });
    actor_step->Run(pool, TakeGradients(shards), reducer, config.tau);
    for (auto& p : critic->parameters()) p.set_requires_grad(true);

    std::vector<Tensor> logps;
    for (const auto& sh : shards) logps.push_back(sh.logp);
    const Tensor logp = torch::cat(logps, 0);
    if (config.auto_entropy) {
      const Tensor alpha_loss = -(log_alpha * (logp + config.target_entropy)).mean();
      alpha_opt->zero_grad();
      alpha_loss.backward();
      ReduceGradients(*alpha_opt, reducer);
      alpha_opt->step();
      out.alpha_loss = alpha_loss.item<double>();
    }
    ++updates;

    for (const auto& sh : shards) {
      out.critic += sh.critic;
      out.actor += sh.actor / double(b);
      out.q_mean += sh.q_sum / double(b);
      if (bc && kept > 0) out.bc += sh.bc_value / kept;
    }
    out.entropy = -logp.mean().item<double>();
    return out;
  }

  // Rows [first, first + rows) of an update and what its phases hand on.
  struct UpdateShard {
    int64_t first = 0, rows = 0;
    Tensor action, feat, logp, actor_sum, bc_sum;
    std::vector<Tensor> grads;
    double critic = 0, actor = 0, q_sum = 0, kept = 0, bc_value = 0;
  };

  Tensor HostRows(const float* p, const UpdateShard& sh, int64_t cols) const {
    Tensor t =
        torch::from_blob(const_cast<float*>(p + sh.first * cols), {sh.rows, cols}, torch::kFloat);
    return device.is_cpu() ? t.clone() : t.to(device);
  }
  Tensor FlagRows(const std::vector<uint8_t>& v, const UpdateShard& sh) const {
    return torch::from_blob(const_cast<uint8_t*>(v.data() + sh.first), {sh.rows, 1}, torch::kUInt8)
        .to(device)
        .to(torch::kFloat);
  }

  void CriticShard(const ReplayBatch& batch, const Tensor& eps, const Tensor& alpha, int64_t b,
                   UpdateShard& sh) {
    const int n = int(sh.rows), first = int(sh.first);
    auto rows = [](const std::vector<float>& v) { return v.empty() ? nullptr : v.data(); };
    const EncoderInput in = prepare(batch.obs(), n, first, rows(batch.rays));
    const EncoderInput next_in = prepare(batch.next_obs(), n, first, rows(batch.next_rays));
    sh.action = HostRows(batch.actions.data(), sh, kActionDim);
    const Tensor reward = HostRows(batch.rewards.data(), sh, 1);
    const Tensor not_done = FlagRows(batch.terminated, sh).neg_().add_(1.0);
    // Critic target: the next action from the actor on the target encoder's features.
    Tensor target;
    {
      torch::NoGradGuard guard;
      const Tensor next_feat = target_encoder->Forward(next_in);
      auto [next_a, next_logp] = actor->Sample(next_feat, eps.narrow(0, sh.first, n));
      auto [tq1, tq2] = target_critic->forward(next_feat, next_a);
      target = reward + config.gamma * not_done * (torch::min(tq1, tq2) - alpha * next_logp);
    }
    sh.feat = encoder->Forward(in);
    auto [q1, q2] = critic->forward(sh.feat, sh.action);
    const Tensor loss = ((q1 - target).pow(2).sum() + (q2 - target).pow(2).sum()) / double(b);
    sh.grads = torch::autograd::grad({loss}, critic_params, {}, false, false, true);
    sh.critic = loss.item<double>();
    sh.q_sum = q1.detach().sum().item<double>();
  }

  void ActorShard(const ReplayBatch& batch, const Tensor& eps, const Tensor& alpha, int64_t b,
                  bool bc, UpdateShard& sh) {
    const Tensor feat_d = sh.feat.detach();
    sh.feat = Tensor();
    auto [mu, ls] = actor->Heads(feat_d);
    auto [pi, logp] = ActorImpl::Squash(mu, ls, eps.narrow(0, b + sh.first, sh.rows));
    auto [pq1, pq2] = critic->forward(feat_d, pi);
    sh.actor_sum = (alpha * logp - torch::min(pq1, pq2)).sum();
    sh.actor = sh.actor_sum.item<double>();
    sh.logp = logp.detach();
    if (!bc) return;
    // Q-filtered behaviour cloning: pull tanh(mean) towards the demonstrations the critic
    // rates above it.
    const Tensor mean_a = torch::tanh(mu);
    Tensor keep;
    {
      torch::NoGradGuard guard;
      const Tensor demo = FlagRows(batch.demos, sh);
      auto [d1, d2] = critic->forward(feat_d, sh.action);
      auto [m1, m2] = critic->forward(feat_d, mean_a.detach());
      keep = demo * (torch::min(d1, d2) > torch::min(m1, m2)).to(torch::kFloat);
    }
    sh.kept = keep.sum().item<double>();
    sh.bc_sum = ((mean_a - sh.action).pow(2).sum(1, true) * keep).sum();
    sh.bc_value = sh.bc_sum.item<double>();
  }

  static std::vector<std::vector<Tensor>> TakeGradients(std::vector<UpdateShard>& shards) {
    std::vector<std::vector<Tensor>> grads;
    for (auto& sh : shards) grads.push_back(std::move(sh.grads));
    return grads;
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
    h["kind"] = kLearnerKind;
    h["encoder"] = config.encoder;
    h["map_cells"] = spec.map_cells;
    h["vector_size"] = spec.vector_size;
    if (!spec.sensor.empty()) h["sensor"] = YAML::Load(spec.sensor);
    h["architecture_digest"] = DigestHex(EmitFlow(ArchitectureNode(config, spec)));
    h["updates"] = updates;
    h["act_calls"] = act_calls;
    h["noise_seed"] = noise_seed;
    YAML::Node cn;
    for (const auto& [k, v] : counters) cn[k] = v;
    h["counters"] = cn;
    h["config"] = YAML::Load(ConfigToYaml(config));
    h["rays"] = RaysHeader(config.rays);
    return WriteContainer(h, payload.str());
  }

  void Deserialize(const std::string& data, const std::string& source) {
    const ParsedCheckpoint p = ParseCheckpoint(data, source);
    const std::string kind = p.header["kind"].as<std::string>("");
    if (kind == kPolicyKind)
      throw InputError(source,
                       "an exported policy (actor only): it acts (sac:) but cannot resume training "
                       "or be averaged; use the run's learner checkpoint");
    if (kind != kLearnerKind) throw InputError(source, "not a SAC learner checkpoint");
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
  std::vector<Tensor> critic_params, actor_params;  // what each optimiser steps
  // Their steps on the pool's threads (the critics' with the targets' Polyak average).
  std::unique_ptr<ShardedAdamStep> critic_step, actor_step;
  // The update's threads: learner.torch_threads row shards (one on a GPU).
  ShardPool pool{device.is_cpu() ? std::max(1, config.torch_threads) : 1};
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

ShardPool* SacLearner::pool() { return &impl_->pool; }

double SacLearner::FlopsPerUpdate() const {
  auto forward = [](const nn::Module& m) {
    double f = 0;
    for (const auto& sub : m.modules())
      if (const auto* l = dynamic_cast<const nn::LinearImpl*>(sub.get()))
        f += 2.0 * double(l->options.in_features()) * double(l->options.out_features());
    return f;
  };
  const double a = forward(*impl_->actor), c = forward(*impl_->critic) / 2;
  return double(impl_->config.batch_size) * (4 * a + 12 * c);
}

double SacLearner::GemmGflops(double seconds) {
  const SacConfig& c = impl_->config;
  const int64_t h = c.hidden.empty() ? 256 : *std::max_element(c.hidden.begin(), c.hidden.end());
  ShardPool& pool = impl_->pool;
  const int k = pool.shards();
  std::vector<double> flops(size_t(k), 0);
  const auto start = std::chrono::steady_clock::now();
  pool.Run([&](int s) {
    torch::NoGradGuard guard;
    const int64_t rows = std::max<int64_t>(1, c.batch_size / k);
    const Tensor x = torch::rand({rows, h}), w = torch::rand({h, h});
    Tensor y = torch::empty({rows, h});
    while (std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count() <
           seconds) {
      for (int i = 0; i < 10; ++i) torch::mm_out(y, x, w);
      flops[size_t(s)] += 10 * 2.0 * double(rows) * double(h) * double(h);
    }
  });
  const double elapsed =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  double total = 0;
  for (double f : flops) total += f;
  return total / elapsed / 1e9;
}
int64_t SacLearner::updates() const { return impl_->updates; }
bool SacLearner::uses_maps() const { return impl_->config.encoder != "vector"; }
const RaysConfig* SacLearner::replay_rays() const {
  return impl_->config.encoder == "rays" ? &impl_->config.rays : nullptr;
}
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

}  // namespace socnav
