#pragma once
// A local planner that acts on a whole batch: reads the BatchEnv's observations (and, for
// classical planners, what the robot's sensor saw) and writes env.actions().
//
// Names (MakeLocalPolicy): "random", "straight" (engine/policies.h), "dwa" (engine/dwa.h),
// "sac:<checkpoint>" (learner/), and "yield:<any of these>" (engine/takeover.h: that planner
// with a yielding recovery). Evaluation and rollouts use only this interface.
#include <cstdint>
#include <memory>
#include <string>

#include "envs/batch_env.h"

namespace socnav {

class LocalPolicy {
 public:
  virtual ~LocalPolicy() = default;
  // Writes env.actions() for every env that is not done. `step` counts batch steps.
  virtual void Act(BatchEnv& env, int64_t step) = 0;
  virtual std::string name() const = 0;
};

struct DwaConfig;

// The one factory for the names above, given the run's config sections: "dwa" reads `dwa`
// wherever it appears ("yield:dwa" too). UsageError for an unknown name.
std::unique_ptr<LocalPolicy> MakeLocalPolicy(const std::string& spec, const WorldConfig& config,
                                             const DwaConfig& dwa, uint64_t seed);

}  // namespace socnav
