#include "engine/takeover.h"

#include <algorithm>
#include <cmath>

#include "core/error.h"
#include "engine/policies.h"
#include "envs/robot.h"

namespace socnav {
namespace {

constexpr double kStallRadius = 0.3;  // m the robot must get from its anchor to count as moving
constexpr double kArrived = 0.15;     // m from the yield's target: there

}  // namespace

TakeoverMode ParseTakeoverMode(const std::string& name, const std::string& key) {
  if (name == "straight") return TakeoverMode::kStraight;
  if (name == "yield") return TakeoverMode::kYield;
  if (name == "aside") return TakeoverMode::kAside;
  throw ConfigError("config: " + key + " is '" + name + "', not one of: straight, yield, aside");
}

YieldScene YieldSceneOf(const BatchEnv& env, int e) {
  YieldScene scene;
  const int k = env.NearestPedestrian(e);
  if (k < 0) return scene;
  const CrowdState& c = env.crowd();
  scene.ped_x = c.px[k];
  scene.ped_y = c.py[k];
  scene.ped_dx = c.pref_vx[k];
  scene.ped_dy = c.pref_vy[k];
  scene.map = &env.map_of(e);
  return scene;
}

void DriveToPoint(const RobotState& robot, double tx, double ty, float* action) {
  const double bearing = WrapAngle(std::atan2(ty - robot.y, tx - robot.x) - robot.yaw);
  const bool back = std::abs(bearing) > M_PI / 2;
  // The bearing from whichever end leads; turning by it turns that end toward the point.
  const double b = back ? WrapAngle(bearing - M_PI) : bearing;
  action[1] = float(std::clamp(2.0 * b, -1.0, 1.0));
  const double speed = std::max(0.0, std::cos(b));
  action[0] = float(back ? -speed : speed);
}

Takeover::Takeover(const TakeoverConfig& config, int num_envs)
    : config_(config),
      mode_(ParseTakeoverMode(config.mode, "train.collect.teacher.mode")),
      slots_(static_cast<size_t>(num_envs)) {}

void Takeover::Anchor(const RobotState& r, Slot& s) {
  s.ax = r.x;
  s.ay = r.y;
  s.steps = 0;
}

void Takeover::Reset(int e, const RobotState& r) {
  Slot& s = slots_[size_t(e)];
  Anchor(r, s);
  s.phase = Phase::kPolicy;
  s.yield_steps = 0;
  s.trail_x[0] = r.x;
  s.trail_y[0] = r.y;
  s.trail_len = 1;
}

bool Takeover::AsideTarget(const RobotState& r, const YieldScene& scene, double* tx,
                           double* ty) const {
  // The pedestrian's way: the ray from it along its preferred velocity, or towards the robot
  // when it has none (it is waiting to come through).
  double ux = scene.ped_dx, uy = scene.ped_dy;
  double un = std::hypot(ux, uy);
  if (un < 1e-6) {
    ux = r.x - scene.ped_x;
    uy = r.y - scene.ped_y;
    un = std::hypot(ux, uy);
  }
  if (un < 1e-6) return false;
  ux /= un;
  uy /= un;
  const OccupancyGrid& g = scene.map->grid;
  auto free = [&](double x, double y) {
    int cx, cy;
    return g.WorldToCell(x, y, &cx, &cy) && scene.map->inflated_free[size_t(g.Index(cx, cy))];
  };
  // Distance from (x, y) to the way (the ray, not the whole line: behind the pedestrian is
  // out of its way).
  auto off_way = [&](double x, double y) {
    const double t = std::max(0.0, (x - scene.ped_x) * ux + (y - scene.ped_y) * uy);
    return std::hypot(x - scene.ped_x - t * ux, y - scene.ped_y - t * uy);
  };
  // The nearest candidate (rings of 0.3 m, 24 bearings) clear of the way, reachable in a
  // straight free line and not closer to the pedestrian than the robot is now.
  const double now = std::hypot(r.x - scene.ped_x, r.y - scene.ped_y);
  constexpr int kBearings = 24;
  for (double d = 0.3; d <= 2.0 + 1e-9; d += 0.3) {
    double best = -1;
    for (int k = 0; k < kBearings; ++k) {
      const double a = 2 * M_PI * k / kBearings;
      const double x = r.x + d * std::cos(a), y = r.y + d * std::sin(a);
      const double clear = off_way(x, y);
      if (clear < config_.yield_aside_clear_m || clear <= best) continue;
      if (std::hypot(x - scene.ped_x, y - scene.ped_y) < now) continue;
      bool reachable = true;
      for (double t = 0.1; t < d + 1e-9 && reachable; t += 0.1)
        reachable = free(r.x + t * std::cos(a), r.y + t * std::sin(a));
      if (!reachable) continue;
      best = clear;
      *tx = x;
      *ty = y;
    }
    if (best >= 0) return true;
  }
  return false;
}

void Takeover::StartYield(const RobotState& r, Slot& s, const std::function<YieldScene()>& scene) {
  s.phase = Phase::kBack;
  s.yield_steps = 0;
  ++yields_;
  if (mode_ == TakeoverMode::kAside && scene) {
    const YieldScene here = scene();
    // The trail is kept: the robot has not driven back over it.
    if (here.map && AsideTarget(r, here, &s.tx, &s.ty)) return;
  }
  // Walk back along the trail from the robot until yield_back_m of path lies behind; the points
  // after the target are dropped, as the robot is about to drive back over them.
  double walked = 0, px = r.x, py = r.y;
  int k = s.trail_len - 1;
  for (; k > 0; --k) {
    walked += std::hypot(px - s.trail_x[k], py - s.trail_y[k]);
    if (walked >= config_.yield_back_m) break;
    px = s.trail_x[k];
    py = s.trail_y[k];
  }
  s.tx = s.trail_x[k];
  s.ty = s.trail_y[k];
  s.trail_len = k + 1;
}

bool Takeover::Observe(int e, const RobotState& r, double nearest_ped_m, bool ended, bool eligible,
                       const std::function<YieldScene()>& scene) {
  if (config_.stall_steps <= 0) return false;
  Slot& s = slots_[size_t(e)];
  if (ended) {
    Reset(e, r);
    return false;
  }
  if (s.phase == Phase::kBack || s.phase == Phase::kWait) {
    ++s.yield_steps;
    if (s.phase == Phase::kBack && std::hypot(r.x - s.tx, r.y - s.ty) < kArrived)
      s.phase = Phase::kWait;
    const bool clear = s.phase == Phase::kWait && nearest_ped_m >= config_.yield_clear_m;
    if (clear || s.yield_steps >= config_.yield_max_steps) {
      s.phase = Phase::kPolicy;
      Anchor(r, s);
    }
    return false;
  }
  if (s.phase == Phase::kStraight) return false;
  // The path the robot drove, for a later yield.
  const int last = s.trail_len - 1;
  if (std::hypot(r.x - s.trail_x[last], r.y - s.trail_y[last]) >= kTrailStep) {
    if (s.trail_len == kTrail) {
      std::copy(s.trail_x + 1, s.trail_x + kTrail, s.trail_x);
      std::copy(s.trail_y + 1, s.trail_y + kTrail, s.trail_y);
      --s.trail_len;
    }
    s.trail_x[s.trail_len] = r.x;
    s.trail_y[s.trail_len] = r.y;
    ++s.trail_len;
  }
  if (std::hypot(r.x - s.ax, r.y - s.ay) > kStallRadius) {
    Anchor(r, s);
  } else if (eligible && ++s.steps >= config_.stall_steps) {
    if (mode_ != TakeoverMode::kStraight && nearest_ped_m <= config_.yield_radius_m) {
      StartYield(r, s, scene);
      return true;
    }
    if (!config_.straight_fallback) {
      Anchor(r, s);
      return false;
    }
    s.phase = Phase::kStraight;
    ++takeovers_;
    return true;
  }
  return false;
}

bool Takeover::Act(int e, const RobotState& robot, const float* vector_obs, float* action) const {
  const Slot& s = slots_[size_t(e)];
  switch (s.phase) {
    case Phase::kPolicy:
      return false;
    case Phase::kStraight:
      StraightAction(vector_obs, action);
      return true;
    case Phase::kBack:
      DriveToPoint(robot, s.tx, s.ty, action);
      return true;
    case Phase::kWait:
      action[0] = action[1] = 0.0f;
      return true;
  }
  return false;
}

namespace {

class YieldRecovery : public LocalPolicy {
 public:
  YieldRecovery(std::unique_ptr<LocalPolicy> inner, const TakeoverConfig& config)
      : inner_(std::move(inner)),
        config_(config),
        mode_(ParseTakeoverMode(config.mode, "recovery mode")) {}
  void Act(BatchEnv& env, int64_t step) override {
    const int n = env.num_envs();
    if (!takeover_) {
      takeover_ = std::make_unique<Takeover>(config_, n);
      serials_.assign(size_t(n), ~uint64_t(0));
    }
    // What the last step did, or a new episode.
    for (int e = 0; e < n; ++e) {
      if (env.done()[e]) continue;
      const uint64_t serial = env.episode_serial(e);
      if (serial != serials_[size_t(e)]) {
        serials_[size_t(e)] = serial;
        takeover_->Reset(e, env.robot(e));
      } else {
        takeover_->Observe(e, env.robot(e), env.NearestPedestrianDistance(e), false, true,
                           [&env, e] { return YieldSceneOf(env, e); });
      }
    }
    inner_->Act(env, step);
    float* a = env.actions();
    for (int e = 0; e < n; ++e)
      if (!env.done()[e])
        takeover_->Act(e, env.robot(e), env.vector_obs() + size_t(e) * env.vector_size(),
                       a + 2 * size_t(e));
  }
  std::string name() const override {
    return (mode_ == TakeoverMode::kAside ? "aside:" : "yield:") + inner_->name();
  }

 private:
  std::unique_ptr<LocalPolicy> inner_;
  TakeoverConfig config_;
  TakeoverMode mode_;
  std::unique_ptr<Takeover> takeover_;
  std::vector<uint64_t> serials_;
};

}  // namespace

std::unique_ptr<LocalPolicy> MakeYieldRecovery(std::unique_ptr<LocalPolicy> inner,
                                               const TakeoverConfig& config) {
  return std::make_unique<YieldRecovery>(std::move(inner), config);
}

}  // namespace socnav
