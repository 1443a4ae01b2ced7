#include "envs/crowd.h"

#include <algorithm>
#include <cmath>

#include "envs/groups.h"

namespace socnav {
namespace {

// A new random goal in the pedestrian's component and a sparse A* path to it.
void AssignGoal(const PlanningMap& map, const CrowdConfig& crowd, int slot, Rng& rng,
                AStarPlanner& planner, const CrowdState& state, PedPaths& paths) {
  paths.wp_count[slot] = 0;
  paths.wp_next[slot] = 0;
  paths.stuck[slot] = 0;
  paths.anchor_x[slot] = state.px[slot];
  paths.anchor_y[slot] = state.py[slot];
  ++paths.goals_assigned[slot];
  int cx, cy;
  if (!map.grid.WorldToCell(state.px[slot], state.py[slot], &cx, &cy)) return;
  const int32_t here = map.grid.Index(cx, cy);
  int comp = map.components.labels[here];
  if (comp < 0) comp = map.components.largest();  // pushed into the inflated band: any goal
  if (comp < 0) return;
  const int32_t begin = map.component_offsets[comp];
  const int32_t n = map.component_offsets[comp + 1] - begin;
  static thread_local GridPath path;
  const auto cell_point = [&](int32_t c) {
    return Waypoint{map.grid.CellCenterX(c % map.grid.width()),
                    map.grid.CellCenterY(c / map.grid.width())};
  };
  for (int attempt = 0; attempt < 8; ++attempt) {
    const int32_t goal = map.component_cells[begin + int32_t(rng.Below(uint64_t(n)))];
    if (goal == here) continue;
    const Waypoint g = cell_point(goal);
    if (!map.inflated_free[here]) {
      // Pushed off the planning map (into the inflated band): walk straight to the goal.
      paths.wp_x[slot * PedPaths::kMaxWaypoints] = float(g.x);
      paths.wp_y[slot * PedPaths::kMaxWaypoints] = float(g.y);
      paths.wp_count[slot] = 1;
      return;
    }
    planner.Plan(map.cost, here, goal, &path);
    if (!path.found) continue;
    const std::vector<Waypoint> wps = PathWaypoints(map.grid, path, crowd.waypoint_spacing_m, g);
    const int count = std::min<int>(int(wps.size()), PedPaths::kMaxWaypoints);
    for (int k = 0; k < count; ++k) {
      paths.wp_x[slot * PedPaths::kMaxWaypoints + k] = float(wps[k].x);
      paths.wp_y[slot * PedPaths::kMaxWaypoints + k] = float(wps[k].y);
    }
    paths.wp_count[slot] = int16_t(count);
    return;
  }
}

// True when any pedestrian of the env's row is in a group (a leader's own entry is set).
bool AnyGroup(const int8_t* group, int capacity) {
  for (int i = 1; i < capacity; ++i)
    if (group[i] >= 0) return true;
  return false;
}

// The preferred velocity of a group member (the leader too) from its leader's path and state.
Vec2 GroupPreferredVelocity(const OrcaConfig& orca, int env, const CrowdState& state,
                            const PedPaths& paths, const int8_t* group, const GroupCentres& centres,
                            int i, bool sfm) {
  const int s = state.Slot(env, i), l = group[i], ls = state.Slot(env, l);
  const Vec2 p{state.px[s], state.py[s]}, c{centres.x[l], centres.y[l]};
  const int size = centres.size[l];
  const double spacing = FormationSpacing(state.radius[s]), pref = orca.pref_speed;
  if (paths.wait_steps[ls] > 0) {  // standing talking
    const int rank = FormationRank(state, env, group, i, c, {1, 0});
    return TalkVelocity(p, c, rank, size, spacing, pref);
  }
  if (paths.wp_next[ls] >= paths.wp_count[ls]) return {};
  const int k = ls * PedPaths::kMaxWaypoints + paths.wp_next[ls];
  // The heading: from the group's centre to its waypoint (from the member itself under SFM,
  // whose group forces keep it near the others).
  const Vec2 from = sfm ? p : c;
  const double dx = paths.wp_x[k] - from.x, dy = paths.wp_y[k] - from.y,
               d = std::sqrt(dx * dx + dy * dy);
  if (d < 1e-6) return {};
  Vec2 e{dx / d, dy / d};
  double speed = pref;
  if (paths.aside_steps[ls] > 0) e = {e.y, -e.x}, speed *= 0.5;  // the group gives way
  if (sfm) {
    const double v = std::min(speed, d / orca.dt);
    return {e.x * v, e.y * v};
  }
  return MemberFormationVelocity(state, env, group, centres, i, e, speed);
}

}  // namespace

PedPaths::PedPaths(int num_envs, int capacity_)
    : capacity(capacity_),
      wp_x(size_t(num_envs) * capacity_ * kMaxWaypoints),
      wp_y(size_t(num_envs) * capacity_ * kMaxWaypoints),
      wp_count(size_t(num_envs) * capacity_),
      wp_next(size_t(num_envs) * capacity_),
      stuck(size_t(num_envs) * capacity_),
      anchor_x(size_t(num_envs) * capacity_),
      anchor_y(size_t(num_envs) * capacity_),
      goals_assigned(size_t(num_envs) * capacity_),
      waiter(size_t(num_envs) * capacity_),
      wait_steps(size_t(num_envs) * capacity_),
      aside_steps(size_t(num_envs) * capacity_),
      asides(size_t(num_envs) * capacity_),
      group(size_t(num_envs) * capacity_, int8_t(-1)) {}

void SpawnCrowd(const PlanningMap& robot_map, const PlanningMap& ped_map, const CrowdConfig& crowd,
                const OrcaConfig& orca, int env, int num_peds, bool cooperative, double robot_x,
                double robot_y, Rng& rng, AStarPlanner& planner, CrowdState& state,
                PedPaths& paths) {
  state.ClearEnv(env);
  const int cap = state.capacity();
  // Slot 0: the robot.
  state.SetAgent(orca, env, 0, float(robot_x), float(robot_y));
  const int robot = state.Slot(env, 0);
  state.radius[robot] = float(crowd.robot_radius_m);
  state.external[robot] = 1;
  state.active[robot] = cooperative ? 1 : 0;
  paths.wp_count[robot] = 0;
  paths.group[robot] = -1;

  // Pedestrians where they can walk, in the robot's component (they could not meet it otherwise).
  int rcx, rcy;
  int comp = -1;
  if (robot_map.grid.WorldToCell(robot_x, robot_y, &rcx, &rcy))
    comp = robot_map.components.labels[robot_map.grid.Index(rcx, rcy)];
  const PlanningMap& spawn_map = ped_map.free_cells.empty() ? robot_map : ped_map;
  const auto& cells = spawn_map.free_cells;
  const double clear2 = crowd.spawn_robot_clearance_m * crowd.spawn_robot_clearance_m;
  const double sep2 = crowd.spawn_separation_m * crowd.spawn_separation_m;
  const auto clear_of_others = [&](int i, double x, double y) {
    for (int j = 1; j < i; ++j) {
      const int s = state.Slot(env, j);
      const double dx = x - state.px[s], dy = y - state.py[s];
      if (dx * dx + dy * dy < sep2) return false;
    }
    return true;
  };
  // A group member's place: a free cell in the robot's component within two formation
  // spacings of its leader, clear of the robot and the others. False when none is found.
  const double near_m = 2 * FormationSpacing(orca.radius);
  const auto place_near = [&](int i, int leader, double* x, double* y) {
    const int ls = state.Slot(env, leader);
    for (int attempt = 0; attempt < 200; ++attempt) {
      const double a = rng.Uniform(0, 6.283185307179586), r = near_m * std::sqrt(rng.Uniform());
      int cx, cy;
      if (!spawn_map.grid.WorldToCell(state.px[ls] + r * std::cos(a),
                                      state.py[ls] + r * std::sin(a), &cx, &cy))
        continue;
      const int32_t cell = spawn_map.grid.Index(cx, cy);
      if (!spawn_map.inflated_free[cell]) continue;
      if (comp >= 0 && robot_map.components.labels[cell] != comp) continue;
      *x = spawn_map.grid.CellCenterX(cx);
      *y = spawn_map.grid.CellCenterY(cy);
      const double rx = *x - robot_x, ry = *y - robot_y;
      if (rx * rx + ry * ry >= clear2 && clear_of_others(i, *x, *y)) return true;
    }
    return false;
  };
  int leader = 0, group_left = 0;  // the group being placed, and its members still to place
  const int last = std::min(num_peds, cap - 1);
  for (int i = 1; i <= last; ++i) {
    const int slot = state.Slot(env, i);
    paths.group[slot] = -1;
    // Drawn only when groups are on, so the protocol's crowd stream is untouched.
    if (crowd.group_lambda > 0 && group_left == 0) {
      const int size = DrawGroupSize(rng, crowd.group_lambda, crowd.group_max, last - i + 1);
      if (size > 1) leader = i, group_left = size;
    }
    const bool member = group_left > 0 && i != leader;
    if (group_left > 0) paths.group[slot] = int8_t(leader), --group_left;
    double x = 0, y = 0;
    const bool near_leader = member && place_near(i, leader, &x, &y);
    // Rejection sampling: same component first, then clearance, then separation; the later
    // constraints are dropped after many tries so a crowded or tiny map still fills.
    for (int attempt = 0; !near_leader && attempt < 600; ++attempt) {
      const int32_t cell = cells[rng.Below(uint64_t(cells.size()))];
      x = spawn_map.grid.CellCenterX(cell % spawn_map.grid.width());
      y = spawn_map.grid.CellCenterY(cell / spawn_map.grid.width());
      if (attempt < 400 && comp >= 0 && robot_map.components.labels[cell] != comp) continue;
      if (attempt < 500 && (x - robot_x) * (x - robot_x) + (y - robot_y) * (y - robot_y) < clear2)
        continue;
      if (attempt >= 300 || clear_of_others(i, x, y)) break;
    }
    state.SetAgent(orca, env, i, float(x), float(y));
    paths.goals_assigned[slot] = 0;
    paths.wait_steps[slot] = 0;
    paths.aside_steps[slot] = 0;
    paths.asides[slot] = 0;
    // Drawn only when the feature is on, so the protocol's crowd stream is untouched. A group
    // talks or not as a whole (its leader's draw); its members follow the leader's path.
    const double share = paths.group[slot] == i ? crowd.talk_share : crowd.wait_share;
    paths.waiter[slot] = !member && share > 0 && rng.Uniform(0, 1) < share;
    if (member) {
      paths.wp_count[slot] = paths.wp_next[slot] = 0;
      continue;
    }
    AssignGoal(spawn_map, crowd, slot, rng, planner, state, paths);
  }
  for (int i = last + 1; i < cap; ++i) {
    paths.wp_count[state.Slot(env, i)] = 0;
    paths.waiter[state.Slot(env, i)] = 0;
    paths.wait_steps[state.Slot(env, i)] = 0;
    paths.aside_steps[state.Slot(env, i)] = 0;
    paths.asides[state.Slot(env, i)] = 0;
    paths.group[state.Slot(env, i)] = -1;
  }
}

void SetPreferredVelocities(const OrcaConfig& orca, int env, CrowdState& state,
                            const PedPaths& paths, const uint8_t* use_sfm) {
  const float pref = float(orca.pref_speed);
  const int8_t* group = &paths.group[size_t(state.Slot(env, 0))];
  GroupCentres centres;
  const bool groups = AnyGroup(group, state.capacity());
  if (groups) ComputeGroupCentres(state, env, group, &centres);
  for (int i = 1; i < state.capacity(); ++i) {
    const int s = state.Slot(env, i);
    if (!state.active[s]) continue;
    state.pref_vx[s] = state.pref_vy[s] = 0;
    if (groups && group[i] >= 0) {
      const Vec2 v =
          GroupPreferredVelocity(orca, env, state, paths, group, centres, i, use_sfm && use_sfm[i]);
      state.pref_vx[s] = float(v.x);
      state.pref_vy[s] = float(v.y);
      continue;
    }
    if (paths.wp_next[s] >= paths.wp_count[s]) continue;
    const int k = s * PedPaths::kMaxWaypoints + paths.wp_next[s];
    const float dx = paths.wp_x[k] - state.px[s], dy = paths.wp_y[k] - state.py[s];
    const float d = std::sqrt(dx * dx + dy * dy);
    if (d < 1e-6f) continue;
    if (paths.aside_steps[s] > 0) {
      // Stepping aside: to its right of the way it wants to go, at half speed.
      state.pref_vx[s] = dy / d * 0.5f * pref;
      state.pref_vy[s] = -dx / d * 0.5f * pref;
      continue;
    }
    // Full preferred speed, but do not overshoot the waypoint within one step.
    const float speed = std::min(pref, d / float(orca.dt));
    state.pref_vx[s] = dx / d * speed;
    state.pref_vy[s] = dy / d * speed;
  }
}

void UpdatePedestrians(const PlanningMap& ped_map, const CrowdConfig& crowd, const OrcaConfig& orca,
                       int env, Rng& rng, AStarPlanner& planner, CrowdState& state,
                       PedPaths& paths) {
  const float progress =
      float(crowd.stuck_steps * crowd.stuck_fraction * orca.pref_speed * orca.dt);
  const float goal_r2 = float(crowd.goal_radius_m * crowd.goal_radius_m);
  const int aside_after = crowd.StepAsideAfterSteps(orca.dt);
  const int aside_for = std::max(1, int(std::lround(crowd.step_aside_for_s / orca.dt)));
  const int8_t* group = &paths.group[size_t(state.Slot(env, 0))];
  GroupCentres centres;
  const bool groups = AnyGroup(group, state.capacity());
  if (groups) ComputeGroupCentres(state, env, group, &centres);
  for (int i = 1; i < state.capacity(); ++i) {
    const int s = state.Slot(env, i);
    if (!state.active[s]) continue;
    // A group's path, progress and waiting are its leader's, measured at the group's centre.
    if (groups && group[i] >= 0 && group[i] != i) continue;
    const bool leads = groups && group[i] == i;
    const float x = leads ? centres.x[i] : state.px[s], y = leads ? centres.y[i] : state.py[s];
    const auto new_goal = [&] {
      AssignGoal(ped_map, crowd, s, rng, planner, state, paths);
      paths.anchor_x[s] = x;  // a fresh no-progress window
      paths.anchor_y[s] = y;
    };
    if (paths.aside_steps[s] > 0) --paths.aside_steps[s];
    if (paths.wait_steps[s] > 0) {
      // Standing at its goal (no waypoint left: SetPreferredVelocities gives it no speed); the
      // next goal when the time is up, a fresh no-progress window then.
      if (--paths.wait_steps[s] == 0) new_goal();
      continue;
    }
    const float mx = x - paths.anchor_x[s], my = y - paths.anchor_y[s];
    if (mx * mx + my * my >= progress * progress) {
      // Progress: a new window starts here.
      paths.stuck[s] = 0;
      paths.anchor_x[s] = x;
      paths.anchor_y[s] = y;
    } else {
      ++paths.stuck[s];
      // Held up for a while: give way once in this no-progress window.
      if (aside_after > 0 && paths.stuck[s] == aside_after) {
        paths.aside_steps[s] = int16_t(std::min(aside_for, 30000));
        ++paths.asides[s];
      }
    }
    // Advance past reached waypoints.
    while (paths.wp_next[s] < paths.wp_count[s]) {
      const int k = s * PedPaths::kMaxWaypoints + paths.wp_next[s];
      const float dx = paths.wp_x[k] - x, dy = paths.wp_y[k] - y;
      if (dx * dx + dy * dy > goal_r2) break;
      ++paths.wp_next[s];
    }
    const bool arrived = paths.wp_next[s] >= paths.wp_count[s];
    if (arrived && paths.waiter[s]) {
      const double wait_s =
          rng.Uniform(crowd.wait_min_s, std::max(crowd.wait_min_s, crowd.wait_max_s));
      paths.wait_steps[s] = std::max(1, int(std::lround(wait_s / orca.dt)));
      continue;
    }
    if (arrived || paths.stuck[s] >= crowd.stuck_steps) new_goal();
  }
}

}  // namespace socnav
