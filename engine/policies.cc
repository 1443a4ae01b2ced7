#include "engine/policies.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "core/rng.h"

namespace socnav {

TrivialPolicy ParseTrivialPolicy(const std::string& name) {
  if (name == "random") return TrivialPolicy::kRandom;
  if (name == "straight") return TrivialPolicy::kStraight;
  throw UsageError("policy '" + name + "' is not one of: random, straight");
}

void StraightAction(const float* obs, float* action) {
  // Bearing of the next waypoint, radians (the observation stores bearing / pi).
  const float bearing = obs[kObsWaypointOffset + 1] * float(M_PI);
  action[1] = std::clamp(2.0f * bearing, -1.0f, 1.0f);
  action[0] = std::max(0.0f, std::cos(bearing));  // slow down while turning, never reverse
}

void ActTrivial(TrivialPolicy policy, BatchEnv& env, uint64_t seed, int64_t /*step*/) {
  float* a = env.actions();
  for (int e = 0; e < env.num_envs(); ++e) {
    if (policy == TrivialPolicy::kRandom) {
      // Keyed by the episode and the step inside it, so an episode's actions do not depend on
      // the slot it runs in or on the batch size.
      const EpisodeRecord& rec = env.record(e);
      Rng rng(seed ^ rec.seed, rec.index, uint64_t(rec.steps), 0xac7);
      a[2 * e] = float(rng.Uniform(-1, 1));
      a[2 * e + 1] = float(rng.Uniform(-1, 1));
    } else {
      StraightAction(env.vector_obs() + size_t(e) * env.vector_size(), a + 2 * e);
    }
  }
}

}  // namespace socnav
