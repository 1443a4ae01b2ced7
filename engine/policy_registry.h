#pragma once
// Local planners registered by higher layers: the engine must not depend on learner/, so the
// learner registers "sac" here (learner/sac_planner.h: RegisterSacLocalPolicy) and MakeLocalPolicy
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

// The sensor.* settings (YAML) that the planner "<prefix>:<arg>" was trained with (a `sac:`
// checkpoint records them), so that an evaluation can apply them; "" for none.
using LocalPolicySensorReader = std::function<std::string(const std::string& arg)>;
void RegisterLocalPolicySensor(const std::string& prefix, LocalPolicySensorReader reader);

// The settings of a planner name (through yield:/aside:), "" when it records none.
std::string LocalPolicySensor(const std::string& spec);

}  // namespace socnav
