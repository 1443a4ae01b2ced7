#pragma once
// The SAC networks (torch; included by learner/*.cc only, every public header stays torch-free):
// the observation encoders with their host-side input preparation, the squashed-Gaussian actor,
// the twin critics, and the target-network updates.
#include <torch/torch.h>

#include <memory>
#include <string>
#include <utility>
#include <vector>

#include "learner/config.h"
#include "learner/rays.h"

namespace socnav {

inline constexpr int kActionDim = 2;

// ---------------------------------------------------------------------------------------------
// Encoders. Input: what a Preparer put on the device; output: [B, out_dim] features.
struct EncoderInput {
  torch::Tensor local, ped;  // uint8 [B, 1, N, N] codes (map encoders)
  torch::Tensor rays;        // float [B, rays] (rays encoder)
  torch::Tensor vec;         // float [B, V]
};

class EncoderBase : public torch::nn::Module {
 public:
  virtual torch::Tensor Forward(const EncoderInput& in) = 0;
  virtual bool has_weights() const { return false; }
  int64_t out_dim = 0;
};

// The encoder learner.encoder names; ConfigError when it does not fit the observation.
std::shared_ptr<EncoderBase> MakeEncoder(const SacConfig& c, const ObsSpec& spec);

// Host-side preparation: the uint8 maps (or the ray features) and the vector onto the device.
// Const and thread-safe: the update's shards prepare their rows concurrently.
class Preparer {
 public:
  Preparer(const SacConfig& c, const ObsSpec& spec, torch::Device device);
  // Rows [first, first + n) of `obs`. The `rays` encoder takes its features from `rays`
  // ([rows, features], the replay's) when given, else it computes them from the maps.
  EncoderInput operator()(const ObsView& obs, int n, int first = 0,
                          const float* rays = nullptr) const;

 private:
  ObsSpec spec_;
  torch::Device device_;
  std::string encoder_;
  std::unique_ptr<RayFeatures> rays_;
};

// ---------------------------------------------------------------------------------------------
// Actor and critics.
// Linear layers with ReLU between them, then `out` outputs (0: the trunk alone).
torch::nn::Sequential Mlp(int64_t in, const std::vector<int>& hidden, int64_t out);
// Xavier-uniform weights, zero biases (the reference's actor and critic initialisation).
void XavierInit(torch::nn::Module& m);
// log pi of a = tanh(u), u = mean + std eps: the Gaussian log density of u minus
// sum log(1 - tanh(u)^2), the latter as 2 (log 2 - u - softplus(-2u)) (exact, stable).
torch::Tensor SquashedLogProb(const torch::Tensor& u, const torch::Tensor& log_std,
                              const torch::Tensor& eps);

struct ActorImpl : torch::nn::Module {
  ActorImpl(int64_t in, const SacConfig& c)
      : log_std_min(c.log_std_min), log_std_max(c.log_std_max) {
    trunk = register_module("trunk", Mlp(in, c.hidden, 0));
    const int64_t h = c.hidden.empty() ? in : c.hidden.back();
    mean = register_module("mean", torch::nn::Linear(h, kActionDim));
    log_std = register_module("log_std", torch::nn::Linear(h, kActionDim));
    XavierInit(*this);
  }
  std::pair<torch::Tensor, torch::Tensor> Heads(const torch::Tensor& x) {
    const torch::Tensor h = trunk->forward(x);
    return {mean(h), torch::clamp(log_std(h), log_std_min, log_std_max)};
  }
  // Reparameterised sample with given noise: (action, log pi [B, 1]).
  std::pair<torch::Tensor, torch::Tensor> Sample(const torch::Tensor& x, const torch::Tensor& eps) {
    auto [mu, ls] = Heads(x);
    return Squash(mu, ls, eps);
  }
  static std::pair<torch::Tensor, torch::Tensor> Squash(const torch::Tensor& mu,
                                                        const torch::Tensor& ls,
                                                        const torch::Tensor& eps) {
    const torch::Tensor u = mu + ls.exp() * eps;
    return {torch::tanh(u), SquashedLogProb(u, ls, eps)};
  }
  torch::nn::Sequential trunk{nullptr};
  torch::nn::Linear mean{nullptr}, log_std{nullptr};
  double log_std_min, log_std_max;
};
TORCH_MODULE(Actor);

struct CriticImpl : torch::nn::Module {
  CriticImpl(int64_t in, const SacConfig& c) {
    q1 = register_module("q1", Mlp(in + kActionDim, c.hidden, 1));
    q2 = register_module("q2", Mlp(in + kActionDim, c.hidden, 1));
    XavierInit(*this);
  }
  std::pair<torch::Tensor, torch::Tensor> forward(const torch::Tensor& feat,
                                                  const torch::Tensor& action) {
    const torch::Tensor x = torch::cat({feat, action}, 1);
    return {q1->forward(x), q2->forward(x)};
  }
  torch::nn::Sequential q1{nullptr}, q2{nullptr};
};
TORCH_MODULE(Critic);

// Target networks: a copy of every parameter and buffer, and the Polyak average
// to = (1 - tau) to + tau from, of a whole module or of one tensor (the sharded step's).
void HardCopy(const torch::nn::Module& from, torch::nn::Module& to);
void Polyak(const torch::nn::Module& from, torch::nn::Module& to, double tau);
inline void PolyakTensor(const torch::Tensor& from, torch::Tensor& to, double tau) {
  to.mul_(1.0 - tau).add_(from, tau);
}

}  // namespace socnav
