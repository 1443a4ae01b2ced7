// The optimiser step split over threads (learner/optim_step.h) against torch's own Adam::step
// and Polyak average: the same ops on the same state, so the same bits.
#include "learner/optim_step.h"

#include <gtest/gtest.h>

#include <numeric>
#include <set>

namespace socnav {
namespace {

using torch::Tensor;

TEST(DealBySize, BalancesTheBinsAndUsesEveryIndexOnce) {
  const std::vector<int64_t> sizes = {65536, 256, 65536, 256, 41728, 256, 256, 1, 512, 2};
  const auto bins = DealBySize(sizes, 2);
  ASSERT_EQ(bins.size(), 2u);
  std::set<int> seen;
  int64_t load[2] = {0, 0};
  for (int b = 0; b < 2; ++b)
    for (int i : bins[size_t(b)]) {
      EXPECT_TRUE(seen.insert(i).second) << i;
      load[b] += sizes[size_t(i)];
    }
  EXPECT_EQ(seen.size(), sizes.size());
  // The two 65,536-element weights go to different threads.
  EXPECT_LT(std::abs(load[0] - load[1]), 41728);
  EXPECT_EQ(DealBySize(sizes, 1)[0].size(), sizes.size());
}

// Parameters of a few shapes, their copies, and per-shard gradients for `steps` steps.
struct Problem {
  explicit Problem(int seed) {
    torch::manual_seed(seed);
    for (auto shape : std::vector<std::vector<int64_t>>{{32, 17}, {32}, {5, 32}, {5}, {1}}) {
      params.push_back(torch::randn(shape).set_requires_grad(true));
      targets.push_back(torch::randn(shape));
    }
  }
  std::vector<Tensor> params, targets;
};

TEST(ShardedAdamStep, EqualsAdamStepAndPolyakBitForBit) {
  for (int threads : {1, 2, 3}) {
    Problem mine(4), theirs(4);
    torch::optim::Adam opt_mine(mine.params, torch::optim::AdamOptions(3e-3)),
        opt_theirs(theirs.params, torch::optim::AdamOptions(3e-3));
    std::vector<std::pair<Tensor, Tensor>> pairs;
    for (size_t i = 0; i < mine.params.size(); ++i)
      pairs.emplace_back(mine.params[i], mine.targets[i]);
    ShardPool pool(threads);
    ShardedAdamStep step(&opt_mine, mine.params, pairs, threads);
    const double tau = 0.005;
    for (int t = 0; t < 5; ++t) {
      // Two shards' gradients; the last parameter gets none from the second shard, and on
      // step 3 none at all (Adam still steps it, on a zero gradient).
      std::vector<std::vector<Tensor>> grads(2);
      for (size_t i = 0; i < mine.params.size(); ++i) {
        const bool none = i + 1 == mine.params.size();
        grads[0].push_back(none && t == 3 ? Tensor() : torch::randn_like(mine.params[i]));
        grads[1].push_back(none ? Tensor() : torch::randn_like(mine.params[i]));
      }
      {
        torch::NoGradGuard guard;
        for (size_t i = 0; i < theirs.params.size(); ++i) {
          Tensor g;
          for (auto& sg : grads)
            if (sg[i].defined()) g = g.defined() ? g + sg[i] : sg[i].clone();
          theirs.params[i].mutable_grad() = g.defined() ? g : torch::zeros_like(theirs.params[i]);
        }
      }
      opt_theirs.step();
      {
        torch::NoGradGuard guard;
        for (size_t i = 0; i < theirs.params.size(); ++i)
          theirs.targets[i].mul_(1.0 - tau).add_(theirs.params[i], tau);
      }
      std::vector<std::vector<Tensor>> copies(2);
      for (int s = 0; s < 2; ++s)
        for (auto& g : grads[size_t(s)]) copies[size_t(s)].push_back(g.defined() ? g.clone() : g);
      step.Run(pool, std::move(copies), nullptr, tau);
      for (size_t i = 0; i < mine.params.size(); ++i) {
        EXPECT_TRUE(torch::equal(mine.params[i], theirs.params[i]))
            << threads << " threads, step " << t << ", parameter " << i;
        EXPECT_TRUE(torch::equal(mine.targets[i], theirs.targets[i]))
            << threads << " threads, step " << t << ", target " << i;
      }
    }
    // The optimiser's own state moved with it, so its checkpoints are Adam's.
    for (size_t i = 0; i < mine.params.size(); ++i) {
      auto key = [](const Tensor& p) { return c10::guts::to_string(p.unsafeGetTensorImpl()); };
      const auto& a =
          static_cast<torch::optim::AdamParamState&>(*opt_mine.state().at(key(mine.params[i])));
      const auto& b =
          static_cast<torch::optim::AdamParamState&>(*opt_theirs.state().at(key(theirs.params[i])));
      EXPECT_EQ(a.step(), 5);
      EXPECT_TRUE(torch::equal(a.exp_avg_sq(), b.exp_avg_sq())) << i;
    }
  }
}

}  // namespace
}  // namespace socnav
