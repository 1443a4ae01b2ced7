// The factory for every local planner name (engine/local_policy.h), and the registry that
// lets a library outside the engine (the learner's sac:) add its own.
#include "engine/policy_registry.h"

#include <map>
#include <mutex>

#include "engine/dwa.h"
#include "engine/local_policy.h"
#include "engine/policies.h"
#include "engine/takeover.h"

namespace socnav {
namespace {

std::mutex& RegistryMutex() {
  static std::mutex mu;
  return mu;
}
std::map<std::string, LocalPolicyFactory>& Registry() {
  static std::map<std::string, LocalPolicyFactory> factories;
  return factories;
}
std::map<std::string, LocalPolicySensorReader>& SensorReaders() {
  static std::map<std::string, LocalPolicySensorReader> readers;
  return readers;
}

class TrivialLocalPolicy : public LocalPolicy {
 public:
  TrivialLocalPolicy(TrivialPolicy p, std::string name, uint64_t seed)
      : p_(p), name_(std::move(name)), seed_(seed) {}
  void Act(BatchEnv& env, int64_t step) override { ActTrivial(p_, env, seed_, step); }
  std::string name() const override { return name_; }

 private:
  TrivialPolicy p_;
  std::string name_;
  uint64_t seed_;
};

}  // namespace

void RegisterLocalPolicyFactory(const std::string& prefix, LocalPolicyFactory factory) {
  std::lock_guard<std::mutex> lock(RegistryMutex());
  Registry()[prefix] = std::move(factory);
}

void RegisterLocalPolicySensor(const std::string& prefix, LocalPolicySensorReader reader) {
  std::lock_guard<std::mutex> lock(RegistryMutex());
  SensorReaders()[prefix] = std::move(reader);
}

std::string LocalPolicySensor(const std::string& spec) {
  if (spec.rfind("aside:", 0) == 0 || spec.rfind("yield:", 0) == 0)
    return LocalPolicySensor(spec.substr(6));
  const size_t colon = spec.find(':');
  if (colon == std::string::npos) return "";
  LocalPolicySensorReader reader;
  {
    std::lock_guard<std::mutex> lock(RegistryMutex());
    auto it = SensorReaders().find(spec.substr(0, colon));
    if (it != SensorReaders().end()) reader = it->second;
  }
  return reader ? reader(spec.substr(colon + 1)) : "";
}

std::unique_ptr<LocalPolicy> MakeLocalPolicy(const std::string& spec, const WorldConfig& config,
                                             const DwaConfig& dwa, uint64_t seed) {
  if (spec == "random" || spec == "straight")
    return std::make_unique<TrivialLocalPolicy>(ParseTrivialPolicy(spec), spec, seed);
  if (spec == "dwa") return MakeDwaPolicy(dwa, config);
  const bool aside = spec.rfind("aside:", 0) == 0;
  if (aside || spec.rfind("yield:", 0) == 0) {
    TakeoverConfig tc;
    tc.stall_steps = 50;
    tc.mode = aside ? "aside" : "yield";
    tc.straight_fallback = false;
    return MakeYieldRecovery(MakeLocalPolicy(spec.substr(6), config, dwa, seed), tc);
  }
  const size_t colon = spec.find(':');
  if (colon != std::string::npos) {
    const std::string prefix = spec.substr(0, colon);
    LocalPolicyFactory factory;
    {
      std::lock_guard<std::mutex> lock(RegistryMutex());
      auto it = Registry().find(prefix);
      if (it != Registry().end()) factory = it->second;
    }
    if (factory) return factory(spec.substr(colon + 1), config, dwa, seed);
    if (prefix == "sac" || prefix == "sac-sample")
      throw UsageError("local planner '" + spec + "': " + prefix +
                       ":<checkpoint> needs the "
                       "learner, which this program did not register");
  }
  throw UsageError("local planner '" + spec +
                   "' is not one of: random, straight, dwa, sac:<checkpoint>, "
                   "sac-sample:<checkpoint>, yield:<one of these>, aside:<one of these>");
}

}  // namespace socnav
