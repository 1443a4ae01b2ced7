#pragma once
// The social force model for pedestrians (crowd.model: sfm), beside ORCA (envs/orca.h):
// Helbing & Molnár (1995) with the pedestrian interaction of Moussaïd, Helbing et al. (2009).
// Per pedestrian i, with everything in SI units:
//
//   desired   f_d = k_d (v_pref - v) / tau   (relaxation to the preferred velocity: toward the
//             pedestrian's path waypoint at orca.pref_speed, as ORCA's pedestrians are given)
//   social    for each other agent j (the robot too, when it is an active agent: cooperative
//             mode), with e = (p_i - p_j) / d pointing away from j, D = lambda (v_j - v_i) + e,
//             t = D / |D|, theta the signed angle from e to t in (-pi, pi], B = gamma |D|:
//             f_s += A [exp(-d/B - (n' B theta)^2) t - sign(theta) exp(-d/B - (n B theta)^2)
//             left(t)]
//   obstacle  for each wall segment within the obstacle index's reach (ORCA's segments), with
//             q the segment's point nearest p_i and d = |p_i - q| - radius:
//             f_o += k_o exp(-d / sigma_o) (p_i - q) / |p_i - q|
//
// then v += (f_d + f_s + f_o) dt, |v| capped at orca.max_speed, p += v dt. A move whose end
// would lie in a non-free cell is not taken (the velocity along it is dropped), so no
// pedestrian ever enters a wall cell.
//
// The constants the public implementations disagree on come as named presets (SfmConfig);
// the Moussaïd terms (lambda 2.0, gamma 0.35, n 2, n' 3) and tau 0.5 s are common to all.
#include <string>

#include "core/config.h"
#include "envs/obstacles.h"
#include "envs/orca.h"
#include "envs/vec2.h"

namespace socnav {

struct SfmConfig {
  // pedsim:        libpedsim (C. Gloor's pedsim library): social 2.1, obstacle sigma 0.8,
  //                obstacle factor 10, desired factor 1.
  // lightsfm:      lightsfm (Service Robotics Lab, Univ. Pablo de Olavide; also HuNavSim):
  //                social 2.1, obstacle sigma 0.2, obstacle factor 10, desired factor 2.
  // pysocialforce: PySocialForce (Y. Gao; pedsim_simulator's social factor): social 5.1,
  //                obstacle sigma 0.2, obstacle factor 10, desired factor 1.
  // Group forces (gaze / coherence / repulsion, crowd.group_lambda > 0): 3 / 2 / 1 in
  // pedsim_simulator (the pedsim preset; libpedsim itself has no groups) and lightsfm, 4 / 3 / 1
  // in PySocialForce.
  std::string preset = "pysocialforce";
  double tau_s = 0.5;
  double lambda = 2.0;
  double gamma = 0.35;
  double n = 2.0;
  double n_prime = 3.0;
  double neighbor_dist_m = 5.0;  // other agents farther than this exert nothing
  template <class V>
  void Visit(V& v) {
    v.Field("preset", preset, OneOf{{"pedsim", "lightsfm", "pysocialforce"}});
    v.Field("tau_s", tau_s, Range{0.01, 100.0});
    v.Field("lambda", lambda, Range{0.0, 100.0});
    v.Field("gamma", gamma, Range{1e-3, 100.0});
    v.Field("n", n, Range{0.0, 100.0});
    v.Field("n_prime", n_prime, Range{0.0, 100.0});
    v.Field("neighbor_dist_m", neighbor_dist_m, Range{0.0, 100.0});
  }
};

// The preset's factors.
struct SfmFactors {
  double desired = 1.0, social = 5.1, obstacle = 10.0, obstacle_sigma_m = 0.2;
  double group_gaze = 4.0, group_coherence = 3.0, group_repulsion = 1.0;
};

// Moussaïd et al. (2010)'s group terms for a member at p walking with v, of radius r, in a
// group of `size` whose centre of mass is c:
//   gaze       f_g = -group_gaze alpha v, alpha the head turn (radians) the member needs to see
//              c: the angle between v and c - p beyond kGroupGazeHalfAngle (0 walking abreast)
//   coherence  f_c = group_coherence (c - p) / |c - p| once |c - p| > (size - 1) / 2 m
//   repulsion  f_r = group_repulsion (p - p_k) / |p - p_k| for each member k nearer than
//              r + r_k + kGroupRepulsionGapM (the published thresholds are for smaller bodies
//              than the protocol's 0.5 m pedestrians, so the gap is ours)
inline constexpr double kGroupGazeHalfAngle = 1.5707963267948966;  // 90 degrees either side
inline constexpr double kGroupRepulsionGapM = 0.05;
Vec2 SfmGroupGazeForce(const SfmFactors& f, Vec2 p, Vec2 v, Vec2 c);
Vec2 SfmGroupCoherenceForce(const SfmFactors& f, Vec2 p, Vec2 c, int size);
Vec2 SfmGroupRepulsionForce(const SfmFactors& f, Vec2 p, double r, Vec2 pk, double rk);
SfmFactors SfmPresetFactors(const std::string& preset);  // ConfigError for an unknown one

// The forces of the model, one term at a time (for tests against hand-computed values).
Vec2 SfmDesiredForce(const SfmConfig& c, const SfmFactors& f, Vec2 v, Vec2 v_pref);
Vec2 SfmSocialForce(const SfmConfig& c, const SfmFactors& f, Vec2 pi, Vec2 vi, Vec2 pj, Vec2 vj);
// From one segment a-b on an agent of `radius` at p.
Vec2 SfmObstacleForce(const SfmFactors& f, Vec2 p, double radius, Vec2 a, Vec2 b);

// new_vx/new_vy of the pedestrians of `env` that `use_sfm` selects (slot i: use_sfm[i] != 0;
// nullptr: all), from the current state; ORCA (OrcaComputeVelocities) computes the others.
// `group` (the env's row of PedPaths::group, envs/groups.h; nullptr: nobody in a group) adds the
// group forces. A move into a blocked cell of the env's obstacle set is dropped.
void SfmComputeVelocities(const SfmConfig& config, const SfmFactors& factors,
                          const OrcaConfig& orca, const ObstacleSetTable& table, CrowdState& state,
                          int env, const uint8_t* use_sfm, const int8_t* group = nullptr);

}  // namespace socnav
