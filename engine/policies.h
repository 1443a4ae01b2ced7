#pragma once
// Trivial local policies: sanity floors for evaluation, rollouts, benchmarks and tests.
//   random   uniform actions in [-1, 1]^2 from a stream keyed by (seed, env, step)
//   straight steer toward the next waypoint seen in the observation, drive when facing it
#include <cstdint>
#include <string>

#include "envs/batch_env.h"

namespace socnav {

enum class TrivialPolicy { kRandom, kStraight };

// "random" or "straight"; UsageError otherwise.
TrivialPolicy ParseTrivialPolicy(const std::string& name);

// Writes actions for every env of `env` into env.actions().
void ActTrivial(TrivialPolicy policy, BatchEnv& env, uint64_t seed, int64_t step);

// The straight policy for one vector observation (it reads the protocol's first kVectorObsSize
// floats): {linear, angular}.
void StraightAction(const float* vector_obs, float* action);

}  // namespace socnav
