#pragma once
// `socnav checkpoint info` (issue 18): what a learner checkpoint or an exported policy holds.
#include <filesystem>
#include <nlohmann/json.hpp>

namespace socnav {

// kind (sac_learner | sac_policy), format, encoder, observation sizes, architecture and config
// digests, env steps, updates, world size (1 for a run before issue 18), the counters, the
// parameter counts per network, params_sha256 (SHA-256 of every network parameter the file
// holds: a learner's encoder, actor, critics, targets and log alpha; a policy's encoder and
// actor) and policy_sha256 (encoder and actor alone: equal for a checkpoint and its export).
// InputError for a file that is not one of them.
nlohmann::json CheckpointInfo(const std::filesystem::path& path);

}  // namespace socnav
