// The sharded SAC update (learner/sac.cc) against a plain one-batch update written here, as the
// learner was before its batch was split over threads: same initial weights, batch and noise;
// losses and every parameter must agree within 1e-5 after several updates.
#include <gtest/gtest.h>
#include <torch/torch.h>

#include <cmath>
#include <sstream>
#include <vector>

#include "core/rng.h"
#include "envs/sensor.h"
#include "learner/checkpoint_format.h"
#include "learner/networks.h"
#include "learner/sac.h"

namespace socnav {
namespace {

using torch::Tensor;
namespace nn = torch::nn;

constexpr uint64_t kUpdateStream = 0x0d;  // learner/sac.cc's update noise stream

// The plain update: one batch, torch's Adam, gradients through backward().
struct Reference {
  Reference(const SacConfig& c, const ObsSpec& spec, const std::string& checkpoint)
      : config(c), prepare(c, spec, torch::kCPU) {
    encoder = MakeEncoder(c, spec);
    actor = Actor(encoder->out_dim, c);
    critic = Critic(encoder->out_dim, c);
    target = Critic(encoder->out_dim, c);
    const ParsedCheckpoint p = ParseCheckpoint(checkpoint, "initial");
    torch::serialize::InputArchive archive;
    std::istringstream in(p.payload);
    archive.load_from(in);
    Load(archive, "actor", *actor);
    Load(archive, "critic", *critic);
    Load(archive, "target_critic", *target);
    archive.read("log_alpha", log_alpha);
    log_alpha = log_alpha.clone().set_requires_grad(true);
    for (auto& p : target->parameters()) p.set_requires_grad(false);
    critic_opt = std::make_unique<torch::optim::Adam>(critic->parameters(),
                                                      torch::optim::AdamOptions(c.critic_lr));
    actor_opt = std::make_unique<torch::optim::Adam>(actor->parameters(),
                                                     torch::optim::AdamOptions(c.actor_lr));
    alpha_opt = std::make_unique<torch::optim::Adam>(std::vector<Tensor>{log_alpha},
                                                     torch::optim::AdamOptions(c.alpha_lr));
  }
  static void Load(torch::serialize::InputArchive& a, const char* key, nn::Module& m) {
    torch::serialize::InputArchive sub;
    a.read(key, sub);
    m.load(sub);
  }

  SacLosses Update(const ReplayBatch& batch, int64_t call) {
    const int64_t b = batch.size;
    const EncoderInput in = prepare(batch.obs(), int(b)),
                       next_in = prepare(batch.next_obs(), int(b));
    const Tensor action =
        torch::from_blob(const_cast<float*>(batch.actions.data()), {b, 2}, torch::kFloat).clone();
    const Tensor reward =
        torch::from_blob(const_cast<float*>(batch.rewards.data()), {b, 1}, torch::kFloat).clone();
    const Tensor not_done =
        1.0 - torch::from_blob(const_cast<uint8_t*>(batch.terminated.data()), {b, 1}, torch::kUInt8)
                  .to(torch::kFloat);
    const Tensor demo =
        torch::from_blob(const_cast<uint8_t*>(batch.demos.data()), {b, 1}, torch::kUInt8)
            .to(torch::kFloat);
    Tensor eps = torch::empty({2 * b, 2});
    Rng rng(config.seed, kUpdateStream, uint64_t(call));
    for (int64_t i = 0; i < 4 * b; ++i) eps.data_ptr<float>()[i] = float(rng.Normal());
    const Tensor alpha = log_alpha.detach().exp();
    SacLosses out;
    Tensor tgt;
    {
      torch::NoGradGuard guard;
      const Tensor nf = encoder->Forward(next_in);
      auto [na, nlogp] = actor->Sample(nf, eps.narrow(0, 0, b));
      auto [t1, t2] = target->forward(nf, na);
      tgt = reward + config.gamma * not_done * (torch::min(t1, t2) - alpha * nlogp);
    }
    const Tensor feat = encoder->Forward(in);
    auto [q1, q2] = critic->forward(feat, action);
    const Tensor critic_loss = torch::mse_loss(q1, tgt) + torch::mse_loss(q2, tgt);
    critic_opt->zero_grad();
    critic_loss.backward();
    critic_opt->step();

    for (auto& p : critic->parameters()) p.set_requires_grad(false);
    auto [mu, ls] = actor->Heads(feat.detach());
    auto [pi, logp] = ActorImpl::Squash(mu, ls, eps.narrow(0, b, b));
    auto [p1, p2] = critic->forward(feat.detach(), pi);
    const Tensor actor_loss = (alpha * logp - torch::min(p1, p2)).mean();
    Tensor total = actor_loss;
    if (config.bc.weight > 0) {
      const Tensor mean_a = torch::tanh(mu);
      Tensor keep;
      {
        torch::NoGradGuard guard;
        auto [d1, d2] = critic->forward(feat.detach(), action);
        auto [m1, m2] = critic->forward(feat.detach(), mean_a.detach());
        keep = demo * (torch::min(d1, d2) > torch::min(m1, m2)).to(torch::kFloat);
      }
      const double kept = keep.sum().item<double>();
      if (kept > 0) {
        const Tensor bc = ((mean_a - action).pow(2).sum(1, true) * keep).sum() / kept;
        total = actor_loss + config.bc.weight * bc;
        out.bc = bc.item<double>();
      }
      out.bc_rows = kept / double(b);
    }
    actor_opt->zero_grad();
    total.backward();
    actor_opt->step();
    for (auto& p : critic->parameters()) p.set_requires_grad(true);

    const Tensor alpha_loss = -(log_alpha * (logp.detach() + config.target_entropy)).mean();
    alpha_opt->zero_grad();
    alpha_loss.backward();
    alpha_opt->step();
    Polyak(*critic, *target, config.tau);
    out.critic = critic_loss.item<double>();
    out.actor = actor_loss.item<double>();
    out.alpha_loss = alpha_loss.item<double>();
    out.entropy = -logp.detach().mean().item<double>();
    out.q_mean = q1.detach().mean().item<double>();
    return out;
  }

  SacConfig config;
  Preparer prepare;
  std::shared_ptr<EncoderBase> encoder;
  Actor actor{nullptr};
  Critic critic{nullptr}, target{nullptr};
  Tensor log_alpha;
  std::unique_ptr<torch::optim::Adam> critic_opt, actor_opt, alpha_opt;
};

// A batch of random observations (maps with walls and pedestrians for the rays encoder),
// actions, rewards, terminal flags and demonstrations.
ReplayBatch RandomBatch(const ObsSpec& spec, int size) {
  ReplayBatch batch;
  batch.Resize(size, spec);
  Rng rng(11);
  for (auto* maps : {&batch.local_maps, &batch.next_local_maps})
    for (auto& c : *maps) c = uint8_t(rng.Below(10) == 0 ? kEgoOccupied : kEgoFree);
  for (auto* maps : {&batch.ped_maps, &batch.next_ped_maps})
    for (auto& c : *maps) c = uint8_t(rng.Below(40) == 0);
  for (auto* v : {&batch.vector_obs, &batch.next_vector_obs})
    for (auto& x : *v) x = float(rng.Uniform(-1, 1));
  for (auto& a : batch.actions) a = float(rng.Uniform(-1, 1));
  for (auto& r : batch.rewards) r = float(rng.Uniform(-1, 1));
  for (int b = 0; b < size; ++b) {
    batch.terminated[size_t(b)] = rng.Below(5) == 0;
    batch.demos[size_t(b)] = rng.Below(2) == 0;
  }
  return batch;
}

// Every network parameter and log alpha of a learner (its checkpoint's payload), by name.
std::vector<std::pair<std::string, Tensor>> Params(const std::string& checkpoint,
                                                   const SacConfig& c, const ObsSpec& spec) {
  Reference r(c, spec, checkpoint);
  std::vector<std::pair<std::string, Tensor>> out;
  for (auto [key, m] :
       std::vector<std::pair<std::string, nn::Module*>>{{"actor", r.actor.ptr().get()},
                                                        {"critic", r.critic.ptr().get()},
                                                        {"target", r.target.ptr().get()}})
    for (const auto& p : m->named_parameters()) out.emplace_back(key + "." + p.key(), p.value());
  out.emplace_back("log_alpha", r.log_alpha);
  return out;
}

// With `replay_features` the learner's batch carries the rays encoder's features and no maps,
// as a replay built with SacLearner::replay_rays() hands it out; the reference reads the maps.
void ExpectSameAsReference(SacConfig c, const ObsSpec& spec, int batch_size, int threads,
                           bool replay_features = false) {
  c.torch_threads = threads;
  const ReplayBatch batch = RandomBatch(spec, batch_size);
  ReplayBatch learner_batch = batch;
  if (replay_features) {
    const RayFeatures rays(c.rays, spec.map_cells);
    learner_batch.Resize(batch_size, spec, false, rays.size());
    rays.Compute(batch.local_maps.data(), batch.ped_maps.data(), batch_size,
                 learner_batch.rays.data());
    rays.Compute(batch.next_local_maps.data(), batch.next_ped_maps.data(), batch_size,
                 learner_batch.next_rays.data());
  }
  SacLearner learner(c, spec);
  Reference reference(c, spec, learner.SaveToString());
  constexpr int kUpdates = 6;
  for (int i = 0; i < kUpdates; ++i) {
    const SacLosses got = learner.Update(learner_batch), want = reference.Update(batch, i);
    EXPECT_NEAR(got.critic, want.critic, 1e-5 * (1 + std::fabs(want.critic))) << "update " << i;
    EXPECT_NEAR(got.actor, want.actor, 1e-5 * (1 + std::fabs(want.actor))) << "update " << i;
    EXPECT_NEAR(got.alpha_loss, want.alpha_loss, 1e-5) << "update " << i;
    EXPECT_NEAR(got.entropy, want.entropy, 1e-5) << "update " << i;
    EXPECT_NEAR(got.q_mean, want.q_mean, 1e-5) << "update " << i;
    EXPECT_NEAR(got.bc, want.bc, 1e-5) << "update " << i;
    EXPECT_DOUBLE_EQ(got.bc_rows, want.bc_rows) << "update " << i;
  }
  const auto got = Params(learner.SaveToString(), c, spec);
  double worst = 0;
  int64_t compared = 0;
  for (const auto& [name, t] : got) {
    Tensor want;
    if (name == "log_alpha") {
      want = reference.log_alpha;
    } else {
      const std::string key = name.substr(name.find('.') + 1);
      nn::Module* m = reference.target.ptr().get();
      if (name.rfind("actor.", 0) == 0) m = reference.actor.ptr().get();
      if (name.rfind("critic.", 0) == 0) m = reference.critic.ptr().get();
      want = m->named_parameters()[key];
    }
    worst = std::max(worst, (t - want.detach()).abs().max().item<double>());
    compared += t.numel();
  }
  EXPECT_GT(compared, 1000);
  EXPECT_LT(worst, 1e-5) << threads << " threads, batch " << batch_size;
  // The updates moved the weights: the comparison is not between two untouched networks.
  const auto initial = Params(SacLearner(c, spec).SaveToString(), c, spec);
  double moved = 0;
  for (size_t i = 0; i < got.size(); ++i)
    moved = std::max(moved, (got[i].second - initial[i].second).abs().max().item<double>());
  EXPECT_GT(moved, 1e-3);
}

SacConfig Config(const std::string& encoder) {
  SacConfig c;
  c.encoder = encoder;
  c.hidden = {64, 64};
  c.rays.count = 16;
  c.actor_lr = c.critic_lr = c.alpha_lr = 3e-3;
  c.seed = 3;
  return c;
}

TEST(SacReferenceTest, ShardedUpdateEqualsThePlainUpdate) {
  const ObsSpec vector_spec{0, 26};
  for (int threads : {1, 2, 3}) ExpectSameAsReference(Config("vector"), vector_spec, 37, threads);
}

TEST(SacReferenceTest, ShardedUpdateEqualsThePlainUpdateWithRaysAndCloning) {
  const ObsSpec spec{40, 26};
  SacConfig c = Config("rays");
  c.bc.weight = 0.5;
  for (int threads : {1, 2}) ExpectSameAsReference(c, spec, 64, threads);
  ExpectSameAsReference(c, spec, 64, 2, /*replay_features=*/true);
}

}  // namespace
}  // namespace socnav
