#include "engine/dwa.h"

#include <gtest/gtest.h>

#include <cmath>
#include <vector>

#include "core/rng.h"
#include "engine/local_policy.h"

namespace socnav {
namespace {

constexpr int kN = 100;
constexpr double kRes = 0.1;

DwaPlanner MakePlanner(const DwaConfig& c = {}) {
  return DwaPlanner(c, RobotConfig{}, SensorConfig{});
}

DwaScratch MakeScratch(const DwaPlanner& p) {
  DwaScratch s;
  s.obstacle_row.resize(kN * kN);
  s.obstacle_col.resize(kN * kN);
  s.dist2.resize(size_t(p.num_arc_cells()));
  return s;
}

// Ego maps: all free, no pedestrians, with helpers to draw in ego metres.
struct EgoMaps {
  std::vector<uint8_t> local = std::vector<uint8_t>(kN * kN, kEgoFree);
  std::vector<uint8_t> ped = std::vector<uint8_t>(kN * kN, 0);
  static int Col(double x) { return int(std::floor(x / kRes + kN / 2)); }
  void Occupy(double x, double y) {
    const int c = Col(x), r = Col(y);
    if (c >= 0 && r >= 0 && c < kN && r < kN) local[r * kN + c] = kEgoOccupied;
  }
  void PedDisc(double px, double py, double radius) {
    for (int r = 0; r < kN; ++r)
      for (int c = 0; c < kN; ++c) {
        const double x = (c - kN / 2 + 0.5) * kRes, y = (r - kN / 2 + 0.5) * kRes;
        if (std::hypot(x - px, y - py) <= radius) ped[r * kN + c] = 1;
      }
  }
};

// The brute-force oracle: an arc's clearance is the smallest distance from any of its cells to
// any obstacle cell of the whole map (cell centres), capped at R.
double OracleClearance(const DwaPlanner& p, const EgoMaps& m, int sample, bool peds = true) {
  std::vector<std::pair<int, int>> obstacles;
  for (int r = 0; r < kN; ++r)
    for (int c = 0; c < kN; ++c) {
      const int idx = r * kN + c;
      if (m.local[idx] == kEgoOccupied || (peds && m.ped[idx])) obstacles.emplace_back(r, c);
    }
  double best = p.config().obstacle_range_m;
  for (const auto& [ar, ac] : p.ArcCells(sample))
    for (const auto& [r, c] : obstacles)
      best = std::min(best, std::sqrt(double((r - ar) * (r - ar) + (c - ac) * (c - ac))) * kRes);
  return best;
}

TEST(Dwa, SampleGridAndArcs) {
  const DwaPlanner p = MakePlanner();
  EXPECT_EQ(p.num_samples(), 21 * 37);
  EXPECT_EQ(p.num_steps(), 10);
  EXPECT_DOUBLE_EQ(p.sample_v(0), -0.5);
  EXPECT_DOUBLE_EQ(p.sample_v(20 * 37), 0.5);
  EXPECT_DOUBLE_EQ(p.sample_v(10 * 37), 0.0);
  EXPECT_DOUBLE_EQ(p.sample_omega(0), -M_PI / 2);
  EXPECT_DOUBLE_EQ(p.sample_omega(18), 0.0);
  EXPECT_DOUBLE_EQ(p.sample_omega(36), M_PI / 2);
  // The straight full-speed arc runs 0.05..0.5 m ahead: row 50, columns 50..55.
  const auto cells = p.ArcCells(20 * 37 + 18);
  ASSERT_GE(cells.size(), 5u);
  EXPECT_EQ(cells.front(), std::make_pair(50, 50));
  EXPECT_EQ(cells.back().first, 50);
  EXPECT_GE(cells.back().second, 54);
  EXPECT_LE(cells.back().second, 55);
  EXPECT_LT(p.num_arc_cells(), 400);
}

TEST(Dwa, ConfigReadsFromYaml) {
  const DwaConfig c = ConfigFromYaml<DwaConfig>(YAML::Load("v_samples: 11\nobstacle_cost: linear"));
  EXPECT_EQ(c.v_samples, 11);
  EXPECT_EQ(c.obstacle_cost, "linear");
  EXPECT_THROW(ConfigFromYaml<DwaConfig>(YAML::Load("v_sample: 11")), ConfigError);
  DwaConfig fast;
  fast.max_speed_mps = 1.0;  // faster than the robot
  EXPECT_THROW(MakePlanner(fast), ConfigError);
}

TEST(Dwa, FreeSpaceGoesStraightAtFullSpeed) {
  const DwaPlanner p = MakePlanner();
  DwaScratch s = MakeScratch(p);
  EgoMaps m;
  const DwaDecision d = p.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &s);
  EXPECT_TRUE(d.admissible);
  EXPECT_DOUBLE_EQ(d.v_mps, 0.5);
  EXPECT_DOUBLE_EQ(d.omega_rps, 0.0);
  EXPECT_FLOAT_EQ(d.action[0], 1.0f);
  EXPECT_FLOAT_EQ(d.action[1], 0.0f);
  // A target to the left turns left.
  const DwaDecision left = p.Decide(m.local.data(), m.ped.data(), 0.5, 2.0, &s);
  EXPECT_GT(left.omega_rps, 0.5);
  EXPECT_GT(left.action[1], 0.0f);
}

TEST(Dwa, TurnsAtAWallAhead) {
  const DwaPlanner p = MakePlanner();
  DwaScratch s = MakeScratch(p);
  // A wall 0.6-0.7 m ahead with an opening on the left; the target straight ahead beyond it.
  EgoMaps m;
  for (double y = -3; y <= 0.3; y += 0.05) m.Occupy(0.65, y);
  const DwaDecision d = p.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &s);
  ASSERT_TRUE(d.admissible);
  EXPECT_GT(d.clearance_m, p.config().clearance_m);
  EXPECT_NEAR(d.clearance_m, OracleClearance(p, m, d.sample), 1e-6);
  // Straight ahead at full speed is rejected; it slows (the speed term's weight makes that
  // cheaper than a sharp turn) and turns toward the opening, never toward the closed side.
  EXPECT_LE(OracleClearance(p, m, 20 * 37 + 18), p.config().clearance_m);
  EXPECT_LT(d.v_mps, 0.5);
  EXPECT_GT(d.omega_rps, 0.0);
  // The same wall without the opening: it still never takes a colliding arc.
  for (double y = 0.3; y <= 3; y += 0.05) m.Occupy(0.65, y);
  const DwaDecision closed = p.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &s);
  ASSERT_TRUE(closed.admissible);
  EXPECT_GT(OracleClearance(p, m, closed.sample), p.config().clearance_m);
}

TEST(Dwa, PedestrianInThePedMapIsAnObstacle) {
  EgoMaps m;
  m.PedDisc(1.0, 0.0, 0.5);
  DwaConfig c;
  const DwaPlanner p = MakePlanner(c);
  DwaScratch s = MakeScratch(p);
  const DwaDecision d = p.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &s);
  ASSERT_TRUE(d.admissible);
  EXPECT_TRUE(std::fabs(d.omega_rps) > 0.2 || d.v_mps < 0.5) << "it should turn away or slow";
  EXPECT_NEAR(d.clearance_m, OracleClearance(p, m, d.sample), 1e-6);
  EXPECT_GT(d.clearance_m, c.clearance_m);
  // Ignoring the pedestrian map, it drives straight through.
  c.peds_as_obstacles = false;
  const DwaPlanner blind = MakePlanner(c);
  const DwaDecision b = blind.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &s);
  EXPECT_DOUBLE_EQ(b.omega_rps, 0.0);
  EXPECT_DOUBLE_EQ(b.v_mps, 0.5);
}

TEST(Dwa, UnknownCellsAreFreeUnlessConfigured) {
  EgoMaps m;
  std::fill(m.local.begin(), m.local.end(), kEgoUnknown);
  const DwaPlanner p = MakePlanner();
  DwaScratch s = MakeScratch(p);
  EXPECT_TRUE(p.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &s).admissible);
  DwaConfig c;
  c.unknown_is_obstacle = true;
  c.no_admissible = "stop";
  const DwaPlanner q = MakePlanner(c);
  DwaScratch t = MakeScratch(q);
  const DwaDecision d = q.Decide(m.local.data(), m.ped.data(), 3.0, 0.0, &t);
  EXPECT_FALSE(d.admissible);
  EXPECT_EQ(d.sample, -1);
  EXPECT_EQ(d.action[0], 0.0f);
  EXPECT_EQ(d.action[1], 0.0f);
}

// Random clutter: the fast kernel's clearances equal the oracle's, its choice is admissible
// whenever any arc is, and its cost is the oracle's minimum.
TEST(Dwa, MatchesTheBruteForceOracleAndNeverPicksACollidingArc) {
  const DwaPlanner p = MakePlanner();
  DwaScratch s = MakeScratch(p);
  int with_free = 0, without_free = 0;
  for (int trial = 0; trial < 24; ++trial) {
    Rng rng(5, uint64_t(trial));
    EgoMaps m;
    const int walls = 5 + int(rng.Below(60));
    for (int k = 0; k < walls; ++k) m.Occupy(rng.Uniform(-1.2, 1.2), rng.Uniform(-1.2, 1.2));
    if (trial % 2) m.PedDisc(rng.Uniform(-1, 1.5), rng.Uniform(-1, 1), 0.5);
    const double tx = rng.Uniform(-3, 3), ty = rng.Uniform(-3, 3);
    const DwaDecision d = p.Decide(m.local.data(), m.ped.data(), tx, ty, &s);
    double oracle_best = 1e9;
    for (int i = 0; i < p.num_samples(); ++i) {
      const double r = OracleClearance(p, m, i);
      if (r <= p.config().clearance_m) continue;
      double t[3];
      p.Terms(i, r, tx, ty, t);
      oracle_best = std::min(oracle_best, 0.4 * t[0] + 1.0 * t[1] + 0.1 * t[2]);
    }
    ASSERT_GE(d.sample, 0);
    const double r = OracleClearance(p, m, d.sample);
    EXPECT_NEAR(d.clearance_m, r, 1e-5);
    if (oracle_best < 1e9) {
      ++with_free;
      EXPECT_TRUE(d.admissible);
      EXPECT_GT(r, p.config().clearance_m);
      EXPECT_NEAR(d.cost, oracle_best, 1e-6);
    } else {
      ++without_free;
      EXPECT_FALSE(d.admissible);  // escape: the arc with the most clearance
    }
    EXPECT_LE(std::fabs(d.action[0]), 1.0f);
    EXPECT_LE(std::fabs(d.action[1]), 1.0f);
  }
  EXPECT_GT(with_free, 10);
}

// A small world: a 1.2 m wide wall between the start and the goal and a path around it (as a
// global planner would give); the ego map is rendered from the true world (no field of view),
// the target is the first path point 0.5 m ahead, and the robot moves with its motion model.
TEST(Dwa, DrivesToTheGoalInARoomAndAroundAWall) {
  for (bool wall : {false, true}) {
    const DwaPlanner p = MakePlanner();
    DwaScratch s = MakeScratch(p);
    auto is_wall = [&](double x, double y) {
      return wall && x >= 1.9 && x <= 2.1 && std::fabs(y) <= 0.6;
    };
    // The path: straight, or (1, 0) -> (2, 1.2) -> (3, 0) -> the goal, densified to 0.1 m.
    std::vector<std::pair<double, double>> corners = {{0, 0}, {4, 0}};
    if (wall) corners = {{0, 0}, {1, 0}, {2, 1.2}, {3, 0}, {4, 0}};
    std::vector<std::pair<double, double>> path;
    for (size_t k = 0; k + 1 < corners.size(); ++k)
      for (int i = 0; i < 20; ++i)
        path.emplace_back(corners[k].first + (corners[k + 1].first - corners[k].first) * i / 20,
                          corners[k].second + (corners[k + 1].second - corners[k].second) * i / 20);
    path.push_back(corners.back());
    double x = 0, y = 0, yaw = 0.3;
    const double gx = 4, gy = 0;
    EgoMaps m;
    int steps = 0, progress = 0;
    bool hit = false;
    for (; steps < 300 && std::hypot(gx - x, gy - y) > 0.3; ++steps) {
      const double c = std::cos(yaw), sn = std::sin(yaw);
      for (int r = 0; r < kN; ++r)
        for (int col = 0; col < kN; ++col) {
          const double ex = (col - kN / 2 + 0.5) * kRes, ey = (r - kN / 2 + 0.5) * kRes;
          m.local[r * kN + col] =
              is_wall(x + c * ex - sn * ey, y + sn * ex + c * ey) ? kEgoOccupied : kEgoFree;
        }
      while (progress + 1 < int(path.size()) &&
             std::hypot(path[progress].first - x, path[progress].second - y) < 0.5)
        ++progress;
      const double dx = path[progress].first - x, dy = path[progress].second - y;
      const DwaDecision d =
          p.Decide(m.local.data(), m.ped.data(), c * dx + sn * dy, -sn * dx + c * dy, &s);
      EXPECT_TRUE(d.admissible);
      yaw += d.omega_rps * 0.1;
      x += d.v_mps * 0.1 * std::cos(yaw);
      y += d.v_mps * 0.1 * std::sin(yaw);
      hit = hit || is_wall(x, y);
    }
    EXPECT_LE(std::hypot(gx - x, gy - y), 0.3) << (wall ? "with" : "without") << " the wall";
    EXPECT_FALSE(hit);
    EXPECT_LT(steps, wall ? 150 : 100);
  }
}

WorldConfig RolloutConfig(int peds, int threads) {
  WorldConfig c;
  c.env.seed = 3;
  c.env.threads = threads;
  c.crowd.peds_min = c.crowd.peds_max = peds;
  c.crowd.mode = "mixed";
  return c;
}

const std::vector<std::string> kMaps = {"proc:11:16", "proc:12:18"};

// DWA's threads only: the env's own thread independence is tested with the env.
std::vector<float> ActionTrace(int threads, int steps) {
  BatchEnv env(RolloutConfig(4, 1), 6, kMaps);
  DwaPlanner p(DwaConfig{}, env.config().robot, env.config().sensor);
  env.Reset();
  std::vector<float> trace;
  for (int t = 0; t < steps; ++t) {
    p.Act(env, threads);
    trace.insert(trace.end(), env.actions(), env.actions() + 2 * env.num_envs());
    env.Step();
  }
  return trace;
}

TEST(Dwa, DeterministicAndIndependentOfThreadCount) {
  const std::vector<float> one = ActionTrace(1, 80);
  EXPECT_EQ(one, ActionTrace(1, 80));
  EXPECT_EQ(one, ActionTrace(2, 80));
  int turning = 0;
  for (size_t k = 0; k < one.size(); ++k) {
    EXPECT_GE(one[k], -1.0f);
    EXPECT_LE(one[k], 1.0f);
    turning += k % 2 == 1 && one[k] != 0.0f;
  }
  EXPECT_GT(turning, 20);  // the trace is not trivial
}

// The factory's "dwa" is the DwaPlanner itself: the same actions over an episode's first steps.
TEST(Dwa, LocalPolicyFactory) {
  const WorldConfig c = RolloutConfig(4, 1);
  const auto policy = MakeLocalPolicy("dwa", c, DwaConfig{}, 1);
  EXPECT_EQ(policy->name(), "dwa");
  BatchEnv env(c, 6, kMaps);
  env.Reset();
  std::vector<float> trace;
  for (int t = 0; t < 80; ++t) {
    policy->Act(env, t);
    trace.insert(trace.end(), env.actions(), env.actions() + 2 * env.num_envs());
    env.Step();
  }
  EXPECT_EQ(trace, ActionTrace(1, 80));
}

// Every name that contains "dwa" reads the run's `dwa:` section, the recoveries around it too.
TEST(Dwa, TheFactoryHonoursTheDwaSectionInsideRecoveries) {
  const WorldConfig c = RolloutConfig(0, 1);
  auto first_actions = [&](const std::string& spec, const DwaConfig& dwa) {
    BatchEnv env(c, 4, kMaps);
    env.Reset();
    MakeLocalPolicy(spec, c, dwa, 1)->Act(env, 0);
    return std::vector<float>(env.actions(), env.actions() + 8);
  };
  DwaConfig slow;
  slow.max_speed_mps = 0.05;
  for (const std::string spec : {"dwa", "yield:dwa", "aside:dwa"}) {
    const std::vector<float> normal = first_actions(spec, DwaConfig{}),
                             capped = first_actions(spec, slow);
    EXPECT_NE(normal, capped) << spec;
    for (int e = 0; e < 4; ++e) {
      EXPECT_LE(std::abs(capped[2 * size_t(e)]), 0.05 / c.robot.max_speed_mps + 1e-6) << spec;
    }
  }
}

// Episodes on a generated plan without pedestrians, following the episode's waypoints.
TEST(Dwa, RolloutsOnAGeneratedPlanMostlySucceed) {
  WorldConfig c = RolloutConfig(0, 1);
  constexpr int kEpisodes = 10;
  BatchEnv env(c, kEpisodes, kMaps);
  env.set_auto_reset(false);
  env.Reset();
  const auto policy = MakeLocalPolicy("dwa", c, DwaConfig{}, 1);
  int ended = 0, success = 0, contacts = 0;
  for (int t = 0; ended < kEpisodes && t < c.episode.max_steps + 5; ++t) {
    policy->Act(env, t);
    env.Step();
    for (const EpisodeRecord& r : env.finished()) {
      ++ended;
      success += r.success;
      contacts += r.wall_contacts;
    }
  }
  EXPECT_EQ(ended, kEpisodes);
  EXPECT_GE(success, 7) << success << " of " << kEpisodes << " succeeded";
  RecordProperty("successes", success);
  RecordProperty("wall_contacts", contacts);
  std::printf("dwa rollout: %d of %d episodes succeeded, %d wall contacts\n", success, kEpisodes,
              contacts);
}

}  // namespace
}  // namespace socnav
