#pragma once
// The takeover of `socnav train` (train.collect.teacher): a scripted teacher that drives an env
// slot whose robot has stalled, so the replay holds what getting out of the stall does from the
// states the deterministic policy cannot leave.
//   straight  `straight` drives the slot to the end of its episode (it pushes on)
//   yield     with a pedestrian near, the robot backs out along its own path, waits until the
//             pedestrian has gone by, then hands back to the policy; a stall with no pedestrian
//             near is handed to `straight` as above
//   aside     as yield, but the robot steps out of the pedestrian's way, to the nearest free
//             point at least yield_aside_clear_m from the line the pedestrian wants to walk
//             (its preferred velocity); where there is no such point it backs as yield does
#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include "core/config.h"
#include "engine/local_policy.h"
#include "envs/batch_env.h"

namespace socnav {

enum class TakeoverMode { kStraight, kYield, kAside };

// "straight", "yield" or "aside"; ConfigError naming `key` otherwise.
TakeoverMode ParseTakeoverMode(const std::string& name, const std::string& key);

// The teacher's settings; as a config section, `train.collect.teacher`.
struct TakeoverConfig {
  int stall_steps = 0;               // not 0.3 m from where it was in this many steps (0: off)
  std::string mode = "straight";     // straight | yield | aside (see above)
  double yield_radius_m = 1.3;       // a stall with the nearest pedestrian this close yields
  double yield_back_m = 0.8;         // how far back along its own path the robot goes
  double yield_clear_m = 1.5;        // then it waits until the nearest pedestrian is this far
  int yield_max_steps = 40;          // or until the yield has lasted this long
  bool straight_fallback = true;     // a stall with no pedestrian near goes to `straight` (else
                                     // the count starts again)
  double yield_aside_clear_m = 1.1;  // aside: this far from the pedestrian's line (two ORCA
                                     // radii and a margin)
  template <class V>
  void Visit(V& v) {
    v.Field("stall_steps", stall_steps, Range{0, 1e9});
    v.Field("mode", mode, OneOf{{"straight", "yield", "aside"}});
    v.Field("yield_radius_m", yield_radius_m, Range{0.0, 100.0});
    v.Field("yield_back_m", yield_back_m, Range{0.0, 100.0});
    v.Field("yield_clear_m", yield_clear_m, Range{0.0, 100.0});
    v.Field("yield_max_steps", yield_max_steps, Range{1, 1e9});
    v.Field("yield_aside_clear_m", yield_aside_clear_m, Range{0.0, 100.0});
  }
};

// What the `aside` yield needs to know: the nearest pedestrian, where it wants to go, and where
// the robot's centre may be. Without a map the yield backs along the path.
struct YieldScene {
  double ped_x = 0, ped_y = 0;
  double ped_dx = 0, ped_dy = 0;     // its preferred velocity (0, 0: none)
  const PlanningMap* map = nullptr;  // inflated_free: where the robot may stand
};
// The scene of env e's robot (map null when the env has no active pedestrian).
YieldScene YieldSceneOf(const BatchEnv& env, int e);

// One vector of both actions for a unicycle heading for (tx, ty): forwards when the point is
// ahead, backwards when it is behind, turning so that the end in front (or behind) faces it and
// slowing while it turns.
void DriveToPoint(const RobotState& robot, double tx, double ty, float* action);

class Takeover {
 public:
  Takeover(const TakeoverConfig& config, int num_envs);

  // Slot e has started an episode with its robot at `robot`: forget its stall and path.
  void Reset(int e, const RobotState& robot);
  // After a step of slot e: `ended` (its episode ended; `robot` is the new start pose) or
  // progress re-anchors; a stall of an `eligible` slot hands it to the teacher (returns true on
  // that step). `nearest_ped_m`: BatchEnv::NearestPedestrianDistance after the step; `scene`
  // gives the YieldScene (YieldSceneOf), called only by the `aside` mode when a yield starts
  // (empty: back instead).
  bool Observe(int e, const RobotState& robot, double nearest_ped_m, bool ended, bool eligible,
               const std::function<YieldScene()>& scene = {});
  // If the teacher drives slot e, writes its two actions and returns true. `vector_obs`: the
  // slot's vector observation (the protocol's first kVectorObsSize floats), for `straight`.
  bool Act(int e, const RobotState& robot, const float* vector_obs, float* action) const;
  bool driving(int e) const { return slots_[size_t(e)].phase != Phase::kPolicy; }

  int64_t takeovers() const { return takeovers_; }  // stalls handed to `straight`
  int64_t yields() const { return yields_; }        // stalls that yielded

 private:
  enum class Phase : uint8_t { kPolicy, kStraight, kBack, kWait };
  static constexpr int kTrail = 24;           // path points kept per slot
  static constexpr double kTrailStep = 0.25;  // m between them
  struct Slot {
    double ax = 0, ay = 0;  // the stall anchor
    int steps = 0;          // steps within 0.3 m of the anchor
    Phase phase = Phase::kPolicy;
    int yield_steps = 0;
    double tx = 0, ty = 0;  // where the yield backs to
    double trail_x[kTrail] = {}, trail_y[kTrail] = {};
    int trail_len = 0;  // points in use; the newest at trail_len - 1
  };
  void Anchor(const RobotState& r, Slot& s);
  void StartYield(const RobotState& r, Slot& s, const std::function<YieldScene()>& scene);
  // The aside target for a robot at r; false when no free point is clear of the way.
  bool AsideTarget(const RobotState& r, const YieldScene& scene, double* tx, double* ty) const;

  TakeoverConfig config_;
  TakeoverMode mode_;
  std::vector<Slot> slots_;
  int64_t takeovers_ = 0, yields_ = 0;
};

// The local planner "yield:<inner>" (MakeLocalPolicy): `inner` drives, and a stall of 50 steps
// with a pedestrian within 1.3 m yields as above; a stall with none near is left to `inner`.
// "aside:<inner>" the same with the `aside` mode.
// A recovery behaviour for evaluation, and a measure of what yielding would resolve.
std::unique_ptr<LocalPolicy> MakeYieldRecovery(std::unique_ptr<LocalPolicy> inner,
                                               const TakeoverConfig& config);

}  // namespace socnav
