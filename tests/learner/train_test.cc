// A short training run: what it writes, and how the slots of collection are counted.
#include "learner/train.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <atomic>
#include <cstring>
#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/error.h"
#include "core/files.h"
#include "engine/hdf5.h"
#include "engine/local_policy.h"
#include "learner/replay.h"
#include "learner/sac.h"
#include "learner/sac_planner.h"
#include "learner/tb_writer.h"
#include "tests/learner/train_fixture.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

TEST_F(TrainTest, ShortRunWritesConfigMetricsAndCheckpoints) {
  const fs::path& dir = *dir_;
  EXPECT_EQ(first_->env_steps, 800);
  EXPECT_FALSE(first_->stopped);
  // The ratio: 0.05 updates per transition collected once the replay held the 200 warm-up
  // transitions (from the batch step that reached them: 604 transitions).
  EXPECT_EQ(first_->updates, int64_t(0.05 * 604));
  // The resolved config reads back as the same config.
  const TrainConfig back = LoadConfig<TrainConfig>(dir / "config.yaml");
  EXPECT_EQ(ConfigToYaml(back), ConfigToYaml(SmallConfig()));
  // Its head says what the run changes from the protocol.
  EXPECT_NE(ReadFile(dir / "config.yaml").find("#   learner.encoder: vector (protocol: rays)\n"),
            std::string::npos);
  // One metrics line per 200 env steps, with the documented keys.
  const auto lines = ReadMetrics(dir);
  ASSERT_EQ(lines.size(), 4u);
  for (const char* k :
       {"env_steps", "updates", "episodes", "sr", "co", "to", "psv", "mean_return", "critic_loss",
        "actor_loss", "alpha", "entropy", "env_steps_per_s", "updates_per_s", "replan_requests",
        "replan_applied", "replan_fallbacks", "replan_dropped"})
    EXPECT_TRUE(lines.back().contains(k)) << k;
  EXPECT_EQ(lines.back()["env_steps"].get<int64_t>(), 800);
  EXPECT_TRUE(lines.front()["warmup"].get<bool>());
  EXPECT_TRUE(lines.back()["critic_loss"].is_number());
  // Checkpoints: the last 2 kept, the latest at 800 steps, the best by validation SR.
  const fs::path latest = Latest(dir);
  EXPECT_EQ(latest.filename().string(), "ckpt-000000000800");
  EXPECT_TRUE(fs::exists(latest / "learner.ckpt"));
  const auto state = nlohmann::json::parse(ReadFile(latest / "state.json"));
  EXPECT_EQ(state["env_steps"].get<int64_t>(), 800);
  EXPECT_TRUE(fs::exists(dir / "checkpoints" / "ckpt-000000000400"));
  EXPECT_TRUE(fs::exists(dir / "checkpoints" / "best.ckpt"));
  EXPECT_TRUE(fs::exists(dir / "val" / "ckpt-000000000400" / "summary.json"));
  // validation.jsonl: the straight baseline once, then one line per validation.
  std::ifstream in(dir / "validation.jsonl");
  std::vector<nlohmann::json> val;
  for (std::string line; std::getline(in, line);) val.push_back(nlohmann::json::parse(line));
  ASSERT_EQ(val.size(), 3u);
  EXPECT_EQ(val[0]["baseline"], "straight");
  // The baseline line is its evaluation's SR; the best SR is the best validation line's.
  const auto baseline =
      nlohmann::json::parse(ReadFile(dir / "val" / "baseline-straight" / "summary.json"));
  EXPECT_EQ(val[0]["sr"].get<double>(), baseline["pooled"]["sr"].get<double>());
  EXPECT_NEAR(first_->best_val_sr,
              std::max(val[1]["pooled"]["sr"].get<double>(), val[2]["pooled"]["sr"].get<double>()),
              1e-3);
  EXPECT_EQ(val[1]["env_steps"].get<int64_t>(), 400);
  EXPECT_EQ(val[2]["env_steps"].get<int64_t>(), 800);
  EXPECT_GE(val[2]["wall_s"].get<double>(), val[1]["wall_s"].get<double>());
  EXPECT_TRUE(val[2]["pooled"].contains("sr"));
}

// train.mean_action_fraction and train.straight_fraction: of 4 slots, 2 act with the mean and
// 1 follows `straight`; their episodes are counted apart in metrics.jsonl.
TEST(TrainSlotsTest, MeanAndStraightSlotsAreCountedApart) {
  const fs::path dir = socnav::testing::TempDir("train_slots");
  TrainConfig cfg = SmallConfig();
  cfg.train.collect.mean_action_fraction = 0.5;
  cfg.train.collect.straight_fraction = 0.25;
  TrainOptions options;
  options.out_dir = dir;
  options.budget_steps = 800;
  options.progress = false;
  RunTraining(cfg, options);
  int64_t all = 0, mean = 0, straight = 0;
  for (const auto& line : ReadMetrics(dir)) {
    ASSERT_TRUE(line.contains("mean_action_episodes"));
    ASSERT_TRUE(line.contains("straight_sr"));
    all += line["interval_episodes"].get<int64_t>();
    mean += line["mean_action_episodes"].get<int64_t>();
    straight += line["straight_episodes"].get<int64_t>();
  }
  EXPECT_GT(mean, 0);
  EXPECT_GT(straight, 0);
  EXPECT_LT(mean + straight, all);
  fs::remove_all(dir);
  // A robot that never moves (max speed 0) stalls in every mean-action episode after 20 steps:
  // 2 mean slots, 60-step episodes, 150 steps each after the 200 warm-up steps.
  cfg.train.collect.teacher.stall_steps = 20;
  cfg.robot.max_speed_mps = 0.0;
  RunTraining(cfg, options);
  const auto lines = ReadMetrics(dir);
  const int64_t taken = lines.back()["takeovers"].get<int64_t>();
  EXPECT_GE(taken, 2 * 2);
  EXPECT_LE(taken, 2 * 3);
  EXPECT_FALSE(lines.back().contains("yields"));
  fs::remove_all(dir);
  // The yielding teacher with every pedestrian counted near: every stall yields, none goes to
  // `straight`; the still robot cannot back off, so each yield ends at its 20-step limit and the
  // slot stalls again 20 steps later.
  cfg.train.collect.teacher.mode = "yield";
  cfg.train.collect.teacher.yield_radius_m = 100.0;
  cfg.train.collect.teacher.yield_max_steps = 20;
  cfg.crowd.peds_min = 1;
  RunTraining(cfg, options);
  const auto yl = ReadMetrics(dir);
  EXPECT_EQ(yl.back()["takeovers"].get<int64_t>(), 0);
  EXPECT_GE(yl.back()["yields"].get<int64_t>(), 2 * 2 * 2);
  fs::remove_all(dir);
  // train.takeover_penalty lands on the transitions where the teacher takes over, in the replay
  // (read back from the checkpoint), and nowhere else: no reward of the env is below -20.
  cfg.train.collect.teacher.mode = "straight";
  cfg.checkpoint.replay = true;
  // The steps the teacher drove are the replay's demonstrations (flag bit 4); the penalised
  // step is the policy's own. With learner.bc.demos=teachers the straight slot's steps are too.
  int64_t takeover_demos = 0;
  for (double penalty : {0.0, -100.0}) {
    cfg.train.collect.takeover_penalty = penalty;
    cfg.learner.bc.weight = penalty != 0 ? 1.0 : 0.0;
    RunTraining(cfg, options);
    const auto metrics = ReadMetrics(dir);
    const int64_t takeovers = metrics.back()["takeovers"].get<int64_t>();
    EXPECT_EQ(metrics.back().contains("bc_rows"), penalty != 0);
    const h5::File replay = h5::File::Open(Latest(dir) / "replay.h5");
    const std::vector<float> rewards = replay.Read<float>("rewards");
    const std::vector<uint8_t> flags = replay.Read<uint8_t>("flags");
    ASSERT_EQ(rewards.size(), flags.size());
    int64_t penalised = 0, demos = 0;
    for (size_t i = 0; i < rewards.size(); ++i) {
      penalised += rewards[i] < -50.0f;
      demos += (flags[i] & 4) != 0;
      if (rewards[i] < -50.0f) {
        EXPECT_EQ(flags[i] & 4, 0);
      }
    }
    EXPECT_EQ(penalised, penalty != 0 ? takeovers : 0) << "penalty " << penalty;
    EXPECT_GT(takeovers, 0);
    EXPECT_GE(demos, takeovers);
    takeover_demos = demos;
    fs::remove_all(dir);
  }
  cfg.train.collect.demos = "teachers";
  RunTraining(cfg, options);
  {
    const std::vector<uint8_t> flags =
        h5::File::Open(Latest(dir) / "replay.h5").Read<uint8_t>("flags");
    const auto demos = std::count_if(flags.begin(), flags.end(), [](uint8_t f) { return f & 4; });
    // One straight slot, 150 steps after the warm-up.
    EXPECT_GE(demos, takeover_demos + 140);
    fs::remove_all(dir);
  }
  cfg.train.collect.demos = "takeovers";
  cfg.checkpoint.replay = false;
  cfg.train.collect.takeover_penalty = 0;
  // Cloning with no teacher to clone is refused.
  cfg.train.collect.teacher.stall_steps = 0;
  EXPECT_THROW(ResolveTrainConfig(cfg, ""), ConfigError);
  cfg.train.collect.teacher.stall_steps = 20;
  cfg.learner.bc.weight = 0;
  cfg.train.collect.teacher.mode = "push";
  EXPECT_THROW(ResolveTrainConfig(cfg, ""), ConfigError);
  cfg.train.collect.teacher.mode = "straight";
  cfg.robot.max_speed_mps = 0.5;
  cfg.train.collect.teacher.stall_steps = 0;
  cfg.train.collect.straight_fraction = 0.75;
  EXPECT_THROW(ResolveTrainConfig(cfg, ""), ConfigError);
}

}  // namespace
}  // namespace socnav
