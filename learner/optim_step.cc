#include "learner/optim_step.h"

#include <algorithm>
#include <cmath>
#include <numeric>

#include "core/error.h"
#include "learner/networks.h"
#include "learner/tensor_util.h"

namespace socnav {

using torch::Tensor;

std::vector<std::vector<int>> DealBySize(const std::vector<int64_t>& sizes, int k) {
  std::vector<int> order(sizes.size());
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](int a, int b) { return sizes[a] > sizes[b]; });
  std::vector<std::vector<int>> bins(size_t(std::max(1, k)));
  std::vector<int64_t> load(bins.size(), 0);
  for (int i : order) {
    const size_t b = size_t(std::min_element(load.begin(), load.end()) - load.begin());
    bins[b].push_back(i);
    load[b] += sizes[size_t(i)];
  }
  for (auto& b : bins) std::sort(b.begin(), b.end());
  return bins;
}

ShardedAdamStep::ShardedAdamStep(torch::optim::Adam* opt, std::vector<Tensor> params,
                                 std::vector<std::pair<Tensor, Tensor>> polyak, int shards)
    : opt_(opt), params_(std::move(params)), polyak_(std::move(polyak)) {
  if (opt_->param_groups().size() != 1) throw Error("ShardedAdamStep: one parameter group");
  std::vector<int64_t> sizes, polyak_sizes;
  for (const auto& p : params_) sizes.push_back(p.numel());
  for (const auto& [from, to] : polyak_) polyak_sizes.push_back(from.numel());
  mine_ = DealBySize(sizes, shards);
  mine_polyak_ = DealBySize(polyak_sizes, shards);
  state_.assign(params_.size(), nullptr);
  // The optimiser's state keys: a parameter's TensorImpl address, which Module::load keeps.
  for (const auto& p : params_) keys_.push_back(c10::guts::to_string(p.unsafeGetTensorImpl()));
}

// Adam::step creates a parameter's state on its first step; that insertion into the
// optimiser's map is done here, on one thread, before the threads step. The pointers are looked
// up again every step (the keys are not): Load replaces the optimiser's states.
void ShardedAdamStep::EnsureState() {
  auto& states = opt_->state();
  for (size_t i = 0; i < params_.size(); ++i) {
    const Tensor& p = params_[i];
    auto it = states.find(keys_[i]);
    if (it == states.end()) {
      auto st = std::make_unique<torch::optim::AdamParamState>();
      st->step(0);
      st->exp_avg(torch::zeros_like(p, torch::MemoryFormat::Preserve));
      st->exp_avg_sq(torch::zeros_like(p, torch::MemoryFormat::Preserve));
      it = states.emplace(keys_[i], std::move(st)).first;
    }
    state_[i] = static_cast<torch::optim::AdamParamState*>(it->second.get());
  }
}

void ShardedAdamStep::SumGradients(int shard, std::vector<std::vector<Tensor>>& grads) {
  torch::NoGradGuard guard;
  for (int i : mine_[size_t(shard)]) {
    Tensor g;
    for (auto& sg : grads) {
      if (!sg[size_t(i)].defined()) continue;
      g = g.defined() ? g.add_(sg[size_t(i)]) : sg[size_t(i)];
    }
    Tensor p = params_[size_t(i)];
    p.mutable_grad() = g.defined() ? g : torch::zeros_like(p);
  }
}

// Adam::step's ops for this thread's parameters, then its Polyak pairs.
void ShardedAdamStep::StepAndAverage(int shard, double tau) {
  torch::NoGradGuard guard;
  // The group's options, as Adam::step reads them (a loaded optimiser brings its own).
  const auto& o = static_cast<const torch::optim::AdamOptions&>(opt_->param_groups()[0].options());
  const double beta1 = std::get<0>(o.betas()), beta2 = std::get<1>(o.betas());
  for (int i : mine_[size_t(shard)]) {
    Tensor p = params_[size_t(i)];
    Tensor grad = p.grad();
    torch::optim::AdamParamState& st = *state_[size_t(i)];
    st.step(st.step() + 1);
    const double bias_correction1 = 1 - std::pow(beta1, double(st.step()));
    const double bias_correction2 = 1 - std::pow(beta2, double(st.step()));
    if (o.weight_decay() != 0) grad = grad.add(p, o.weight_decay());
    st.exp_avg().mul_(beta1).add_(grad, 1 - beta1);
    st.exp_avg_sq().mul_(beta2).addcmul_(grad, grad, 1 - beta2);
    const Tensor denom = (st.exp_avg_sq().sqrt() / std::sqrt(bias_correction2)).add_(o.eps());
    p.addcdiv_(st.exp_avg(), denom, -o.lr() / bias_correction1);
  }
  for (int i : mine_polyak_[size_t(shard)]) {
    auto& [from, to] = polyak_[size_t(i)];
    PolyakTensor(from, to, tau);
  }
}

void ShardedAdamStep::Run(ShardPool& pool, std::vector<std::vector<Tensor>> grads,
                          GradientReducer* reducer, double tau) {
  if (static_cast<const torch::optim::AdamOptions&>(opt_->param_groups()[0].options()).amsgrad())
    throw Error("ShardedAdamStep: amsgrad is not supported");
  EnsureState();
  const int k = int(mine_.size());
  if (reducer) {
    pool.Run([&](int s) {
      if (s < k) SumGradients(s, grads);
    });
    ReduceGradients(*opt_, reducer);
    pool.Run([&](int s) {
      if (s < k) StepAndAverage(s, tau);
    });
  } else {
    pool.Run([&](int s) {
      if (s >= k) return;
      SumGradients(s, grads);
      StepAndAverage(s, tau);
    });
  }
}

}  // namespace socnav
