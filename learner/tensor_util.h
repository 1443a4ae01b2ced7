#pragma once
// Tensor helpers of the SAC learner (internal to learner/, includes torch): the device, noise
// from counter-keyed streams, the data-parallel gradient average, parameter digests.
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "learner/sac.h"  // GradientReducer

namespace socnav {

// "cpu" or "cuda" (ConfigError when this libtorch sees no CUDA device).
torch::Device ResolveDevice(const std::string& name);

// n x dim standard normals from a counter-keyed stream, on the device.
torch::Tensor Noise(uint64_t seed, uint64_t stream, uint64_t call, int64_t n, int64_t dim,
                    torch::Device device);

// Data parallelism: the gradients of one optimiser's parameters averaged over the ranks through
// `reducer` (nullptr: nothing to do), so that every rank applies the same step.
void ReduceGradients(torch::optim::Optimizer& opt, GradientReducer* reducer);

// SHA-256 over named tensors: each name, shape and its float32 bytes, in the given order.
std::string Sha256Hex(const std::vector<std::pair<std::string, torch::Tensor>>& tensors);

// The named parameters of `modules` (prefixing each with its module's key), in order.
std::vector<std::pair<std::string, torch::Tensor>> NamedParams(
    const std::vector<std::pair<std::string, const torch::nn::Module*>>& modules);

// Copies a float tensor's values (on any device) to `out`.
void WriteActions(const torch::Tensor& a, float* out);

}  // namespace socnav
