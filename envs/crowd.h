#pragma once
// Pedestrian behaviour on top of the ORCA state (protocol.md, "Pedestrians"): each pedestrian
// walks to a random reachable goal along a sparse A* path, gets a new goal on arrival (within
// goal_radius_m) or after stuck_steps steps without progress: it has not got
// stuck_steps * stuck_fraction * pref_speed * dt (0.1 m) away from where it was stuck_steps steps
// ago. A window, not a per-step speed test: ORCA agents held by the robot or each other jitter
// by a few millimetres a step, and one larger twitch must not restart the count. Slot 0 of every
// env is the robot (an externally driven ORCA agent when cooperative, inactive when
// uncooperative); pedestrians occupy slots 1..n.
//
// Pedestrians plan on their own map, inflated by path_inflation_m (their ORCA radius plus a
// margin): ORCA keeps an agent `radius` away from wall segments, so a path through a gap
// narrower than its diameter would only get it stuck.
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <vector>

#include "core/config.h"
#include "core/rng.h"
#include "envs/astar.h"
#include "envs/episode.h"
#include "envs/orca.h"

namespace socnav {

struct CrowdConfig {
  int peds_min = 1;  // training: uniform per episode in [peds_min, peds_max]
  int peds_max = 5;
  std::string mode = "coop";  // coop | uncoop | mixed (50 % per episode)
  // Who moves the pedestrians (not in the protocol, which has ORCA): orca; sfm, the social force
  // model of envs/sfm.h (the `sfm:` section); mix, each pedestrian drawing one at spawn (half
  // each).
  std::string model = "orca";
  double goal_radius_m = 0.3;       // a path waypoint counts as reached within this distance
  int stuck_steps = 20;             // steps without progress before a new goal
  double stuck_fraction = 0.1;      // "no progress": under this * pref_speed on average over them
  double waypoint_spacing_m = 1.0;  // sparse A* path
  double spawn_robot_clearance_m = 1.0;  // from the robot's start (2 * ORCA radius, as the code)
  double spawn_separation_m = 1.0;       // between pedestrians at spawn (tried, then relaxed)
  double robot_radius_m = 0.5;           // the robot as an ORCA agent (cooperative mode)
  double path_inflation_m = 0.55;        // pedestrians' planning map: ORCA radius + 0.05 m
  // People who stop (not in the protocol; 0: off): this share of the pedestrians, drawn at
  // spawn, stands still for a time drawn uniformly in [wait_min_s, wait_max_s] each time it
  // reaches its goal, before walking to the next. Under SFM a standing pedestrian still feels
  // the walls' and others' forces, so one near a wall drifts off it as it stands.
  double wait_share = 0.0;
  double wait_min_s = 2.0;
  double wait_max_s = 8.0;
  // Giving way (not in the protocol; 0: off): a pedestrian that has made no progress for
  // step_aside_after_s (the stuck window's measure) steps aside, as people do in a stand-off:
  // for step_aside_for_s its preferred velocity turns 90 degrees to its right, at half its
  // preferred speed, then it walks on toward its waypoint. Before stuck_steps runs out, so it
  // tries this before it gives up on its goal. Both models honour it.
  double step_aside_after_s = 0.0;
  double step_aside_for_s = 1.0;
  // Groups (envs/groups.h; not in the protocol; 0: off): at spawn the pedestrians are dealt
  // into groups of 1 + Poisson(group_lambda) (pedsim_simulator's lambda is 1.1), at most
  // group_max, members placed near their leader. Members share the leader's path and goal.
  // Under `mix` a group draws one model for all its members.
  double group_lambda = 0.0;
  int group_max = 4;
  // Talking groups: this share of the groups (of two or more) stands in a ring at each goal for
  // a time drawn in [wait_min_s, wait_max_s], then walks on. wait_share is for those alone.
  double talk_share = 0.0;
  template <class V>
  void Visit(V& v) {
    v.Field("peds_min", peds_min, Range{0, 62});
    v.Field("peds_max", peds_max, Range{0, 62});
    v.Field("mode", mode, OneOf{{"coop", "uncoop", "mixed"}});
    v.Field("model", model, OneOf{{"orca", "sfm", "mix"}});
    v.Field("goal_radius_m", goal_radius_m, Range{0.0, 10.0});
    v.Field("stuck_steps", stuck_steps, Range{1, 1e6});
    v.Field("stuck_fraction", stuck_fraction, Range{0.0, 1.0});
    v.Field("waypoint_spacing_m", waypoint_spacing_m, Range{0.1, 100.0});
    v.Field("spawn_robot_clearance_m", spawn_robot_clearance_m, Range{0.0, 100.0});
    v.Field("spawn_separation_m", spawn_separation_m, Range{0.0, 100.0});
    v.Field("robot_radius_m", robot_radius_m, Range{0.0, 10.0});
    v.Field("path_inflation_m", path_inflation_m, Range{0.0, 10.0});
    v.Field("wait_share", wait_share, Range{0.0, 1.0});
    v.Field("wait_min_s", wait_min_s, Range{0.0, 600.0});
    v.Field("wait_max_s", wait_max_s, Range{0.0, 600.0});
    v.Field("step_aside_after_s", step_aside_after_s, Range{0.0, 600.0});
    v.Field("step_aside_for_s", step_aside_for_s, Range{0.0, 600.0});
    v.Field("group_lambda", group_lambda, Range{0.0, 20.0});
    v.Field("group_max", group_max, Range{1, 16});
    v.Field("talk_share", talk_share, Range{0.0, 1.0});
  }
  // crowd.step_aside_after_s in steps of dt (0: off).
  int StepAsideAfterSteps(double dt) const {
    return step_aside_after_s > 0 ? std::max(1, int(std::lround(step_aside_after_s / dt))) : 0;
  }
};

// Per-pedestrian path state, flat arrays indexed like CrowdState (env * capacity + i).
struct PedPaths {
  static constexpr int kMaxWaypoints =
      96;  // a sparse path longer than this is cut (re-planned on arrival)
  PedPaths(int num_envs, int capacity);
  int capacity;
  std::vector<float> wp_x, wp_y;  // [slot * kMaxWaypoints + k]
  std::vector<int16_t> wp_count, wp_next;
  std::vector<int16_t> stuck;  // steps since the anchor was set (no 0.1 m of progress since)
  std::vector<float> anchor_x, anchor_y;  // where the current no-progress window began
  // Resets (new goal) over the episode, for logs.
  std::vector<int32_t> goals_assigned;
  // crowd.wait_share: 1 for a pedestrian that stops at its goals, and the steps it has still to
  // stand there (0: walking).
  std::vector<uint8_t> waiter;
  std::vector<int32_t> wait_steps;
  // crowd.step_aside_after_s: steps it has still to walk aside (0: on its path), and how
  // often it has stepped aside this episode.
  std::vector<int16_t> aside_steps;
  std::vector<int32_t> asides;
  // crowd.group_lambda: the leader's index within the env (its own for the leader), -1 alone
  // (envs/groups.h). A leader's path, waiting and stepping aside are the whole group's.
  std::vector<int8_t> group;
};

// Places `num_peds` pedestrians on free cells of `ped_map` that lie in the robot's component of
// `robot_map`, at least spawn_robot_clearance_m from the robot start, gives each a goal, and
// sets up slot 0 as the robot (cooperative: active and externally driven; else inactive).
void SpawnCrowd(const PlanningMap& robot_map, const PlanningMap& ped_map, const CrowdConfig& crowd,
                const OrcaConfig& orca, int env, int num_peds, bool cooperative, double robot_x,
                double robot_y, Rng& rng, AStarPlanner& planner, CrowdState& state,
                PedPaths& paths);

// Preferred velocities toward each pedestrian's next path waypoint (turned to its right while it
// steps aside). Members of a group follow their leader's path: in formation where ORCA moves
// them, straight for the shared waypoint where the social force model does (`use_sfm`: the
// env's row, slot i uses SFM where use_sfm[i] != 0; nullptr: nobody), and in a ring while the
// group stands talking.
void SetPreferredVelocities(const OrcaConfig& orca, int env, CrowdState& state,
                            const PedPaths& paths, const uint8_t* use_sfm = nullptr);

// After ORCA moved the pedestrians: advances path waypoints, counts steps without progress,
// assigns new goals on arrival or when stuck (for a group: its leader, by the group's centre).
// `ped_map` is the pedestrians' planning map (see above).
void UpdatePedestrians(const PlanningMap& ped_map, const CrowdConfig& crowd, const OrcaConfig& orca,
                       int env, Rng& rng, AStarPlanner& planner, CrowdState& state,
                       PedPaths& paths);

}  // namespace socnav
