#pragma once
// Validation during training: a checkpoint (or any local planner) on the validation episodes
// of a training config, through the evaluation engine. Torch-free.
#include <filesystem>
#include <nlohmann/json.hpp>
#include <string>

#include "learner/train_config.h"

namespace socnav {

// The validation of a learner checkpoint, or of any local planner spec: RunEval on the
// validation episodes, written into out_dir; returns its summary (summary.json's object;
// ["pooled"]["sr"] is the SR in percent).
nlohmann::json ValidateCheckpoint(const TrainConfig& config,
                                  const std::filesystem::path& checkpoint,
                                  const std::filesystem::path& out_dir);
nlohmann::json ValidateLocalPlanner(const TrainConfig& config, const std::string& local,
                                    const std::filesystem::path& out_dir);

}  // namespace socnav
