// The social force model (envs/sfm.h): each force against hand-computed values, two agents
// passing, no pedestrian into a wall on every iGibson map and a ROS map, determinism.
#include "envs/sfm.h"

#include <gtest/gtest.h>

#include <cmath>

#include "core/error.h"
#include "envs/batch_env.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

const SfmConfig kConfig;  // lambda 2, gamma 0.35, n 2, n' 3, tau 0.5
const SfmFactors kPy = SfmPresetFactors("pysocialforce");

TEST(Sfm, PresetsCarryTheirSourcesValues) {
  EXPECT_DOUBLE_EQ(SfmPresetFactors("pedsim").social, 2.1);
  EXPECT_DOUBLE_EQ(SfmPresetFactors("pedsim").obstacle_sigma_m, 0.8);
  EXPECT_DOUBLE_EQ(SfmPresetFactors("lightsfm").desired, 2.0);
  EXPECT_DOUBLE_EQ(SfmPresetFactors("lightsfm").obstacle_sigma_m, 0.2);
  EXPECT_DOUBLE_EQ(kPy.social, 5.1);
  EXPECT_THROW(SfmPresetFactors("helbing"), ConfigError);
}

TEST(Sfm, DesiredForceRelaxesToThePreferredVelocity) {
  // (v_pref - v) / tau = ((0.5, 0) - (0, 0.1)) / 0.5
  const Vec2 f = SfmDesiredForce(kConfig, kPy, {0, 0.1}, {0.5, 0});
  EXPECT_NEAR(f.x, 1.0, 1e-12);
  EXPECT_NEAR(f.y, -0.2, 1e-12);
}

TEST(Sfm, SocialForceHandComputed) {
  // j 1 m ahead, both still: e = (-1, 0) = t, theta 0, B = 0.35: -5.1 exp(-1/0.35) along x.
  Vec2 f = SfmSocialForce(kConfig, kPy, {0, 0}, {0, 0}, {1, 0}, {0, 0});
  EXPECT_NEAR(f.x, -0.292906, 1e-6);
  EXPECT_NEAR(f.y, 0.0, 1e-12);
  // j walking at i at 0.5 m/s: D = 2 (-0.5, 0) + e = (-2, 0), B = 0.7: -5.1 exp(-1/0.7).
  f = SfmSocialForce(kConfig, kPy, {0, 0}, {0, 0}, {1, 0}, {-0.5, 0});
  EXPECT_NEAR(f.x, -1.222220, 1e-6);
  // j crossing ahead toward +y: D = (-1, 1), theta = -pi/4, B = 0.35 sqrt 2; the angular term
  // turns i toward -y, behind j: 5.1 (0.034031 t + 0.072452 left(t)), t = (-1, 1) / sqrt 2.
  f = SfmSocialForce(kConfig, kPy, {0, 0}, {0, 0}, {1, 0}, {0, 0.5});
  EXPECT_NEAR(f.x, -0.384010, 1e-5);
  EXPECT_NEAR(f.y, -0.138556, 1e-5);
}

TEST(Sfm, ObstacleForceFromTheNearestPointOfASegment) {
  // 0.8 m above the middle of a wall along x, radius 0.5: 10 exp(-0.3 / 0.2), straight up.
  Vec2 f = SfmObstacleForce(kPy, {0, 0.8}, 0.5, {-1, 0}, {1, 0});
  EXPECT_NEAR(f.x, 0.0, 1e-12);
  EXPECT_NEAR(f.y, 2.231302, 1e-6);
  // Beyond the segment's end the end point is nearest: 1 m along x, 10 exp(-0.5 / 0.2).
  f = SfmObstacleForce(kPy, {2, 0}, 0.5, {-1, 0}, {1, 0});
  EXPECT_NEAR(f.x, 0.820850, 1e-6);
  EXPECT_NEAR(f.y, 0.0, 1e-12);
}

// Two SFM pedestrians walking at each other in open space, 5 cm off a common line (a perfectly
// symmetric encounter has no side to pass on).
TEST(Sfm, TwoAgentsHeadOnPassEachOther) {
  OrcaConfig orca;
  CrowdState state(1, 3);
  ObstacleSetTable table;
  state.obstacle_set[0] = table.Add(std::make_shared<ObstacleSet>(BuildObstacleSet({}, 1.5f)));
  state.SetAgent(orca, 0, 1, -4.0f, 0.0f);
  state.SetAgent(orca, 0, 2, 4.0f, 0.05f);
  double closest = 1e9;
  for (int t = 0; t < 250; ++t) {
    state.pref_vx[state.Slot(0, 1)] = 0.5f;   // toward +x
    state.pref_vx[state.Slot(0, 2)] = -0.5f;  // toward -x
    SfmComputeVelocities(kConfig, kPy, orca, table, state, 0, nullptr);
    OrcaCommit(orca, table, state, 0, 1);
    closest =
        std::min(closest, double(std::hypot(state.px[1] - state.px[2], state.py[1] - state.py[2])));
  }
  EXPECT_GT(state.px[1], 4.0);  // each got past the other's start
  EXPECT_LT(state.px[2], -4.0);
  EXPECT_GT(closest, 0.3);                              // without walking into each other
  EXPECT_GT(std::abs(state.py[1] - state.py[2]), 0.3);  // by stepping aside, not through
}

WorldConfig SfmWorld(const std::string& model, int threads) {
  WorldConfig c;
  c.env.seed = 11;
  c.env.threads = threads;
  c.crowd.model = model;
  c.crowd.peds_min = c.crowd.peds_max = 10;
  c.crowd.mode = "mixed";
  c.maps.dir = testing::IgibsonMapsDir().string();
  return c;
}

// Every pedestrian of a long run stays on free cells, on all 15 iGibson maps and Willow Garage
// (mix: in groups too).
TEST(Sfm, NoPedestrianEntersAWallCell) {
  ASSERT_FALSE(testing::IgibsonMapsDir().empty()) << "the iGibson maps are not in ../shared";
  std::vector<std::string> maps = {
      "Beechwood_0", "Beechwood_1", "Benevolence_0", "Benevolence_1", "Benevolence_2", "Ihlen_0",
      "Ihlen_1",     "Merom_0",     "Merom_1",       "Pomaria_0",     "Pomaria_1",     "Pomaria_2",
      "Rs",          "Wainscott_0", "Wainscott_1"};
  maps.push_back(std::string(SOCNAV_SOURCE_DIR) + "/../shared/maps/ros/willow/willow.yaml");
  for (const char* model : {"sfm", "mix"}) {
    WorldConfig c = SfmWorld(model, 2);
    c.sfm.preset = std::string(model) == "sfm" ? "pedsim" : "lightsfm";
    if (std::string(model) == "mix") {  // with groups, talking groups and waiting pedestrians
      c.crowd.group_lambda = 1.1;
      c.crowd.talk_share = 0.5;
      c.crowd.wait_share = 0.33;
    }
    BatchEnv env(c, int(maps.size()), maps);
    env.Reset();
    int checked = 0;
    for (int t = 0; t < 400; ++t) {
      for (int e = 0; e < env.num_envs(); ++e) env.actions()[2 * e] = env.actions()[2 * e + 1] = 0;
      env.Step();
      const CrowdState& crowd = env.crowd();
      for (int e = 0; e < env.num_envs(); ++e)
        for (int i = 1; i < crowd.capacity(); ++i) {
          const int k = crowd.Slot(e, i);
          if (!crowd.active[k] || !env.ped_uses_sfm(k)) continue;
          ASSERT_TRUE(env.map_of(e).grid.IsFreeAt(crowd.px[k], crowd.py[k]))
              << model << " " << env.map_of(e).grid.name << " step " << t;
          ++checked;
        }
    }
    EXPECT_GT(checked, 400 * 16 * (std::string(model) == "sfm" ? 9 : 3)) << model;
  }
}

std::vector<float> Positions(const WorldConfig& c, int envs) {
  BatchEnv env(c, envs, {"proc:3:16", "proc:4:18"});
  env.Reset();
  for (int t = 0; t < 200; ++t) {
    for (int e = 0; e < env.num_envs(); ++e)
      env.actions()[2 * e] = 0.3f, env.actions()[2 * e + 1] = 0.1f;
    env.Step();
  }
  std::vector<float> out;
  for (int e = 0; e < 2; ++e)
    for (int i = 0; i < env.crowd().capacity(); ++i) {
      out.push_back(env.crowd().px[env.crowd().Slot(e, i)]);
      out.push_back(env.crowd().py[env.crowd().Slot(e, i)]);
    }
  return out;
}
std::vector<float> Positions(const std::string& model, int threads, int envs) {
  return Positions(SfmWorld(model, threads), envs);
}

TEST(Sfm, DeterministicForAnyThreadCountAndBatchSize) {
  for (const char* model : {"sfm", "mix"}) {
    const auto one = Positions(model, 1, 4);
    EXPECT_EQ(one, Positions(model, 2, 4)) << model;
    EXPECT_EQ(one, Positions(model, 2, 7)) << model;   // env 0 and 1 alike in a larger batch
    EXPECT_NE(one, Positions("orca", 1, 4)) << model;  // and the model does matter
  }
}

// Groups (envs/groups.h), talking groups and waiting pedestrians, under each model.
TEST(Groups, DeterministicForAnyThreadCountAndBatchSize) {
  for (const char* model : {"orca", "sfm", "mix"}) {
    const auto with_groups = [&](int threads) {
      WorldConfig c = SfmWorld(model, threads);
      c.crowd.group_lambda = 1.1;
      c.crowd.talk_share = 0.5;
      c.crowd.wait_share = 0.33;
      return c;
    };
    const auto one = Positions(with_groups(1), 4);
    EXPECT_EQ(one, Positions(with_groups(2), 4)) << model;
    EXPECT_EQ(one, Positions(with_groups(2), 7)) << model;
    EXPECT_NE(one, Positions(model, 1, 4)) << model;  // and the groups do matter
  }
}

}  // namespace
}  // namespace socnav

namespace socnav {
namespace {

// The longest run of consecutive steps in which the single pedestrian of env 0 moved less than
// `still_m` a step.
int LongestStand(double wait_share, const std::string& model, double still_m) {
  WorldConfig c;
  c.env.seed = 5;
  c.crowd.model = model;
  c.crowd.mode = "uncoop";  // the robot is no agent: nothing but the wait stops the pedestrian
  c.crowd.peds_min = c.crowd.peds_max = 1;
  c.crowd.wait_share = wait_share;
  c.crowd.wait_min_s = c.crowd.wait_max_s = 5.0;
  c.episode.max_steps = 100000;
  BatchEnv env(c, 1, {"proc:2:14"});
  env.Reset();
  const int k = env.crowd().Slot(0, 1);
  int run = 0, longest = 0;
  float x = env.crowd().px[k], y = env.crowd().py[k];
  for (int t = 0; t < 1500; ++t) {
    env.actions()[0] = env.actions()[1] = 0;
    env.Step();
    const float nx = env.crowd().px[k], ny = env.crowd().py[k];
    run = std::hypot(nx - x, ny - y) < still_m ? run + 1 : 0;
    longest = std::max(longest, run);
    x = nx, y = ny;
  }
  return longest;
}

TEST(WaitingPedestrians, StandAtTheirGoalsForTheDrawnTime) {
  // ORCA stops at once; the social force model relaxes its speed to 0 over tau (0.5 s) and
  // walls still push a pedestrian that stands near them (here 5 s of standing read as 3.2 s
  // under 0.05 m/s), so its bound is looser.
  EXPECT_GE(LongestStand(1.0, "orca", 1e-4), 49);  // 5 s at 0.1 s, less the arrival step
  EXPECT_LE(LongestStand(1.0, "orca", 1e-4), 51);
  EXPECT_GE(LongestStand(1.0, "sfm", 0.005), 30);
  EXPECT_LE(LongestStand(1.0, "sfm", 0.005), 51);
  // Off (the protocol): no stand that long (a pedestrian held at a corner gets a new goal after
  // crowd.stuck_steps, 20, so shorter stops remain).
  EXPECT_LT(LongestStand(0.0, "orca", 1e-4), 25);
  EXPECT_LT(LongestStand(0.0, "sfm", 0.005), 25);
}

}  // namespace
}  // namespace socnav
