#pragma once
// The one tally of episode outcomes (protocol.md, "Metrics"): evaluation summaries
// (engine/eval.cc) and training logs (learner/train_metrics.h) both count with it. Integers
// only, so a pooled figure never depends on the order episodes were added in.
#include <cstdint>

namespace socnav {

struct OutcomeCounts {
  int64_t episodes = 0, success = 0, collision = 0, timeout = 0;
  int64_t steps = 0, psv_steps = 0, success_steps = 0;
  void AddOutcome(bool succeeded, bool collided, bool timed_out, int episode_steps,
                  int episode_psv_steps) {
    ++episodes;
    success += succeeded;
    collision += collided;
    timeout += timed_out;
    steps += episode_steps;
    psv_steps += episode_psv_steps;
    if (succeeded) success_steps += episode_steps;
  }
  // k as a percentage of the episodes (0 with none); PSV: of the steps.
  double Pct(int64_t k) const { return episodes ? 100.0 * double(k) / double(episodes) : 0.0; }
  double PsvPct() const { return steps ? 100.0 * double(psv_steps) / double(steps) : 0.0; }
};

}  // namespace socnav
