#pragma once
// Shared by the training tests (tests/learner/train*_test.cc, sac_planner_test.cc,
// tensorboard_test.cc): a tiny, fast training config and one short run per test process.
#include <gtest/gtest.h>

#include <fstream>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include "core/config.h"
#include "core/files.h"
#include "learner/train.h"
#include "tests/test_util.h"

namespace socnav {
namespace fs = std::filesystem;

// A tiny, fast run: the vector encoder, small networks, short episodes, 4 envs.
inline TrainConfig SmallConfig() {
  const std::vector<std::string> overrides = {"learner.encoder=vector",
                                              "learner.hidden=[32,32]",
                                              "learner.batch_size=32",
                                              "replay.capacity=4000",
                                              "train.num_envs=4",
                                              "train.warmup_steps=200",
                                              "train.updates_per_step=0.05",
                                              "train.log_interval=200",
                                              "train.policy_sync_updates=5",
                                              "checkpoint.interval_steps=400",
                                              "checkpoint.keep_last=2",
                                              "validation.interval_steps=400",
                                              "validation.episodes=1",
                                              "validation.num_envs=4",
                                              "episode.max_steps=60",
                                              "env.threads=1"};
  return ResolveTrainConfig(LoadConfig<TrainConfig>("", overrides), "");
}

inline std::vector<nlohmann::json> ReadMetrics(const fs::path& dir) {
  std::vector<nlohmann::json> lines;
  std::ifstream in(dir / "metrics.jsonl");
  for (std::string line; std::getline(in, line);) lines.push_back(nlohmann::json::parse(line));
  return lines;
}

inline fs::path Latest(const fs::path& dir) {
  std::string name = ReadFile(dir / "checkpoints" / "latest");
  return dir / "checkpoints" / name.substr(0, name.find('\n'));
}

class TrainTest : public ::testing::Test {
 protected:
  // One short run shared by the tests (each run costs seconds).
  static void SetUpTestSuite() {
    dir_ = new fs::path(socnav::testing::TempDir("train_run"));
    TrainOptions options;
    options.out_dir = *dir_;
    options.budget_steps = 800;
    options.progress = false;
    first_ = new TrainResult(RunTraining(SmallConfig(), options));
  }
  static void TearDownTestSuite() {
    fs::remove_all(*dir_);
    delete dir_;
    delete first_;
  }
  static inline fs::path* dir_ = nullptr;
  static inline TrainResult* first_ = nullptr;
};

}  // namespace socnav
