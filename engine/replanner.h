#pragma once
// Global replanning for a BatchEnv (protocol.md, "Global planners"): checks each env's trigger
// after a step, sends replan requests to a thread pool, and applies finished plans as new
// waypoints. The env step never waits for a plan.
//
//   Replanner replanner(config.global, env);
//   env.Reset();  replanner.Update(env);
//   for (;;) { policy->Act(env, t); env.Step(); replanner.Update(env); }
//
// Planners: "none" (keep the episode's first waypoints: the paper's RRL), "astar" (static
// inflated map, visible pedestrians as static discs), "ppp" (the proactive Gaussian costmap).
// Modes: "train" applies a plan as soon as it is ready; "eval" applies it exactly
// `latency_steps` steps after the request, so results do not depend on timing.
//
// How it works: `threads` std::thread workers (started in the constructor, joined in the
// destructor; none for "none") each own a GlobalPlanner. After a step, Update checks every env
// that has no request outstanding (at most one per env): when a visible pedestrian is within
// trigger_distance_m of one of the next trigger_waypoints waypoints, it snapshots what the plan
// needs (the visible pedestrians' x, y, vx, vy, the robot pose, the goal, the env's map, the
// remaining steps episode.max_steps - episode_steps) into the env's request slot and queues it.
// A result whose episode has ended (a new episode serial, or the env is done) is dropped (stale).
// After a fallback (no path, too long) the env makes no request for fallback_backoff_steps steps:
// the trigger usually still holds and the same failing search (a pedestrian in a doorway makes A*
// exhaust the whole component) would otherwise repeat every step.
// Train mode: a full queue refuses the request (counted); Update never waits. Eval mode: Update
// waits for the result when it is due and not yet ready, waits for queue space instead of
// refusing, and waits out a stale request before the env's next one, so what is applied and
// when depends only on the envs' states, never on the thread count or the machine's speed.
// The env (its maps) must outlive the Replanner.
#include <cstdint>
#include <memory>
#include <string>

#include "core/config.h"
#include "envs/batch_env.h"
#include "envs/global_planner.h"

namespace socnav {

// What a replan of env e needs, as the replanner snapshots it: the env's map, the robot's pose,
// the goal, the steps left in the episode and the pedestrians its sensor sees now (their x, y,
// vx, vy). The belief's costs (global.map_knowledge observed) are left out, being a whole grid:
// MapBelief::FillCost them into a buffer for req->base_cost when the plan is to be made.
void SnapshotRequest(const BatchEnv& env, int e, GlobalPlanRequest* req);

// Over the replanner's life. Always requests == applied + fallbacks + stale + awaiting; after
// Drain() also completed == requests. Every trigger is either a request or refused.
struct ReplanCounters {
  int64_t requests = 0;   // triggers that produced a request
  int64_t completed = 0;  // plans computed
  int64_t applied = 0;    // plans that became the env's waypoints
  int64_t dropped = 0;    // stale + refused
  int64_t fallbacks = 0;  // no path, or too long for the remaining steps: old waypoints kept
  double latency_p50_ms = 0, latency_p95_ms = 0, latency_p99_ms = 0;  // request to result
  int64_t stale = 0;    // results dropped: the episode ended or a newer request exists
  int64_t refused = 0;  // triggers refused because the queue was full (train mode)
  int64_t fallback_no_path = 0, fallback_too_long = 0, fallback_start_blocked = 0;
  int64_t in_flight = 0;     // requests queued or being planned now
  int64_t awaiting = 0;      // requests not yet taken by Update (in flight or ready)
  double plan_p50_ms = 0;    // planner compute time alone (no queueing)
  double plan_total_ms = 0;  // summed planner compute time (the CPU replanning took)
};

class Replanner {
 public:
  Replanner(const GlobalPlannerConfig& config, const BatchEnv& env);
  ~Replanner();
  // Call after every env.Step() and after resetting envs.
  void Update(BatchEnv& env);
  // Blocks until every queued request is computed (its result is taken by a later Update).
  // For eval at episode ends and for tests. No-op for "none".
  void Drain();
  ReplanCounters counters() const;
  // True while env has a request whose result Update has not taken yet.
  bool Outstanding(int env) const;
  const GlobalPlannerConfig& config() const { return config_; }

 private:
  GlobalPlannerConfig config_;
  struct Impl;
  std::unique_ptr<Impl> impl_;
};

}  // namespace socnav
