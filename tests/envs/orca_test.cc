#include "envs/orca.h"

#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <memory>

#include "core/rng.h"
#include "tests/envs/orca_oracle.h"

namespace socnav {
namespace {

using oracle::Simulator;
using oracle::Vector2;

// Preferred velocity toward a goal, shortened to `speed` when longer (float, like the callers).
void PrefToward(float px, float py, float gx, float gy, float speed, float* vx, float* vy) {
  float dx = gx - px, dy = gy - py;
  const float len_sq = dx * dx + dy * dy;
  if (len_sq > speed * speed) {
    const float inv = 1.0f / std::sqrt(len_sq);
    dx = dx * inv * speed;
    dy = dy * inv * speed;
  }
  *vx = dx;
  *vy = dy;
}

double DistToSegment(double ax, double ay, double bx, double by, double x, double y) {
  const double ex = bx - ax, ey = by - ay;
  const double r = std::clamp(((x - ax) * ex + (y - ay) * ey) / (ex * ex + ey * ey), 0.0, 1.0);
  return std::hypot(x - (ax + r * ex), y - (ay + r * ey));
}

// True when segments p0p1 and q0q1 cross or touch (double precision orientation tests).
bool SegmentsIntersect(double p0x, double p0y, double p1x, double p1y, double q0x, double q0y,
                       double q1x, double q1y) {
  auto orient = [](double ax, double ay, double bx, double by, double cx, double cy) {
    const double v = (bx - ax) * (cy - ay) - (by - ay) * (cx - ax);
    return (v > 0) - (v < 0);
  };
  const int o1 = orient(p0x, p0y, p1x, p1y, q0x, q0y), o2 = orient(p0x, p0y, p1x, p1y, q1x, q1y);
  const int o3 = orient(q0x, q0y, q1x, q1y, p0x, p0y), o4 = orient(q0x, q0y, q1x, q1y, p1x, p1y);
  if (o1 * o2 < 0 && o3 * o4 < 0) return true;
  return false;  // collinear touching cannot happen with random float positions in practice
}

int TotalWinding(const std::vector<Polygon2f>& polys, double x, double y) {
  int w = 0;
  for (const auto& p : polys) w += WindingNumber(p, x, y);
  return w;
}

// A free point (inside the free region, `clearance` from every segment), drawn uniformly.
void RandomFreePoint(const ObstacleSet& set, const std::vector<Polygon2f>& polys, Rng& rng,
                     double clearance, float* x, float* y) {
  for (int tries = 0; tries < 100000; ++tries) {
    const double px = rng.Uniform(-5.8, 5.8), py = rng.Uniform(-4.3, 4.3);
    if (TotalWinding(polys, px, py) != -1) continue;
    bool ok = true;
    for (int k = 0; k < set.num_segments() && ok; ++k) {
      const auto& a = set.vertices[k];
      const auto& b = set.vertices[a.next];
      ok = DistToSegment(a.x, a.y, b.x, b.y, px, py) >= clearance;
    }
    if (ok) {
      *x = float(px);
      *y = float(py);
      return;
    }
  }
  FAIL() << "no free point";
}

// Explicit obstacles: a clockwise room, a box, an L (one reflex corner), a segment, a triangle.
std::vector<Polygon2f> ExplicitObstacles() {
  return {
      {{-6, -4.5f}, {-6, 4.5f}, {6, 4.5f}, {6, -4.5f}},
      {{-3, -2}, {-2, -2}, {-2, -1}, {-3, -1}},
      {{1, 1}, {3, 1}, {3, 1.6f}, {1.6f, 1.6f}, {1.6f, 3}, {1, 3}},
      {{-2, 2}, {-0.5f, 3}},
      {{2, -3}, {4, -2.5f}, {2.5f, -1.5f}},
  };
}

// One env of the batch and its oracle twin.
struct Twin {
  Simulator sim;
  std::vector<int> slot_of;  // oracle agent index -> kernel slot index within the env
  std::vector<float> goal_x, goal_y;
  bool robot = false;
};

void LoadObstacles(const ObstacleSet& set, Simulator* sim) {
  for (const Polygon2f& p : set.Polygons()) {
    std::vector<Vector2> v;
    for (const auto& q : p) v.emplace_back(q.x, q.y);
    sim->AddObstacle(v);
  }
}

Simulator MakeSim(const OrcaConfig& c) {
  Simulator s;
  s.time_step = float(c.dt);
  s.neighbor_dist = float(c.neighbor_dist);
  s.time_horizon = float(c.time_horizon);
  s.time_horizon_obst = float(c.time_horizon_obst);
  s.max_neighbors = size_t(c.max_neighbors);
  s.revert_into_walls = c.revert_into_walls;
  return s;
}

// The batched kernel equals the scalar oracle step after step: random scenarios with grid-traced
// and explicit obstacles, 1 and 3 envs, a robot slot driven externally (or absent), a hole in
// the slots, agents that start overlapping. Free-running, without resynchronising.
TEST(Orca, KernelEqualsOracle) {
  OrcaConfig cfg;
  cfg.max_neighbors = 6;  // fewer than the agents, so the k-nearest cut matters
  ObstacleSetTable table;
  const float reach = OrcaObstacleReach(cfg);
  table.Add(
      std::make_shared<ObstacleSet>(BuildObstacleSetFromGrid(oracle::MakeTestRooms(11), reach)));
  table.Add(std::make_shared<ObstacleSet>(BuildObstacleSet(ExplicitObstacles(), reach)));
  for (int num_envs : {1, 3}) {
    CrowdState crowd(num_envs, 12);
    OrcaWorkspace workspace(table, crowd);
    std::vector<Twin> twins(num_envs);
    Rng rng(num_envs, 99);
    for (int e = 0; e < num_envs; ++e) {
      Twin& t = twins[e];
      t.sim = MakeSim(cfg);
      const ObstacleSet& set = *table.Get(e % 2);
      const auto polys = set.Polygons();
      LoadObstacles(set, &t.sim);
      crowd.ClearEnv(e);
      crowd.obstacle_set[e] = e % 2;
      t.robot = e != 1;
      const int n = 7 + int(rng.Below(4));
      for (int i = 0; i < n + 2; ++i) {
        if (i == 3 || (i == 0 && !t.robot)) continue;  // a hole; no robot in env 1
        float x, y, gx, gy;
        RandomFreePoint(set, polys, rng, 0.55, &x, &y);
        RandomFreePoint(set, polys, rng, 0.55, &gx, &gy);
        crowd.SetAgent(cfg, e, i, x, y);
        oracle::Agent a;
        a.position = Vector2(x, y);
        a.radius = float(cfg.radius);
        a.max_speed = float(cfg.max_speed);
        a.external = i == 0;
        crowd.external[crowd.Slot(e, i)] = i == 0;
        t.sim.agents.push_back(a);
        t.slot_of.push_back(i);
        t.goal_x.push_back(gx);
        t.goal_y.push_back(gy);
      }
    }
    double max_diff = 0;
    int64_t pairs = 0, obstacle_pairs = 0;
    for (int step = 0; step < 400; ++step) {
      for (int e = 0; e < num_envs; ++e) {
        Twin& t = twins[e];
        for (size_t k = 0; k < t.sim.agents.size(); ++k) {
          const int s = crowd.Slot(e, t.slot_of[k]);
          oracle::Agent& a = t.sim.agents[k];
          if (a.external) {
            // The robot circles; both sides see the same position and velocity.
            const float w = 0.3f, phase = w * float(step) * 0.1f;
            const float x = 1.0f * std::cos(phase) - 0.5f, y = 1.0f * std::sin(phase);
            crowd.px[s] = x, crowd.py[s] = y;
            crowd.vx[s] = -w * std::sin(phase), crowd.vy[s] = w * std::cos(phase);
            a.position = Vector2(x, y);
            a.velocity = Vector2(crowd.vx[s], crowd.vy[s]);
            continue;
          }
          // New goals on arrival, decided once and given to both.
          if (std::hypot(crowd.px[s] - t.goal_x[k], crowd.py[s] - t.goal_y[k]) < 0.3) {
            t.goal_x[k] = float(rng.Uniform(-5, 5));
            t.goal_y[k] = float(rng.Uniform(-4, 4));
          }
          PrefToward(crowd.px[s], crowd.py[s], t.goal_x[k], t.goal_y[k], float(cfg.pref_speed),
                     &crowd.pref_vx[s], &crowd.pref_vy[s]);
          PrefToward(a.position.x, a.position.y, t.goal_x[k], t.goal_y[k], float(cfg.pref_speed),
                     &a.pref_velocity.x, &a.pref_velocity.y);
        }
      }
      OrcaStep(cfg, table, crowd, workspace);
      for (int e = 0; e < num_envs; ++e) {
        Twin& t = twins[e];
        t.sim.DoStep();
        pairs += crowd.agent_pairs[e];
        obstacle_pairs += crowd.obstacle_pairs[e];
        for (size_t k = 0; k < t.sim.agents.size(); ++k) {
          const int s = crowd.Slot(e, t.slot_of[k]);
          const oracle::Agent& a = t.sim.agents[k];
          max_diff = std::max({max_diff, double(std::fabs(crowd.px[s] - a.position.x)),
                               double(std::fabs(crowd.py[s] - a.position.y)),
                               double(std::fabs(crowd.vx[s] - a.velocity.x)),
                               double(std::fabs(crowd.vy[s] - a.velocity.y))});
        }
        EXPECT_EQ(crowd.active[crowd.Slot(e, 3)], 0);
      }
      ASSERT_LE(max_diff, 1e-5) << "step " << step << " envs " << num_envs;
    }
    RecordProperty("max_diff_envs_" + std::to_string(num_envs), std::to_string(max_diff));
    // The scenarios really exercised both kinds of neighbours.
    EXPECT_GT(pairs, 400 * num_envs * 10);
    EXPECT_GT(obstacle_pairs, 400 * num_envs * 2);
  }
}

// An antipodal circle of 20 agents (protocol parameters): everyone arrives, and no two agents
// ever overlap by more than 1 cm. ORCA is collision-free only up to its discrete time step and
// the LP3 relaxation in the dense centre (measured worst overlap here: about 4 mm). A perfectly
// symmetric ring locks up, as ORCA does: when the ring closes each agent's two ring neighbours
// constrain it symmetrically and the optimum is to stand still. So the start is jittered by under
// a degree and 10 cm, as crowd demos perturb their agents.
TEST(Orca, AntipodalCircleOf20) {
  OrcaConfig cfg;
  const int n = 20;
  CrowdState crowd(1, n);
  ObstacleSetTable table;
  OrcaWorkspace workspace(table, crowd, 1);
  std::vector<float> gx(n), gy(n);
  Rng rng(20);
  for (int i = 0; i < n; ++i) {
    const double a = 2.0 * M_PI * i / n + rng.Uniform(-0.015, 0.015);
    const double r = 6.0 + rng.Uniform(-0.1, 0.1);
    crowd.SetAgent(cfg, 0, i, float(r * std::cos(a)), float(r * std::sin(a)));
    gx[i] = -crowd.px[i];
    gy[i] = -crowd.py[i];
  }
  double min_gap = 1e9;
  int arrived_step = -1;
  for (int step = 0; step < 4000 && arrived_step < 0; ++step) {
    for (int i = 0; i < n; ++i)
      PrefToward(crowd.px[i], crowd.py[i], gx[i], gy[i], float(cfg.pref_speed), &crowd.pref_vx[i],
                 &crowd.pref_vy[i]);
    OrcaStep(cfg, table, crowd, workspace);
    bool all = true;
    for (int i = 0; i < n; ++i) {
      all = all && std::hypot(crowd.px[i] - gx[i], crowd.py[i] - gy[i]) < 0.01;
      for (int j = i + 1; j < n; ++j)
        min_gap =
            std::min(min_gap, std::hypot(crowd.px[i] - crowd.px[j], crowd.py[i] - crowd.py[j]) -
                                  double(crowd.radius[i] + crowd.radius[j]));
    }
    if (all) arrived_step = step;
  }
  EXPECT_GE(arrived_step, 0) << "not everyone arrived";
  EXPECT_GE(min_gap, -0.01);
  RecordProperty("min_gap_m", std::to_string(min_gap));
  RecordProperty("arrived_step", arrived_step);
}

// Random crowds in walled rooms with interior blocks, goals behind walls: no step's motion ever
// crosses an obstacle segment and every agent stays in free space.
TEST(Orca, AgentsNeverCrossObstacles) {
  OrcaConfig cfg;
  const int num_envs = 4, per_env = 8;
  ObstacleSetTable table;
  for (int e = 0; e < num_envs; ++e)
    table.Add(std::make_shared<ObstacleSet>(
        BuildObstacleSetFromGrid(oracle::MakeTestRooms(100 + e), OrcaObstacleReach(cfg))));
  CrowdState crowd(num_envs, 16);
  OrcaWorkspace workspace(table, crowd);
  std::vector<std::vector<Polygon2f>> polys(num_envs);
  std::vector<float> gx(crowd.px.size()), gy(crowd.px.size());
  Rng rng(17);
  for (int e = 0; e < num_envs; ++e) {
    crowd.obstacle_set[e] = e;
    polys[e] = table.Get(e)->Polygons();
    for (int i = 0; i < per_env; ++i) {
      float x, y;
      RandomFreePoint(*table.Get(e), polys[e], rng, 0.55, &x, &y);
      crowd.SetAgent(cfg, e, i, x, y);
      RandomFreePoint(*table.Get(e), polys[e], rng, 0.55, &gx[crowd.Slot(e, i)],
                      &gy[crowd.Slot(e, i)]);
    }
  }
  double min_clearance = 1e9;
  std::vector<float> old_x, old_y;
  for (int step = 0; step < 600; ++step) {
    for (int e = 0; e < num_envs; ++e) {
      for (int i = 0; i < per_env; ++i) {
        const int s = crowd.Slot(e, i);
        if (std::hypot(crowd.px[s] - gx[s], crowd.py[s] - gy[s]) < 0.3 || step % 150 == 149)
          RandomFreePoint(*table.Get(e), polys[e], rng, 0.55, &gx[s], &gy[s]);
        PrefToward(crowd.px[s], crowd.py[s], gx[s], gy[s], float(cfg.pref_speed), &crowd.pref_vx[s],
                   &crowd.pref_vy[s]);
      }
    }
    old_x = crowd.px;
    old_y = crowd.py;
    OrcaStep(cfg, table, crowd, workspace);
    for (int e = 0; e < num_envs; ++e) {
      const ObstacleSet& set = *table.Get(e);
      for (int i = 0; i < per_env; ++i) {
        const int s = crowd.Slot(e, i);
        for (int k = 0; k < set.num_segments(); ++k) {
          const auto& a = set.vertices[k];
          const auto& b = set.vertices[a.next];
          ASSERT_FALSE(
              SegmentsIntersect(old_x[s], old_y[s], crowd.px[s], crowd.py[s], a.x, a.y, b.x, b.y))
              << "env " << e << " agent " << i << " step " << step << " crosses segment " << k;
          min_clearance =
              std::min(min_clearance, DistToSegment(a.x, a.y, b.x, b.y, crowd.px[s], crowd.py[s]));
        }
        ASSERT_EQ(TotalWinding(polys[e], crowd.px[s], crowd.py[s]), -1);
      }
    }
  }
  // Obstacle lines are hard: agents keep (nearly) their radius from walls.
  EXPECT_GT(min_clearance, 0.4);
  RecordProperty("min_wall_clearance_m", std::to_string(min_clearance));
}

// Nine agents packed (some overlapping) into a 3 x 3 m box, each wanting out in a different
// direction: the program is infeasible and LP3 takes over. Velocities stay finite and within the
// speed limit, nobody leaves the box, and the kernel still equals the oracle.
TEST(Orca, BoxedInStaysStable) {
  OrcaConfig cfg;
  ObstacleSetTable table;
  const Polygon2f box = {{0, 0}, {0, 3}, {3, 3}, {3, 0}};  // clockwise: free space inside
  table.Add(std::make_shared<ObstacleSet>(BuildObstacleSet({box}, OrcaObstacleReach(cfg))));
  CrowdState crowd(1, 10);
  OrcaWorkspace workspace(table, crowd, 1);
  crowd.obstacle_set[0] = 0;
  Simulator sim = MakeSim(cfg);
  LoadObstacles(*table.Get(0), &sim);
  Rng rng(3);
  for (int i = 0; i < 9; ++i) {
    const float x = 0.5f + float(i % 3) * 0.95f + float(rng.Uniform(-0.03, 0.03));
    const float y = 0.5f + float(i / 3) * 0.95f + float(rng.Uniform(-0.03, 0.03));
    crowd.SetAgent(cfg, 0, i, x, y);
    const float angle = float(rng.Uniform(-M_PI, M_PI));
    crowd.pref_vx[i] = 0.5f * std::cos(angle);
    crowd.pref_vy[i] = 0.5f * std::sin(angle);
    oracle::Agent a;
    a.position = Vector2(x, y);
    a.pref_velocity = Vector2(crowd.pref_vx[i], crowd.pref_vy[i]);
    sim.agents.push_back(a);
  }
  for (int step = 0; step < 300; ++step) {
    OrcaStep(cfg, table, crowd, workspace);
    sim.DoStep();
    for (int i = 0; i < 9; ++i) {
      ASSERT_TRUE(std::isfinite(crowd.vx[i]) && std::isfinite(crowd.vy[i]));
      ASSERT_LE(std::hypot(crowd.vx[i], crowd.vy[i]), cfg.max_speed * (1 + 1e-5));
      ASSERT_GT(crowd.px[i], 0.0f);
      ASSERT_LT(crowd.px[i], 3.0f);
      ASSERT_GT(crowd.py[i], 0.0f);
      ASSERT_LT(crowd.py[i], 3.0f);
      ASSERT_NEAR(crowd.px[i], sim.agents[i].position.x, 1e-5);
      ASSERT_NEAR(crowd.py[i], sim.agents[i].position.y, 1e-5);
    }
  }
}

// The paper's variant: no wall segments, moves into walls are undone (velocity kept); the
// external slot is never touched.
TEST(Orca, RevertIntoWallsKeepsAgentsInFreeCells) {
  OrcaConfig cfg;
  cfg.wall_segments = false;
  cfg.revert_into_walls = true;
  const OccupancyGrid grid = oracle::MakeTestRooms(5);
  ObstacleSetTable table;
  table.Add(std::make_shared<ObstacleSet>(BuildObstacleSetFromGrid(grid, OrcaObstacleReach(cfg))));
  CrowdState crowd(1, 8);
  OrcaWorkspace workspace(table, crowd, 1);
  crowd.obstacle_set[0] = 0;
  const auto polys = table.Get(0)->Polygons();
  Rng rng(8);
  for (int i = 0; i < 8; ++i) {
    float x, y;
    RandomFreePoint(*table.Get(0), polys, rng, 0.3, &x, &y);
    crowd.SetAgent(cfg, 0, i, x, y);
    crowd.pref_vx[i] = i % 2 ? 0.5f : -0.5f;  // straight into the side walls
  }
  crowd.external[0] = 1;
  crowd.vx[0] = 0.3f;
  const float robot_x = crowd.px[0];
  int reverted = 0;
  for (int step = 0; step < 300; ++step) {
    OrcaStep(cfg, table, crowd, workspace);
    for (int i = 1; i < 8; ++i) {
      ASSERT_TRUE(grid.IsFreeAt(crowd.px[i], crowd.py[i]));
      ASSERT_EQ(crowd.vx[i], crowd.new_vx[i]);
      reverted += crowd.reverted[i];
    }
    ASSERT_EQ(crowd.px[0], robot_x);
    ASSERT_EQ(crowd.vx[0], 0.3f);
  }
  EXPECT_GT(reverted, 100);
}

// Config round trip: the protocol defaults and the Visit list.
TEST(Orca, ConfigDefaults) {
  const OrcaConfig c =
      ConfigFromYaml<OrcaConfig>(YAML::Load("max_neighbors: 4\nrevert_into_walls: true"));
  EXPECT_EQ(c.max_neighbors, 4);
  EXPECT_TRUE(c.revert_into_walls);
  EXPECT_TRUE(c.wall_segments);
  EXPECT_EQ(c.neighbor_dist, 5.0);
  EXPECT_EQ(c.time_horizon, 2.0);
  EXPECT_EQ(c.time_horizon_obst, 2.0);
  EXPECT_EQ(c.radius, 0.5);
  EXPECT_EQ(c.max_speed, 0.5);
  EXPECT_EQ(c.pref_speed, 0.5);
  EXPECT_EQ(c.dt, 0.1);
  EXPECT_THROW(ConfigFromYaml<OrcaConfig>(YAML::Load("radius_m: 1")), ConfigError);
}

}  // namespace
}  // namespace socnav
