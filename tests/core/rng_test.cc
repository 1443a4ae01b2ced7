// core/rng.h: streams keyed by (seed, keys), so a result never depends on the thread count or
// the order in which streams are drawn.
#include "core/rng.h"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <set>
#include <vector>

namespace socnav {
namespace {

// The first draws of stream (seed, env) for every env, computed with `threads` OpenMP threads
// and the envs visited in the given order.
std::vector<uint64_t> Draws(int threads, bool reversed) {
  constexpr int kEnvs = 64, kDraws = 16;
  std::vector<uint64_t> out(size_t(kEnvs) * kDraws);
#pragma omp parallel for num_threads(threads) schedule(dynamic, 1)
  for (int i = 0; i < kEnvs; ++i) {
    const int env = reversed ? kEnvs - 1 - i : i;
    Rng rng(7, uint64_t(env), 3);
    for (int d = 0; d < kDraws; ++d) out[size_t(env) * kDraws + size_t(d)] = rng.Next();
  }
  return out;
}

TEST(Rng, StreamsDoNotDependOnThreadsOrOrder) {
  const std::vector<uint64_t> one = Draws(1, false);
  EXPECT_EQ(one, Draws(2, false));
  EXPECT_EQ(one, Draws(4, true));
  // Different keys give different streams (no two envs share a first draw).
  std::set<uint64_t> firsts;
  for (size_t e = 0; e < one.size(); e += 16) firsts.insert(one[e]);
  EXPECT_EQ(firsts.size(), 64u);
}

TEST(Rng, EveryKeyChangesTheStream) {
  const uint64_t base = Rng(1, 2, 3, 4).Next();
  EXPECT_NE(base, Rng(0, 2, 3, 4).Next());
  EXPECT_NE(base, Rng(1, 0, 3, 4).Next());
  EXPECT_NE(base, Rng(1, 2, 0, 4).Next());
  EXPECT_NE(base, Rng(1, 2, 3, 0).Next());
  EXPECT_EQ(base, Rng(1, 2, 3, 4).Next());
}

TEST(Rng, DistributionsStayInRangeWithTheRightMoments) {
  Rng rng(42);
  constexpr int kN = 200000;
  double sum = 0, sum_sq = 0, normal_sum = 0, normal_sq = 0;
  int below_counts[5] = {0, 0, 0, 0, 0};
  for (int i = 0; i < kN; ++i) {
    const double u = rng.Uniform(-2, 3);
    ASSERT_GE(u, -2);
    ASSERT_LT(u, 3);
    sum += u;
    sum_sq += u * u;
    const uint64_t b = rng.Below(5);
    ASSERT_LT(b, 5u);
    ++below_counts[b];
    const int k = rng.Int(-1, 1);
    ASSERT_GE(k, -1);
    ASSERT_LE(k, 1);
    const double z = rng.Normal();
    normal_sum += z;
    normal_sq += z * z;
  }
  EXPECT_NEAR(sum / kN, 0.5, 0.02);                    // mean of U(-2, 3)
  EXPECT_NEAR(sum_sq / kN - 0.25, 25.0 / 12.0, 0.05);  // its variance
  for (int c : below_counts) EXPECT_NEAR(double(c) / kN, 0.2, 0.01);
  EXPECT_NEAR(normal_sum / kN, 0.0, 0.01);
  EXPECT_NEAR(normal_sq / kN, 1.0, 0.02);
}

}  // namespace
}  // namespace socnav
