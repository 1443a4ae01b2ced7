#pragma once
// Walking groups (Moussaïd, Perozo, Garnier, Helbing, Theraulaz 2010, "The walking behaviour of
// pedestrian social groups and its impact on crowd dynamics"), for both pedestrian models. Not
// in the protocol: off unless crowd.group_lambda > 0.
//
// A group is its leader (its lowest pedestrian index) and the members that follow it. Each
// pedestrian's `group` entry is its leader's index within the env (the leader's own index for
// the leader), or -1 for one who walks alone. Members share the leader's path and goal
// (envs/crowd.h plans and advances them for the group's centre); what keeps them together
// depends on who moves them:
//   ORCA  a formation-keeping preferred velocity (FormationVelocity): abreast, across the
//         direction from the group's centre to its next waypoint, as Moussaïd et al. saw
//         groups walk at low density. The target runs a look-ahead in front of the centre, so
//         a member ahead of the others slows and one behind keeps its full speed.
//   SFM   Moussaïd's gaze, coherence and repulsion forces (envs/sfm.h), with the preferred
//         velocity toward the shared waypoint.
// A talking group (crowd.talk_share) stands in a ring around its centre at each goal
// (TalkVelocity) for a drawn time, then walks on.
#include <cstdint>

#include "core/rng.h"
#include "envs/orca.h"
#include "envs/vec2.h"

namespace socnav {

// Most pedestrians one env holds (crowd.peds_max is at most 62, plus the robot's slot).
inline constexpr int kMaxCrowdSlots = 64;

// Each group's centre of mass and size, indexed by its leader's index within the env.
struct GroupCentres {
  float x[kMaxCrowdSlots], y[kMaxCrowdSlots];
  int size[kMaxCrowdSlots];
};
// From the active pedestrians of `env`; `group` is the env's row of PedPaths::group.
void ComputeGroupCentres(const CrowdState& state, int env, const int8_t* group, GroupCentres* out);

// Centre-to-centre spacing of two members walking side by side: their radii and 0.1 m.
inline double FormationSpacing(double radius) { return 2 * radius + 0.1; }
// How far ahead of the group's centre its formation runs, in seconds of walking.
inline constexpr double kFormationLookAheadS = 1.0;

// Preferred velocity of a member at p holding place `rank` (0 rightmost) of a `size`-member
// formation whose centre c walks along the unit direction e at `speed`: toward its place,
// speed * kFormationLookAheadS + (size - 1) * spacing / 2 ahead of c (so a group squeezed into
// single file keeps walking), reached in kFormationLookAheadS, at most `speed`.
Vec2 FormationVelocity(Vec2 p, Vec2 c, Vec2 e, int rank, int size, double spacing, double speed);

// The member's place in the formation: how many members of its group lie further right of the
// walking direction e (ties by index), so that nobody crosses the others to reach its place.
int FormationRank(const CrowdState& state, int env, const int8_t* group, int i, Vec2 c, Vec2 e);

// FormationVelocity for pedestrian i of `env` in its group's formation (its centre, size, the
// member's rank and spacing from the state), the group walking along e at `speed`.
Vec2 MemberFormationVelocity(const CrowdState& state, int env, const int8_t* group,
                             const GroupCentres& centres, int i, Vec2 e, double speed);

// A standing (talking) group: toward the member's place on a ring round the centre c, with room
// for `size` members `spacing` apart, at most half `speed`.
Vec2 TalkVelocity(Vec2 p, Vec2 c, int rank, int size, double spacing, double speed);

// A group's size: 1 + Poisson(lambda) (pedsim_simulator draws group sizes from a Poisson law,
// lambda 1.1; the 1 is the leader), at most max_size and `left`, the pedestrians still to place.
int DrawGroupSize(Rng& rng, double lambda, int max_size, int left);

}  // namespace socnav
