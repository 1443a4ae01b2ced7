#include "learner/sac.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <fstream>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "core/rng.h"
#include "envs/sensor.h"
#include "learner/rays.h"
#include "learner/replay.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

// A point robot in [-1, 1]^2 that must reach a goal: observation (goal - p, p), action a
// velocity of 0.1 per step per unit; reward 10 x progress - 0.02 per step, +5 at the goal
// (within 0.1: terminated); 40 steps at most (truncated).
class PointEnv {
 public:
  static constexpr int kObs = 4, kMaxSteps = 40;
  PointEnv(int n, uint64_t seed) : n_(n), seed_(seed), s_(size_t(n)), obs_(size_t(n * kObs)) {
    final_obs_.resize(obs_.size());
    rewards_.resize(size_t(n));
    term_.resize(size_t(n));
    trunc_.resize(size_t(n));
    for (int e = 0; e < n; ++e) Reset(e);
  }
  void Step(const float* actions) {
    for (int e = 0; e < n_; ++e) {
      State& s = s_[size_t(e)];
      const double d0 = std::hypot(s.gx - s.x, s.gy - s.y);
      s.x = std::clamp(s.x + 0.1 * std::clamp(double(actions[2 * e]), -1.0, 1.0), -1.2, 1.2);
      s.y = std::clamp(s.y + 0.1 * std::clamp(double(actions[2 * e + 1]), -1.0, 1.0), -1.2, 1.2);
      const double d1 = std::hypot(s.gx - s.x, s.gy - s.y);
      ++s.steps;
      const bool success = d1 < 0.1;
      rewards_[size_t(e)] = float(10 * (d0 - d1) - 0.02 + (success ? 5 : 0));
      term_[size_t(e)] = success;
      trunc_[size_t(e)] = !success && s.steps >= kMaxSteps;
      Observe(e, &obs_[size_t(e * kObs)]);
      if (success || trunc_[size_t(e)]) {
        std::copy_n(&obs_[size_t(e * kObs)], kObs, &final_obs_[size_t(e * kObs)]);
        ++successes_;
        successes_ -= !success;
        ++episodes_;
        Reset(e);
      }
    }
  }
  ObsView obs() const { return {nullptr, nullptr, obs_.data()}; }
  ObsView final_obs() const { return {nullptr, nullptr, final_obs_.data()}; }
  const float* rewards() const { return rewards_.data(); }
  const uint8_t* terminated() const { return term_.data(); }
  const uint8_t* truncated() const { return trunc_.data(); }
  int episodes() const { return episodes_; }
  int successes() const { return successes_; }

 private:
  struct State {
    double x, y, gx, gy;
    int steps;
  };
  void Reset(int e) {
    Rng rng(seed_, uint64_t(e), uint64_t(++resets_));
    State& s = s_[size_t(e)];
    s = {rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1), rng.Uniform(-1, 1), 0};
    Observe(e, &obs_[size_t(e * kObs)]);
  }
  void Observe(int e, float* o) const {
    const State& s = s_[size_t(e)];
    o[0] = float(s.gx - s.x);
    o[1] = float(s.gy - s.y);
    o[2] = float(s.x);
    o[3] = float(s.y);
  }
  int n_;
  uint64_t seed_;
  std::vector<State> s_;
  std::vector<float> obs_, final_obs_, rewards_;
  std::vector<uint8_t> term_, trunc_;
  int episodes_ = 0, successes_ = 0;
  uint64_t resets_ = 0;
};

SacConfig SmallConfig() {
  SacConfig c;
  c.encoder = "vector";
  c.hidden = {64, 64};
  c.batch_size = 64;
  c.actor_lr = c.critic_lr = c.alpha_lr = 1e-3;
  c.gamma = 0.95;
  c.seed = 1;
  return c;
}

// Success rate of `episodes` deterministic episodes (fresh env, other seeds than training).
double Evaluate(SacLearner& learner, int episodes) {
  PointEnv env(1, 999);
  float a[2];
  while (env.episodes() < episodes) {
    learner.Act(env.obs(), 1, true, a);
    env.Step(a);
  }
  return double(env.successes()) / env.episodes();
}

TEST(SacTest, LearnsPointRobotTask) {
  ApplyTorchThreads(1);
  const auto t0 = std::chrono::steady_clock::now();
  const int n = 4;
  SacLearner learner(SmallConfig(), ObsSpec{0, PointEnv::kObs});
  ReplayConfig rc;
  rc.capacity = 50000;
  ReplayBuffer replay(rc, ObsSpec{0, PointEnv::kObs}, n);
  PointEnv env(n, 1);
  replay.Start(env.obs());
  const double before = Evaluate(learner, 50);
  Rng rng(2);
  ReplayBatch batch;
  std::vector<float> actions(2 * n);
  for (int step = 0; step < 4000; ++step) {
    if (step < 250) {
      for (auto& a : actions) a = float(rng.Uniform(-1, 1));
    } else {
      learner.Act(env.obs(), n, false, actions.data());
    }
    env.Step(actions.data());
    replay.Add(actions.data(), env.rewards(), env.terminated(), env.truncated(), env.obs(),
               env.final_obs(), nullptr);
    if (step >= 250) {
      replay.Sample(learner.config().batch_size, &batch);
      learner.Update(batch);
    }
  }
  const double after = Evaluate(learner, 100);
  const double seconds =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  std::printf("point robot: success %.2f before, %.2f after %lld updates (%.1f s), alpha %.3f\n",
              before, after, static_cast<long long>(learner.updates()), seconds, learner.alpha());
  EXPECT_LT(before, 0.3);
  EXPECT_GE(after, 0.9);  // the time is printed, not asserted: speed is for benchmarks
}

TEST(SacTest, SquashedGaussianLogProbMatchesNumericDensity) {
  const float mean[2] = {0.3f, -0.8f}, log_std[2] = {-0.5f, 0.2f};
  // Density of a = tanh(u): log N(u) - log |da/du|, the derivative by central differences.
  for (float e0 : {-1.5f, 0.f, 0.7f}) {
    for (float e1 : {-0.3f, 1.2f}) {
      const float eps[2] = {e0, e1};
      float a[2];
      const double logp = SquashedGaussianSample(mean, log_std, eps, 2, a);
      double numeric = 0;
      for (int i = 0; i < 2; ++i) {
        const double s = std::exp(double(log_std[i])), u = mean[i] + s * eps[i], h = 1e-5;
        const double jac = (std::tanh(u + h) - std::tanh(u - h)) / (2 * h);
        numeric += -0.5 * eps[i] * eps[i] - std::log(s) - 0.5 * std::log(2 * M_PI) - std::log(jac);
      }
      EXPECT_NEAR(logp, numeric, 1e-5);
    }
  }
  // The density integrates to 1 over (-1, 1)^2 (midpoint rule in u-space-free action space).
  const int k = 200;
  double total = 0;
  for (int i = 0; i < k; ++i) {
    for (int j = 0; j < k; ++j) {
      const double a0 = -1 + (i + 0.5) * 2.0 / k, a1 = -1 + (j + 0.5) * 2.0 / k;
      const float eps[2] = {float((std::atanh(a0) - mean[0]) / std::exp(double(log_std[0]))),
                            float((std::atanh(a1) - mean[1]) / std::exp(double(log_std[1])))};
      float a[2];
      total += std::exp(SquashedGaussianSample(mean, log_std, eps, 2, a)) * (2.0 / k) * (2.0 / k);
    }
  }
  EXPECT_NEAR(total, 1.0, 0.01);
}

// A replay of random map observations for the map encoders.
void FillRandom(ReplayBuffer* replay, int transitions, uint64_t seed) {
  const ObsSpec& s = replay->spec();
  const int n = replay->num_envs();
  Rng rng(seed);
  std::vector<uint8_t> local(size_t(n * s.map_bytes())), ped(local.size());
  std::vector<float> vec(size_t(n * s.vector_size));
  auto fill = [&] {
    for (auto& c : local) c = uint8_t(rng.Below(3));
    for (auto& c : ped) c = uint8_t(rng.Below(8) == 0);
    for (auto& v : vec) v = float(rng.Uniform(-1, 1));
  };
  fill();
  replay->Start({local.data(), ped.data(), vec.data()});
  std::vector<float> actions(size_t(2 * n)), rewards(static_cast<size_t>(n));
  std::vector<uint8_t> term(static_cast<size_t>(n)), trunc(static_cast<size_t>(n));
  for (int t = 0; t < transitions / n; ++t) {
    for (auto& a : actions) a = float(rng.Uniform(-1, 1));
    for (auto& r : rewards) r = float(rng.Uniform(-1, 1));
    for (auto& x : term) x = rng.Below(20) == 0;
    for (auto& x : trunc) x = rng.Below(30) == 0;
    fill();
    replay->Add(actions.data(), rewards.data(), term.data(), trunc.data(),
                {local.data(), ped.data(), vec.data()}, {local.data(), ped.data(), vec.data()},
                nullptr);
  }
}

// A batch of `size` random map observations (from a replay of `transitions` of one env).
ReplayBatch RandomBatch(int transitions, int size, uint64_t seed) {
  ReplayConfig rc;
  rc.capacity = transitions;
  ReplayBuffer replay(rc, ObsSpec{100, kVectorObsSize}, 1);
  FillRandom(&replay, transitions, seed);
  ReplayBatch batch;
  replay.Sample(size, &batch);
  return batch;
}

SacConfig MapConfig(const std::string& encoder) {
  SacConfig c;
  c.encoder = encoder;
  c.hidden = {32, 32};
  c.feature_dim = 32;
  c.batch_size = 8;
  c.seed = 4;
  return c;
}

TEST(SacTest, SaveLoadGivesIdenticalActionsAndNextLosses) {
  ApplyTorchThreads(1);
  const auto dir = testing::TempDir("sac_ckpt");
  for (const std::string encoder : {"rays", "cnn"}) {
    const ObsSpec spec{100, kVectorObsSize};
    ReplayConfig rc;
    rc.capacity = 200;
    ReplayBuffer replay(rc, spec, 2);
    FillRandom(&replay, 200, 3);
    std::vector<ReplayBatch> batches(6);
    for (auto& b : batches) replay.Sample(8, &b);

    SacLearner a(MapConfig(encoder), spec);
    for (int i = 0; i < 3; ++i) a.Update(batches[size_t(i)]);
    a.counters()["env_steps"] = 1234;
    a.Save(dir / "l.ckpt");
    EXPECT_FALSE(std::filesystem::exists(dir / ("l.ckpt.tmp." + std::to_string(::getpid()))));

    SacConfig other = MapConfig(encoder);
    other.seed = 99;  // different initial weights: everything must come from the file
    SacLearner b(other, spec);
    b.Load(dir / "l.ckpt");
    EXPECT_EQ(b.updates(), 3);
    EXPECT_EQ(b.counters()["env_steps"], 1234);
    EXPECT_EQ(a.alpha(), b.alpha());
    std::vector<float> xa(16), xb(16);
    a.Act(batches[0].obs(), 8, true, xa.data());
    b.Act(batches[0].obs(), 8, true, xb.data());
    EXPECT_EQ(xa, xb) << encoder;
    for (int i = 3; i < 6; ++i) {
      const SacLosses la = a.Update(batches[size_t(i)]), lb = b.Update(batches[size_t(i)]);
      EXPECT_EQ(la.critic, lb.critic) << encoder << " update " << i;
      EXPECT_EQ(la.actor, lb.actor) << encoder << " update " << i;
      EXPECT_EQ(la.alpha_loss, lb.alpha_loss) << encoder << " update " << i;
    }
    // A policy copy and a policy from the checkpoint act as the learner.
    a.Save(dir / "l.ckpt");
    auto p1 = a.MakePolicy();
    auto p2 = SacPolicy::FromCheckpoint(dir / "l.ckpt");
    std::vector<float> x1(16), x2(16);
    a.Act(batches[1].obs(), 8, true, xa.data());
    p1->Act(batches[1].obs(), 8, true, x1.data());
    p2->Act(batches[1].obs(), 8, true, x2.data());
    EXPECT_EQ(xa, x1) << encoder;
    EXPECT_EQ(xa, x2) << encoder;
  }
  std::filesystem::remove_all(dir);
}

// With no hidden layers the actor's mean is linear in its weights, so the average of two
// checkpoints acts with the average of their pre-tanh means.
TEST(SacTest, AverageCheckpointsAveragesTheWeights) {
  ApplyTorchThreads(1);
  const auto dir = testing::TempDir("sac_avg");
  const ObsSpec spec{0, 5};
  SacConfig c = SmallConfig();
  c.hidden = {};
  SacLearner a(c, spec);
  c.seed = 2;
  SacLearner b(c, spec);
  a.Save(dir / "a.ckpt");
  b.Save(dir / "b.ckpt");
  AverageCheckpoints({dir / "a.ckpt", dir / "b.ckpt"}, dir / "ab.ckpt");
  auto ab = SacPolicy::FromCheckpoint(dir / "ab.ckpt");
  ReplayBatch batch;
  batch.Resize(4, spec);
  Rng rng(3);
  for (auto& v : batch.vector_obs) v = float(rng.Uniform(-1, 1));
  std::vector<float> xa(8), xb(8), xab(8);
  a.Act(batch.obs(), 4, true, xa.data());
  b.Act(batch.obs(), 4, true, xb.data());
  ab->Act(batch.obs(), 4, true, xab.data());
  for (int i = 0; i < 8; ++i) {
    EXPECT_NE(xa[size_t(i)], xb[size_t(i)]);
    EXPECT_NEAR(std::atanh(xab[size_t(i)]),
                0.5 * (std::atanh(xa[size_t(i)]) + std::atanh(xb[size_t(i)])), 1e-4);
  }
  // Another architecture is refused, saying what differs.
  SacConfig wide = SmallConfig();
  SacLearner w(wide, spec);
  w.Save(dir / "w.ckpt");
  try {
    AverageCheckpoints({dir / "a.ckpt", dir / "w.ckpt"}, dir / "aw.ckpt");
    ADD_FAILURE();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("hidden"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(std::filesystem::exists(dir / "aw.ckpt"));
  std::filesystem::remove_all(dir);
}

// Collection with train.mean_action_fraction: the last rows act with the mean, the others
// sample exactly as a plain sampling call with the same noise counter would.
TEST(SacTest, MeanRowsActWithTheMeanAndLeaveTheOtherRowsAlone) {
  ApplyTorchThreads(1);
  const ReplayBatch batch = RandomBatch(50, 8, 5);
  SacLearner learner(MapConfig("rays"), ObsSpec{100, kVectorObsSize});
  auto policy = learner.MakePolicy();
  std::vector<float> mean(16), sampled(16), mixed(16);
  policy->Act(batch.obs(), 8, true, mean.data());
  policy->set_noise(7, 0);
  policy->Act(batch.obs(), 8, false, sampled.data());
  policy->set_noise(7, 0);
  policy->Act(batch.obs(), 8, false, mixed.data(), /*mean_rows=*/3);
  for (int i = 0; i < 16; ++i) {
    const int row = i / 2;
    if (row < 5)
      EXPECT_EQ(mixed[size_t(i)], sampled[size_t(i)]) << i;
    else
      EXPECT_EQ(mixed[size_t(i)], mean[size_t(i)]) << i;
  }
  EXPECT_NE(std::vector<float>(sampled.begin() + 10, sampled.end()),
            std::vector<float>(mean.begin() + 10, mean.end()));
}

TEST(SacTest, RefusesBadCorruptAndMismatchedCheckpoints) {
  const auto dir = testing::TempDir("sac_bad");
  const ObsSpec spec{100, kVectorObsSize};
  SacLearner a(MapConfig("rays"), spec);
  a.Save(dir / "good.ckpt");
  const std::string good = ReadFile(dir / "good.ckpt");
  auto expect_refused = [&](const std::filesystem::path& p, SacLearner& l, const std::string& why) {
    try {
      l.Load(p);
      ADD_FAILURE() << "loaded " << p;
    } catch (const InputError& e) {
      EXPECT_NE(std::string(e.what()).find(why), std::string::npos) << e.what();
    }
  };
  SacLearner b(MapConfig("rays"), spec);
  expect_refused(dir / "missing.ckpt", b, "no such file");
  WriteFileAtomic(dir / "junk.ckpt", "hello, not a checkpoint at all");
  expect_refused(dir / "junk.ckpt", b, "not a socnav SAC learner checkpoint");
  WriteFileAtomic(dir / "short.ckpt", good.substr(0, good.size() / 2));
  expect_refused(dir / "short.ckpt", b, "truncated");
  std::string flipped = good;
  flipped[flipped.size() - 100] = char(flipped[flipped.size() - 100] ^ 1);
  WriteFileAtomic(dir / "flipped.ckpt", flipped);
  expect_refused(dir / "flipped.ckpt", b, "checksum");
  std::string version = good;
  version[8] = 7;
  WriteFileAtomic(dir / "version.ckpt", version);
  expect_refused(dir / "version.ckpt", b, "format version 7");

  SacConfig wide = MapConfig("rays");
  wide.hidden = {64, 64};
  SacLearner c(wide, spec);
  expect_refused(dir / "good.ckpt", c, "hidden is [32, 32] in the checkpoint, [64, 64] here");
  SacLearner d(MapConfig("cnn"), spec);
  expect_refused(dir / "good.ckpt", d, "encoder is rays in the checkpoint, cnn here");
  SacLearner e(MapConfig("rays"), ObsSpec{100, 30});
  expect_refused(dir / "good.ckpt", e, "vector_size is 26 in the checkpoint, 30 here");
  // Learning rates may change on resume.
  SacConfig lr = MapConfig("rays");
  lr.critic_lr = 1e-4;
  SacLearner f(lr, spec);
  EXPECT_NO_THROW(f.Load(dir / "good.ckpt"));
  std::filesystem::remove_all(dir);
}

TEST(SacTest, TerminalTransitionsDoNotBootstrap) {
  const ObsSpec spec{0, 3};
  ReplayConfig rc;
  rc.capacity = 64;
  ReplayBuffer replay(rc, spec, 1);
  const float v[3] = {0.1f, 0.2f, 0.3f}, a[2] = {0.5f, -0.5f}, r = 1.f;
  const uint8_t zero = 0;
  replay.Start({nullptr, nullptr, v});
  for (int i = 0; i < 40; ++i)
    replay.Add(a, &r, &zero, &zero, {nullptr, nullptr, v}, {nullptr, nullptr, v}, nullptr);
  ReplayBatch batch;
  replay.Sample(16, &batch);
  SacConfig c = SmallConfig();
  c.gamma = 0.9;
  SacLearner bootstrapped(c, spec), terminal(c, spec);
  const double l0 = bootstrapped.Update(batch).critic;
  std::fill(batch.terminated.begin(), batch.terminated.end(), 1);
  const double l1 = terminal.Update(batch).critic;
  // Identical weights and noise: only the bootstrap term differs.
  EXPECT_NE(l0, l1);
  SacConfig g0 = c;
  g0.gamma = 0;
  SacLearner no_future(g0, spec);
  std::fill(batch.terminated.begin(), batch.terminated.end(), 0);
  EXPECT_DOUBLE_EQ(no_future.Update(batch).critic, l1);
}

// A one-step task (every transition terminal): reward 1 - |a - best|^2. Half the batch holds
// demonstrations of `demo`, the other half uniform random actions, so the critic learns where
// the reward is.
const float kBestAction[2] = {0.8f, -0.6f};
ReplayBatch DemoBatch(const float demo[2]) {
  const ObsSpec spec{0, 3};
  ReplayBatch batch;
  batch.Resize(256, spec);
  Rng rng(5);
  for (int b = 0; b < batch.size; ++b) {
    for (int k = 0; k < 3; ++k) batch.vector_obs[size_t(3 * b + k)] = 0.1f * float(k + 1);
    const bool is_demo = b % 2 == 0;
    for (int k = 0; k < 2; ++k)
      batch.actions[size_t(2 * b + k)] = is_demo ? demo[k] : float(rng.Uniform(-1, 1));
    const float d0 = batch.actions[size_t(2 * b)] - kBestAction[0];
    const float d1 = batch.actions[size_t(2 * b + 1)] - kBestAction[1];
    batch.rewards[size_t(b)] = 1.f - d0 * d0 - d1 * d1;
    batch.terminated[size_t(b)] = 1;
    batch.demos[size_t(b)] = is_demo;
  }
  batch.next_vector_obs = batch.vector_obs;
  return batch;
}

// The distance of the mean action to the best after `updates` updates on DemoBatch(demo), and
// the mean fraction of the batch the cloning term pulled over the last 50.
std::pair<double, double> TrainOnDemonstrations(double bc_weight, const float demo[2],
                                                int updates) {
  const ObsSpec spec{0, 3};
  const float* best = kBestAction;
  const ReplayBatch batch = DemoBatch(demo);
  SacConfig c = SmallConfig();
  c.bc.weight = bc_weight;
  SacLearner learner(c, spec);
  double pulled = 0;
  for (int i = 0; i < updates; ++i) {
    const SacLosses l = learner.Update(batch);
    if (i >= updates - 50) pulled += l.bc_rows / 50;
  }
  float a[2];
  learner.Act(batch.obs(), 1, true, a);
  return {std::hypot(a[0] - best[0], a[1] - best[1]), pulled};
}

TEST(SacTest, BehaviourCloningFollowsOnlyDemonstrationsTheCriticRatesHigher) {
  ApplyTorchThreads(1);
  const float good[2] = {0.8f, -0.6f}, bad[2] = {-0.8f, 0.6f};
  const int updates = 150;
  const auto [plain, plain_pulled] = TrainOnDemonstrations(0.0, good, updates);
  const auto [cloned, cloned_pulled] = TrainOnDemonstrations(1.0, good, updates);
  const auto [strong, strong_pulled] = TrainOnDemonstrations(10.0, good, updates);
  const auto [filtered, bad_pulled] = TrainOnDemonstrations(10.0, bad, updates);
  std::printf(
      "distance to the best action after %d updates: plain %.3f, cloned %.3f (pulled "
      "%.3f), x10 %.3f (pulled %.3f), bad demonstrations x10 %.3f (pulled %.3f)\n",
      updates, plain, cloned, cloned_pulled, strong, strong_pulled, filtered, bad_pulled);
  // Good demonstrations (half the batch): the critic rates them above the mean action, so they
  // are all pulled, and the mean action gets there sooner than by the critic's gradient alone
  // (the entropy term holds it back from the edge of the squashed range).
  EXPECT_EQ(plain_pulled, 0.0);
  EXPECT_GT(cloned_pulled, 0.4);
  EXPECT_LT(cloned, 0.8 * plain);
  EXPECT_LT(strong, 0.5 * plain);
  // Bad ones: rated below the policy's action, so not followed even at 10x the weight.
  EXPECT_LT(bad_pulled, 0.02);
  EXPECT_LT(filtered, 1.5 * plain + 0.05);
}

TEST(SacTest, BehaviourCloningWeightDecaysToZeroOverItsUpdates) {
  ApplyTorchThreads(1);
  const ReplayBatch batch = DemoBatch(kBestAction);
  SacConfig c = SmallConfig();
  c.bc.weight = 2.0;
  c.bc.decay_updates = 40;
  SacLearner learner(c, ObsSpec{0, 3});
  std::vector<SacLosses> l;
  for (int i = 0; i < 60; ++i) l.push_back(learner.Update(batch));
  EXPECT_DOUBLE_EQ(l[0].bc_weight, 2.0);
  EXPECT_DOUBLE_EQ(l[20].bc_weight, 1.0);
  double pulled = 0;
  for (int i = 0; i < 40; ++i) pulled = std::max(pulled, l[size_t(i)].bc_rows);
  EXPECT_GT(pulled, 0.4);  // cloning while the weight lasts
  for (int i = 40; i < 60; ++i) {
    EXPECT_EQ(l[size_t(i)].bc_weight, 0.0) << i;
    EXPECT_EQ(l[size_t(i)].bc_rows, 0.0) << i;  // off: the term is not even computed
  }
  // The schedule runs on the checkpointed update count, so a resumed learner goes on from it.
  const auto path = std::filesystem::temp_directory_path() / "socnav_bc_decay.ckpt";
  SacLearner early(c, ObsSpec{0, 3});
  for (int i = 0; i < 30; ++i) early.Update(batch);
  early.Save(path);
  SacLearner resumed(c, ObsSpec{0, 3});
  resumed.Load(path);
  EXPECT_DOUBLE_EQ(resumed.Update(batch).bc_weight, 0.5);
  std::filesystem::remove(path);
}

TEST(SacTest, EncodersRunOnMaps) {
  ApplyTorchThreads(1);
  const ObsSpec spec{100, kVectorObsSize};
  const ReplayBatch batch = RandomBatch(64, 2, 8);
  for (const std::string encoder : {"rays", "cnn", "paper", "vector"}) {
    SacConfig c = MapConfig(encoder);
    c.batch_size = 2;
    SacLearner l(c, spec);
    const SacLosses loss = l.Update(batch);
    EXPECT_TRUE(std::isfinite(loss.critic)) << encoder;
    float act[4];
    l.Act(batch.obs(), 2, false, act);
    for (float x : act) EXPECT_LE(std::fabs(x), 1.f) << encoder;
  }
  SacConfig c = MapConfig("cnn");
  EXPECT_THROW(SacLearner(c, ObsSpec{0, 26}), ConfigError);
  if (!CudaAvailable()) {
    c.device = "cuda";
    try {
      SacLearner l(c, spec);
      ADD_FAILURE();
    } catch (const ConfigError& e) {
      EXPECT_NE(std::string(e.what()).find("learner.device=cuda"), std::string::npos);
    }
  }
}

TEST(RaysTest, RangesToWallAndPedestrianAhead) {
  const int n = 100;
  RaysConfig rc;
  rc.count = 3;  // -45, 0, +45 degrees
  RayFeatures rays(rc, n);
  std::vector<uint8_t> local(size_t(n * n), kEgoUnknown), ped(size_t(n * n), 0);
  // Free ahead up to 2 m (20 cells), a wall from there; a pedestrian 1 m ahead.
  for (int c = 50; c < 70; ++c)
    for (int r = 45; r < 55; ++r) local[size_t(r * n + c)] = kEgoFree;
  for (int r = 45; r < 55; ++r) local[size_t(r * n + 70)] = kEgoOccupied;
  ped[size_t(49 * n + 60)] = ped[size_t(50 * n + 60)] = 1;
  std::vector<float> f(size_t(rays.size()));
  rays.Compute(local.data(), ped.data(), 1, f.data());
  // The middle ray: blocked at 20 of 50 cells by a wall, a pedestrian at 10 of 50.
  EXPECT_NEAR(f[3], 20.0 / 50, 0.01);
  EXPECT_EQ(f[4], 1.f);
  EXPECT_NEAR(f[5], 10.0 / 50, 0.01);
  // The side rays leave the free strip into unknown cells, and see no pedestrian.
  EXPECT_LT(f[0], 0.2f);
  EXPECT_EQ(f[1], 0.f);
  EXPECT_EQ(f[2], 1.f);
}

}  // namespace
}  // namespace socnav
