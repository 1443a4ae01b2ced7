#pragma once
// An optimiser step split over the update's threads (torch; internal to learner/).
//
// torch::optim::Adam::step is one serial loop over the parameters, and at two learner threads
// it and the Polyak average were a sixth of an update with the second core idle (issue 27).
// Here the parameters are dealt out to the pool's threads by size, and each thread sums the
// shards' gradients of its parameters, steps them with the ops Adam::step runs, on the state
// torch's Adam keeps (so optimiser checkpoints are unchanged), then Polyak-averages its share
// of the target networks.
#include <torch/torch.h>

#include <string>
#include <utility>
#include <vector>

#include "learner/sac.h"  // GradientReducer
#include "learner/shard_pool.h"

namespace socnav {

class ShardedAdamStep {
 public:
  // `opt` steps `params` (one parameter group, no amsgrad); `polyak` pairs (from, to) are
  // averaged to = (1 - tau) to + tau from after the step.
  ShardedAdamStep(torch::optim::Adam* opt, std::vector<torch::Tensor> params,
                  std::vector<std::pair<torch::Tensor, torch::Tensor>> polyak, int shards);

  // grads[s][i]: shard s's gradient of params[i] (undefined: none from that shard). Their sum
  // becomes params[i].grad (zeros when no shard has one), averaged over the ranks by `reducer`
  // when there is one, then Adam steps and the Polyak pairs follow.
  void Run(ShardPool& pool, std::vector<std::vector<torch::Tensor>> grads, GradientReducer* reducer,
           double tau);

 private:
  void SumGradients(int shard, std::vector<std::vector<torch::Tensor>>& grads);
  void StepAndAverage(int shard, double tau);
  void EnsureState();

  torch::optim::Adam* opt_;
  std::vector<torch::Tensor> params_;
  std::vector<std::pair<torch::Tensor, torch::Tensor>> polyak_;
  std::vector<std::vector<int>> mine_, mine_polyak_;  // per thread: its indices
  std::vector<torch::optim::AdamParamState*> state_;  // per parameter, once it exists
  std::vector<std::string> keys_;                     // per parameter: its key in opt_->state()
};

// Indices of `sizes` dealt to `k` bins, largest first into the lightest bin.
std::vector<std::vector<int>> DealBySize(const std::vector<int64_t>& sizes, int k);

}  // namespace socnav
