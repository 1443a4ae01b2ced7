#pragma once
// Local planners registered by higher layers: the engine must not depend on learner/, so the
// learner registers "sac" here (learner/train.h: RegisterSacLocalPolicy) and MakeLocalPolicy
// resolves "sac:<checkpoint>" through it.
#include <functional>
#include <memory>
#include <string>

#include "engine/local_policy.h"

namespace socnav {

// Builds the policy for "<prefix>:<arg>" from arg.
using LocalPolicyFactory = std::function<std::unique_ptr<LocalPolicy>(
    const std::string& arg, const WorldConfig& config, const DwaConfig& dwa, uint64_t seed)>;

// Registers (or replaces) the factory of a prefix; thread-safe.
void RegisterLocalPolicyFactory(const std::string& prefix, LocalPolicyFactory factory);

}  // namespace socnav
