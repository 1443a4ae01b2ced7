// Walking groups (envs/groups.h): the group forces against hand-computed values, the formation,
// group sizes, and in the batched env: members spawn near their leader, walk together under
// both models, talking groups stand, and bad configs are refused. Determinism with groups:
// tests/envs/sfm_test.cc.
#include "envs/groups.h"

#include <gtest/gtest.h>

#include <cmath>
#include <map>

#include "core/error.h"
#include "envs/batch_env.h"
#include "envs/sfm.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

constexpr double kPi = 3.14159265358979323846;
const SfmFactors kPy = SfmPresetFactors("pysocialforce");  // gaze 4, coherence 3, repulsion 1

TEST(GroupForces, PresetsCarryTheirSourcesValues) {
  EXPECT_DOUBLE_EQ(SfmPresetFactors("pedsim").group_gaze, 3.0);
  EXPECT_DOUBLE_EQ(SfmPresetFactors("lightsfm").group_coherence, 2.0);
  EXPECT_DOUBLE_EQ(kPy.group_gaze, 4.0);
  EXPECT_DOUBLE_EQ(kPy.group_coherence, 3.0);
  EXPECT_DOUBLE_EQ(kPy.group_repulsion, 1.0);
}

TEST(GroupForces, GazeSlowsAMemberThatMustTurnItsHeadToSeeTheGroup) {
  const Vec2 p{0, 0}, v{0.5, 0};
  // Abreast (the centre 90 degrees to the side): within the field of view, no force.
  const Vec2 abreast = SfmGroupGazeForce(kPy, p, v, {0, 1});
  EXPECT_NEAR(abreast.x, 0, 1e-12);
  EXPECT_NEAR(abreast.y, 0, 1e-12);
  // The centre behind at 135 degrees: a turn of 45 degrees, -4 * (pi / 4) * v.
  const Vec2 back = SfmGroupGazeForce(kPy, p, v, {-1, 1});
  EXPECT_NEAR(back.x, -4 * (kPi / 4) * 0.5, 1e-9);
  EXPECT_NEAR(back.y, 0, 1e-12);
  // Straight behind: 90 degrees, -4 * (pi / 2) * v.
  EXPECT_NEAR(SfmGroupGazeForce(kPy, p, v, {-2, 0}).x, -kPi, 1e-9);
  // Standing still: nothing.
  EXPECT_EQ(SfmGroupGazeForce(kPy, p, {0, 0}, {-2, 0}).x, 0);
}

TEST(GroupForces, CoherencePullsOnlyBeyondHalfTheGroupSize) {
  // A group of 3: the threshold is (3 - 1) / 2 = 1 m.
  const Vec2 near = SfmGroupCoherenceForce(kPy, {0, 0}, {0.9, 0}, 3);
  EXPECT_EQ(near.x, 0);
  const Vec2 far = SfmGroupCoherenceForce(kPy, {0, 0}, {3, 4}, 3);
  EXPECT_NEAR(far.x, 3 * 0.6, 1e-12);
  EXPECT_NEAR(far.y, 3 * 0.8, 1e-12);
}

TEST(GroupForces, RepulsionPushesApartMembersThatAlmostTouch) {
  // Radii 0.5 and 0.5: the threshold is 1.05 m between centres.
  const Vec2 close = SfmGroupRepulsionForce(kPy, {0, 0}, 0.5, {1.0, 0}, 0.5);
  EXPECT_NEAR(close.x, -1.0, 1e-12);
  EXPECT_NEAR(close.y, 0, 1e-12);
  EXPECT_EQ(SfmGroupRepulsionForce(kPy, {0, 0}, 0.5, {1.1, 0}, 0.5).x, 0);
}

TEST(Formation, MembersWalkAbreastAndTheOneAheadWaits) {
  const Vec2 c{0, 0}, e{1, 0};
  const double spacing = FormationSpacing(0.5);  // 1.1 m
  // Rank 0 of 2 holds the right-hand place, 0.55 m right of the centre's line; its target runs
  // 0.5 + 0.55 m ahead of the centre: full speed straight on.
  const Vec2 on_place = FormationVelocity({0, -0.55}, c, e, 0, 2, spacing, 0.5);
  EXPECT_NEAR(on_place.x, 0.5, 1e-12);
  EXPECT_NEAR(on_place.y, 0, 1e-12);
  // 0.55 m ahead, as the front of a file of two is: still full speed.
  EXPECT_NEAR(FormationVelocity({0.55, -0.55}, c, e, 0, 2, spacing, 0.5).x, 0.5, 1e-12);
  // 0.8 m ahead: slows to 0.25 m/s; 1.05 m ahead: waits for the group.
  EXPECT_NEAR(FormationVelocity({0.8, -0.55}, c, e, 0, 2, spacing, 0.5).x, 0.25, 1e-12);
  const Vec2 ahead = FormationVelocity({1.05, -0.55}, c, e, 0, 2, spacing, 0.5);
  EXPECT_NEAR(std::hypot(ahead.x, ahead.y), 0, 1e-12);
  // Never faster than the speed.
  const Vec2 behind = FormationVelocity({-3, 2}, c, e, 1, 2, spacing, 0.5);
  EXPECT_NEAR(std::hypot(behind.x, behind.y), 0.5, 1e-12);
}

TEST(Formation, RankCountsTheMembersFurtherRight) {
  OrcaConfig orca;
  CrowdState state(1, 4);
  for (int i = 1; i < 4; ++i) state.SetAgent(orca, 0, i, 0.0f, float(2 - i));  // y 1, 0, -1
  const int8_t group[4] = {-1, 1, 1, 1};
  // Walking +x, right is -y: slot 3 (y -1) is rightmost.
  EXPECT_EQ(FormationRank(state, 0, group, 3, {0, 0}, {1, 0}), 0);
  EXPECT_EQ(FormationRank(state, 0, group, 2, {0, 0}, {1, 0}), 1);
  EXPECT_EQ(FormationRank(state, 0, group, 1, {0, 0}, {1, 0}), 2);
  // Walking -x turns it round.
  EXPECT_EQ(FormationRank(state, 0, group, 1, {0, 0}, {-1, 0}), 0);
  GroupCentres centres;
  ComputeGroupCentres(state, 0, group, &centres);
  EXPECT_EQ(centres.size[1], 3);
  EXPECT_FLOAT_EQ(centres.y[1], 0.0f);
}

TEST(Formation, ATalkingGroupGathersOnARing) {
  // Three members 1.1 m apart: ring radius max(0.55, 3.3 / 2 pi) = 0.55 m. From 2 m out, toward
  // the ring at most half the speed.
  const Vec2 v = TalkVelocity({2, 0}, {0, 0}, 0, 3, 1.1, 0.5);
  EXPECT_NEAR(v.x, -0.25, 1e-12);
  EXPECT_NEAR(TalkVelocity({0.55, 0}, {0, 0}, 0, 3, 1.1, 0.5).x, 0, 1e-12);
}

TEST(GroupSize, OnePlusPoissonCappedByTheMaximumAndThePedestriansLeft) {
  Rng rng(3);
  double sum = 0;
  const int n = 20000;
  std::map<int, int> seen;
  for (int k = 0; k < n; ++k) {
    const int size = DrawGroupSize(rng, 1.1, 100, 100);
    sum += size;
    ++seen[size];
  }
  EXPECT_NEAR(sum / n, 2.1, 0.05);                         // 1 + lambda
  EXPECT_NEAR(double(seen[1]) / n, std::exp(-1.1), 0.01);  // P(Poisson = 0)
  for (int k = 0; k < 200; ++k) {
    EXPECT_LE(DrawGroupSize(rng, 3.0, 4, 100), 4);
    EXPECT_LE(DrawGroupSize(rng, 3.0, 4, 2), 2);
    EXPECT_EQ(DrawGroupSize(rng, 0.0, 4, 100), 1);
  }
}

WorldConfig GroupWorld(const std::string& model, double lambda, int peds) {
  WorldConfig c;
  c.env.seed = 21;
  c.crowd.model = model;
  c.crowd.mode = "uncoop";  // nothing but the crowd moves the crowd
  c.crowd.peds_min = c.crowd.peds_max = peds;
  c.crowd.group_lambda = lambda;
  c.crowd.group_max = 3;
  c.episode.max_steps = 100000;
  c.maps.dir = testing::IgibsonMapsDir().string();
  return c;
}

void StandStill(BatchEnv& env) {
  for (int e = 0; e < env.num_envs(); ++e) env.actions()[2 * e] = env.actions()[2 * e + 1] = 0;
  env.Step();
}

TEST(Groups, MembersSpawnNearTheirLeaderAndFollowIt) {
  BatchEnv env(GroupWorld("orca", 1.5, 8), 6, {"proc:3:16", "proc:4:18"});
  env.Reset();
  const CrowdState& crowd = env.crowd();
  int members = 0, leaders = 0;
  for (int e = 0; e < env.num_envs(); ++e)
    for (int i = 1; i <= 8; ++i) {
      const int k = crowd.Slot(e, i), leader = env.ped_group(k);
      if (leader < 0) continue;
      ASSERT_LE(leader, i);
      ASSERT_EQ(env.ped_group(crowd.Slot(e, leader)), leader);  // a leader leads itself
      if (leader == i) {
        ++leaders;
        continue;
      }
      ++members;
      const int l = crowd.Slot(e, leader);
      EXPECT_LE(std::hypot(crowd.px[k] - crowd.px[l], crowd.py[k] - crowd.py[l]),
                2 * FormationSpacing(0.5) + 0.2);
    }
  EXPECT_GT(leaders, 6);
  EXPECT_GT(members, leaders);  // 1 + Poisson(1.5), at most 3: most groups have 2 or 3
  // Off (the protocol): nobody is in a group.
  BatchEnv alone(GroupWorld("orca", 0.0, 8), 2, {"proc:3:16"});
  alone.Reset();
  for (int i = 0; i < alone.crowd().capacity(); ++i) EXPECT_EQ(alone.ped_group(i), -1);
}

// The largest distance of a member from its group's centre at each step, over a long walk on
// an iGibson house, and how far a pedestrian walked on average.
struct GroupWalk {
  double worst_spread = 0, p95_spread = 0, walked_m = 0;
};
GroupWalk Walk(const std::string& model, double lambda, const std::string& map) {
  BatchEnv env(GroupWorld(model, lambda, 6), 1, {map});
  env.Reset();
  const CrowdState& crowd = env.crowd();
  // Who is with whom: the groups of a grouped run (with lambda 0, applied to pedestrians who
  // all walk alone, for comparison).
  std::vector<int> leader(7, -1);
  BatchEnv grouped(GroupWorld(model, 1.5, 6), 1, {map});
  grouped.Reset();
  for (int i = 1; i <= 6; ++i) leader[size_t(i)] = grouped.ped_group(grouped.crowd().Slot(0, i));
  GroupWalk w;
  std::vector<double> spreads;
  for (int t = 0; t < 1200; ++t) {
    std::vector<float> x0(crowd.px.begin(), crowd.px.begin() + 7),
        y0(crowd.py.begin(), crowd.py.begin() + 7);
    StandStill(env);
    for (int i = 1; i <= 6; ++i)
      w.walked_m +=
          std::hypot(crowd.px[size_t(i)] - x0[size_t(i)], crowd.py[size_t(i)] - y0[size_t(i)]) / 6;
    std::map<int, std::pair<double, double>> sum;
    std::map<int, int> count;
    for (int i = 1; i <= 6; ++i) {
      if (leader[size_t(i)] < 0) continue;
      auto& s = sum[leader[size_t(i)]];
      s.first += crowd.px[size_t(i)], s.second += crowd.py[size_t(i)];
      ++count[leader[size_t(i)]];
    }
    double spread = 0;
    for (int i = 1; i <= 6; ++i) {
      const int l = leader[size_t(i)];
      if (l < 0 || count[l] < 2) continue;
      const double cx = sum[l].first / count[l], cy = sum[l].second / count[l];
      spread = std::max(spread, std::hypot(crowd.px[size_t(i)] - cx, crowd.py[size_t(i)] - cy));
    }
    spreads.push_back(spread);
  }
  std::sort(spreads.begin(), spreads.end());
  w.worst_spread = spreads.back();
  w.p95_spread = spreads[spreads.size() * 95 / 100];
  return w;
}

TEST(Groups, KeepTogetherWhileTheyWalkUnderBothModels) {
  ASSERT_FALSE(testing::IgibsonMapsDir().empty()) << "the iGibson maps are not in ../shared";
  for (const char* model : {"orca", "sfm"}) {
    for (const char* map : {"Merom_0", "Wainscott_1"}) {
      const GroupWalk together = Walk(model, 1.5, map);
      const GroupWalk apart = Walk(model, 0.0, map);  // the same pedestrians, each alone
      EXPECT_GT(together.walked_m, 0.5 * apart.walked_m) << model << " " << map;  // they walk
      EXPECT_LT(together.p95_spread, 3.0) << model << " " << map;
      EXPECT_LT(together.worst_spread, 5.0) << model << " " << map;
      EXPECT_GT(apart.p95_spread, 2 * together.p95_spread) << model << " " << map;
    }
  }
}

// The longest run of steps in which the centre of env 0's first group moved under 5 mm a step.
int LongestGroupStand(const std::string& model, double talk_share) {
  WorldConfig c = GroupWorld(model, 20.0, 3);  // one group of 3
  c.crowd.talk_share = talk_share;
  c.crowd.wait_min_s = c.crowd.wait_max_s = 6.0;
  BatchEnv env(c, 1, {"proc:2:14"});
  env.Reset();
  const CrowdState& crowd = env.crowd();
  EXPECT_EQ(env.ped_group(3), 1);
  const auto centre = [&] {
    return std::make_pair((crowd.px[1] + crowd.px[2] + crowd.px[3]) / 3.0,
                          (crowd.py[1] + crowd.py[2] + crowd.py[3]) / 3.0);
  };
  auto at = centre();
  int run = 0, longest = 0;
  for (int t = 0; t < 2000; ++t) {
    StandStill(env);
    const auto now = centre();
    run = std::hypot(now.first - at.first, now.second - at.second) < 0.005 ? run + 1 : 0;
    longest = std::max(longest, run);
    at = now;
  }
  return longest;
}

TEST(Groups, TalkingGroupsStandAtTheirGoals) {
  for (const char* model : {"orca", "sfm"}) {
    EXPECT_GE(LongestGroupStand(model, 1.0), 30) << model;  // 6 s drawn; gathering takes some
    EXPECT_LT(LongestGroupStand(model, 0.0), 25) << model;
  }
}

TEST(Groups, TalkingWithoutGroupsIsRefused) {
  WorldConfig c = GroupWorld("orca", 0.0, 3);
  c.crowd.talk_share = 0.5;
  EXPECT_THROW(CheckWorldConfig(c), ConfigError);
  c.crowd.group_lambda = 1.1;
  EXPECT_NO_THROW(CheckWorldConfig(c));
}

}  // namespace
}  // namespace socnav
