#include "learner/networks.h"

#include <cmath>

#include "core/error.h"
#include "envs/sensor.h"

namespace socnav {

namespace nn = torch::nn;
using torch::Tensor;

namespace {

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

}  // namespace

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

Preparer::Preparer(const SacConfig& c, const ObsSpec& spec, torch::Device device)
    : spec_(spec), device_(device), encoder_(c.encoder) {
  if (c.encoder == "rays") rays_ = std::make_unique<RayFeatures>(c.rays, spec.map_cells);
}

EncoderInput Preparer::operator()(const ObsView& all, int n, int first, const float* rays) const {
  const int64_t b = n, cells = spec_.map_cells, map = cells * cells;
  const ObsView obs{all.local_maps ? all.local_maps + first * map : nullptr,
                    all.ped_maps ? all.ped_maps + first * map : nullptr,
                    all.vector_obs + int64_t(first) * spec_.vector_size};
  EncoderInput in;
  // from_blob does not copy: clone on the CPU (the caller's buffers change), copy to a GPU.
  auto put = [&](Tensor t) { return device_.is_cpu() ? t.clone() : t.to(device_); };
  in.vec = put(
      torch::from_blob(const_cast<float*>(obs.vector_obs), {b, spec_.vector_size}, torch::kFloat));
  if (encoder_ == "rays") {
    const int64_t f = rays_->size();
    if (rays) {
      in.rays = put(torch::from_blob(const_cast<float*>(rays + first * f), {b, f}, torch::kFloat));
    } else {
      if (!obs.local_maps) throw Error("learner: the rays encoder got neither maps nor features");
      Tensor r = torch::empty({b, f}, torch::kFloat);
      rays_->Compute(obs.local_maps, obs.ped_maps, n, r.data_ptr<float>());
      in.rays = device_.is_cpu() ? r : r.to(device_);
    }
  } else if (encoder_ == "cnn" || encoder_ == "paper") {
    in.local = put(torch::from_blob(const_cast<uint8_t*>(obs.local_maps), {b, 1, cells, cells},
                                    torch::kUInt8));
    in.ped = put(
        torch::from_blob(const_cast<uint8_t*>(obs.ped_maps), {b, 1, cells, cells}, torch::kUInt8));
  }
  return in;
}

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
  for (size_t i = 0; i < src.size(); ++i) PolyakTensor(src[i], dst[i], tau);
}

}  // namespace socnav
