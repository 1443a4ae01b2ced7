#include "learner/tensor_util.h"

#include <openssl/evp.h>

#include <cstdio>
#include <cstring>

#include "core/error.h"
#include "core/rng.h"

namespace socnav {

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

// n x dim standard normals from a counter-keyed stream, on the device.
torch::Tensor Noise(uint64_t seed, uint64_t stream, uint64_t call, int64_t n, int64_t dim,
                    torch::Device device) {
  torch::Tensor t = torch::empty({n, dim}, torch::kFloat);
  float* p = t.data_ptr<float>();
  Rng rng(seed, stream, call);
  for (int64_t i = 0; i < n * dim; ++i) p[i] = float(rng.Normal());
  return device.is_cpu() ? t : t.to(device);
}

// Data parallelism: the gradients of one optimiser's parameters, flattened into one buffer,
// averaged over the ranks and copied back before the step. A parameter without a gradient gets
// zeros, so every rank applies the same step.
void ReduceGradients(torch::optim::Optimizer& opt, GradientReducer* reducer) {
  if (!reducer) return;
  torch::NoGradGuard guard;
  std::vector<torch::Tensor> grads;
  for (auto& group : opt.param_groups())
    for (auto& p : group.params()) {
      if (!p.grad().defined()) p.mutable_grad() = torch::zeros_like(p);
      grads.push_back(p.grad());
    }
  if (grads.empty()) return;
  std::vector<torch::Tensor> flat_parts;
  for (const auto& g : grads) flat_parts.push_back(g.reshape({-1}).to(torch::kCPU, torch::kFloat));
  torch::Tensor flat = torch::cat(flat_parts).contiguous();
  reducer->AllReduceMean(flat.data_ptr<float>(), flat.numel());
  int64_t at = 0;
  for (auto& g : grads) {
    g.copy_(flat.narrow(0, at, g.numel()).view_as(g));
    at += g.numel();
  }
}

// SHA-256 over named tensors: each name, shape and its float32 bytes, in the given order.
std::string Sha256Hex(const std::vector<std::pair<std::string, torch::Tensor>>& tensors) {
  EVP_MD_CTX* ctx = EVP_MD_CTX_new();
  EVP_DigestInit_ex(ctx, EVP_sha256(), nullptr);
  for (const auto& [name, t] : tensors) {
    const torch::Tensor c = t.detach().to(torch::kCPU, torch::kFloat).contiguous();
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
std::vector<std::pair<std::string, torch::Tensor>> NamedParams(
    const std::vector<std::pair<std::string, const torch::nn::Module*>>& modules) {
  std::vector<std::pair<std::string, torch::Tensor>> out;
  for (const auto& [key, m] : modules)
    for (const auto& p : m->named_parameters()) out.emplace_back(key + "." + p.key(), p.value());
  return out;
}

void WriteActions(const torch::Tensor& a, float* out) {
  const torch::Tensor c = a.to(torch::kCPU).contiguous();
  std::memcpy(out, c.data_ptr<float>(), sizeof(float) * size_t(c.numel()));
}

}  // namespace socnav
