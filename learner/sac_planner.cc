// `sac:<checkpoint>` and `sac-sample:<checkpoint>` as local planners (RegisterSacLocalPolicy).
#include "learner/sac_planner.h"

#include <memory>

#include "core/error.h"
#include "engine/policy_registry.h"
#include "learner/sac.h"
#include "learner/train_config.h"

namespace socnav {
namespace {

// `sac:<checkpoint>` for MakeLocalPolicy: deterministic actions (tanh of the mean), as the
// protocol evaluates. `sac-sample:<checkpoint>` samples the policy instead, with noise keyed by
// the evaluation seed (reproducible for one configuration; which env draws which noise depends
// on the batch): a diagnostic of what the mean action loses, e.g. where it stalls.
class SacLocalPolicy : public LocalPolicy {
 public:
  SacLocalPolicy(const std::string& path, bool sample, uint64_t seed)
      : name_((sample ? "sac-sample:" : "sac:") + path),
        policy_(SacPolicy::FromCheckpoint(path)),
        sample_(sample) {
    if (sample_) policy_->set_noise(seed, 0);
  }
  void Act(BatchEnv& env, int64_t /*step*/) override {
    if (!checked_) {
      const std::string diff = ObservationMismatch(policy_->spec(), ObsSpecOf(env));
      if (!diff.empty())
        throw ConfigError(name_ + ": the checkpoint was trained on another observation (" + diff +
                          "); the env needs the sensor.* settings it was trained with (socnav eval "
                          "applies them)");
      checked_ = true;
    }
    policy_->Act(CurrentObs(env), env.num_envs(), /*deterministic=*/!sample_, env.actions());
  }
  std::string name() const override { return name_; }

 private:
  std::string name_;
  std::unique_ptr<SacPolicy> policy_;
  bool sample_ = false;
  bool checked_ = false;
};

}  // namespace

void RegisterSacLocalPolicy() {
  for (const bool sample : {false, true}) {
    const std::string prefix = sample ? "sac-sample" : "sac";
    RegisterLocalPolicyFactory(
        prefix,
        [prefix, sample](const std::string& arg, const WorldConfig& /*config*/,
                         const DwaConfig& /*dwa*/, uint64_t seed) -> std::unique_ptr<LocalPolicy> {
          if (arg.empty())
            throw UsageError("local planner '" + prefix + ":': expected " + prefix +
                             ":<checkpoint>");
          return std::make_unique<SacLocalPolicy>(arg, sample, seed);
        });
    RegisterLocalPolicySensor(prefix, [](const std::string& arg) {
      return arg.empty() ? std::string() : CheckpointSensorYaml(arg);
    });
  }
}

}  // namespace socnav
