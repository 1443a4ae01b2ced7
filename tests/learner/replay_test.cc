#include "learner/replay.h"

#include <gtest/gtest.h>
#include <hdf5.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <map>
#include <set>
#include <vector>

#include "core/error.h"
#include "core/rng.h"
#include "engine/policies.h"
#include "envs/sensor.h"
#include "tests/test_util.h"

namespace socnav {
namespace {

// Random maps (codes 0/1/2, bits 0/1) and vectors for N envs.
struct RandomObs {
  RandomObs(const ObsSpec& s, int n) : spec(s), n(n) {
    local.resize(size_t(n * s.map_bytes()));
    ped.resize(local.size());
    vec.resize(size_t(n * s.vector_size));
  }
  void Fill(Rng& rng) {
    for (auto& c : local) c = uint8_t(rng.Below(3));
    for (auto& c : ped) c = uint8_t(rng.Below(2));
    for (auto& v : vec) v = float(rng.Uniform(-1, 1));
  }
  ObsView view() const { return {local.data(), ped.data(), vec.data()}; }
  ObsSpec spec;
  int n;
  std::vector<uint8_t> local, ped;
  std::vector<float> vec;
};

TEST(PackTest, RoundTripsRandomMapsExactly) {
  Rng rng(3);
  for (int64_t cells : {10000, 1, 3, 5, 17, 99}) {
    const size_t k = size_t(cells);
    std::vector<uint8_t> codes(k), bits(k), back(k);
    for (auto& c : codes) c = uint8_t(rng.Below(3));
    for (auto& b : bits) b = uint8_t(rng.Below(2));
    std::vector<uint8_t> packed(size_t((cells + 3) / 4));
    PackLocalMap(codes.data(), cells, packed.data());
    UnpackLocalMap(packed.data(), cells, back.data());
    EXPECT_EQ(codes, back) << cells;
    std::vector<uint8_t> pbits(size_t((cells + 7) / 8));
    PackPedMap(bits.data(), cells, pbits.data());
    UnpackPedMap(pbits.data(), cells, back.data());
    EXPECT_EQ(bits, back) << cells;
  }
}

// A reference of what was added: for each transition, (obs, action, reward, next obs, term).
struct Expected {
  std::vector<uint8_t> local, ped, next_local, next_ped;
  std::vector<float> vec, next_vec;
  float a0, a1, reward;
  uint8_t terminated, demo;
};

TEST(ReplayTest, StoresTransitionsAndNextObservationsExactly) {
  const ObsSpec spec{10, 5};
  const int n = 3;
  ReplayConfig config;
  config.capacity = 1000;
  ReplayBuffer replay(config, spec, n);
  Rng rng(11);
  RandomObs obs(spec, n), fin(spec, n);
  obs.Fill(rng);
  replay.Start(obs.view());
  const int64_t m = spec.map_bytes();
  std::vector<Expected> expected;
  // Keyed by the first vector entry, which is unique with probability 1.
  std::map<float, size_t> by_key;
  for (int t = 0; t < 200; ++t) {
    RandomObs before = obs;
    std::vector<float> actions(2 * n), rewards(n);
    std::vector<uint8_t> term(n), trunc(n), demos(n);
    for (int e = 0; e < n; ++e) {
      actions[2 * e] = float(rng.Uniform(-1, 1));
      actions[2 * e + 1] = float(rng.Uniform(-1, 1));
      rewards[e] = float(rng.Uniform(-5, 5));
      term[e] = rng.Below(10) == 0;
      trunc[e] = !term[e] && rng.Below(15) == 0;
      demos[e] = rng.Below(3) == 0;
    }
    obs.Fill(rng);
    fin.Fill(rng);
    replay.Add(actions.data(), rewards.data(), term.data(), trunc.data(), obs.view(), fin.view(),
               nullptr, demos.data());
    for (int e = 0; e < n; ++e) {
      const bool ended = term[e] || trunc[e];
      const RandomObs& nx = ended ? fin : obs;
      Expected x;
      x.local.assign(before.local.begin() + e * m, before.local.begin() + (e + 1) * m);
      x.ped.assign(before.ped.begin() + e * m, before.ped.begin() + (e + 1) * m);
      x.vec.assign(before.vec.begin() + e * spec.vector_size,
                   before.vec.begin() + (e + 1) * spec.vector_size);
      x.next_local.assign(nx.local.begin() + e * m, nx.local.begin() + (e + 1) * m);
      x.next_ped.assign(nx.ped.begin() + e * m, nx.ped.begin() + (e + 1) * m);
      x.next_vec.assign(nx.vec.begin() + e * spec.vector_size,
                        nx.vec.begin() + (e + 1) * spec.vector_size);
      x.a0 = actions[2 * e];
      x.a1 = actions[2 * e + 1];
      x.reward = rewards[e];
      x.terminated = term[e];
      x.demo = demos[e];
      by_key[x.vec[0]] = expected.size();
      expected.push_back(x);
    }
  }
  EXPECT_EQ(replay.size(), 600);
  ReplayBatch batch;
  replay.Sample(500, &batch);
  std::set<size_t> seen;
  for (int b = 0; b < batch.size; ++b) {
    const auto it = by_key.find(batch.vector_obs[size_t(b * spec.vector_size)]);
    ASSERT_NE(it, by_key.end());
    const Expected& x = expected[it->second];
    seen.insert(it->second);
    auto slice = [&](const std::vector<uint8_t>& v) {
      return std::vector<uint8_t>(v.begin() + b * m, v.begin() + (b + 1) * m);
    };
    auto fslice = [&](const std::vector<float>& v) {
      return std::vector<float>(v.begin() + b * spec.vector_size,
                                v.begin() + (b + 1) * spec.vector_size);
    };
    EXPECT_EQ(slice(batch.local_maps), x.local);
    EXPECT_EQ(slice(batch.ped_maps), x.ped);
    EXPECT_EQ(slice(batch.next_local_maps), x.next_local);
    EXPECT_EQ(slice(batch.next_ped_maps), x.next_ped);
    EXPECT_EQ(fslice(batch.vector_obs), x.vec);
    EXPECT_EQ(fslice(batch.next_vector_obs), x.next_vec);
    EXPECT_EQ(batch.actions[size_t(2 * b)], x.a0);
    EXPECT_EQ(batch.actions[size_t(2 * b + 1)], x.a1);
    EXPECT_EQ(batch.rewards[size_t(b)], x.reward);
    EXPECT_EQ(batch.terminated[size_t(b)], x.terminated);
    EXPECT_EQ(batch.demos[size_t(b)], x.demo);
  }
  EXPECT_GT(seen.size(), 250u);  // uniform over 600: about 340 distinct in 500 draws
}

TEST(ReplayTest, RingOverwritesOldestAndStaysConsistent) {
  const ObsSpec spec{4, 3};
  ReplayConfig config;
  config.capacity = 50;
  config.final_capacity = 4;  // few final slots: old terminal transitions are dropped
  ReplayBuffer replay(config, spec, 2);
  Rng rng(5);
  RandomObs obs(spec, 2), fin(spec, 2);
  obs.Fill(rng);
  replay.Start(obs.view());
  ReplayBatch batch;
  float counter = 0;
  for (int t = 0; t < 500; ++t) {
    const float actions[4] = {0, 0, 0, 0}, rewards[2] = {counter, counter + 0.5f};
    const uint8_t term[2] = {uint8_t(t % 7 == 0), 0}, trunc[2] = {0, uint8_t(t % 5 == 0)};
    obs.Fill(rng);
    // The next observation carries the reward of its transition, so pairing can be checked.
    obs.vec[0] = counter + 1;
    obs.vec[3] = counter + 1.5f;
    fin.Fill(rng);
    fin.vec[0] = -(counter + 1);
    fin.vec[3] = -(counter + 1.5f);
    replay.Add(actions, rewards, term, trunc, obs.view(), fin.view(), nullptr);
    counter += 1;
    ASSERT_LE(replay.size(), 50);
    replay.Sample(64, &batch);
    for (int b = 0; b < 64; ++b) {
      const float r = batch.rewards[size_t(b)], next = batch.next_vector_obs[size_t(3 * b)];
      EXPECT_EQ(std::fabs(next), r + 1) << t;
      EXPECT_GE(r, counter - 50);  // only the newest transitions remain
    }
  }
}

TEST(ReplayTest, RewardTypePrioritiesSkewSampling) {
  const ObsSpec spec{0, 2};
  ReplayConfig config;
  config.capacity = 3000;
  config.sampling = "reward_type";
  config.priority_collision = 4;
  config.priority_near_ped = 0;
  config.priority_other = 1;
  ReplayBuffer replay(config, spec, 1);
  const float v[2] = {0, 0}, a[2] = {0, 0}, r = 0;
  const uint8_t zero = 0;
  replay.Start({nullptr, nullptr, v});
  for (int i = 0; i < 3000; ++i) {
    const uint8_t kind = i % 3 == 0 ? kKindCollision : i % 3 == 1 ? kKindNearPed : kKindOther;
    replay.Add(a, &r, &zero, &zero, {nullptr, nullptr, v}, {nullptr, nullptr, v}, &kind);
  }
  ReplayBatch batch;
  replay.Sample(10000, &batch);
  int counts[3] = {0, 0, 0};
  for (uint8_t k : batch.kinds) ++counts[k];
  EXPECT_EQ(counts[kKindNearPed], 0);
  EXPECT_NEAR(double(counts[kKindCollision]) / 10000, 0.8, 0.02);
}

TEST(ReplayTest, RefusesWhatDoesNotFitInMemory) {
  ReplayConfig config;
  config.capacity = 2'000'000'000;  // about 7 TB of 100 x 100 maps
  try {
    ReplayBuffer replay(config, ObsSpec{}, 1);
    FAIL() << "expected a ConfigError";
  } catch (const ConfigError& e) {
    EXPECT_NE(std::string(e.what()).find("MemAvailable"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("replay.capacity"), std::string::npos) << e.what();
  }
  EXPECT_GT(ReplayBuffer::RequiredBytes(ReplayConfig{}, ObsSpec{}, 64), int64_t(5) << 30);
}

TEST(ReplayTest, SaveLoadSamplesTheSameAndRefusesBadFiles) {
  const auto dir = testing::TempDir("replay");
  const ObsSpec spec{8, 4};
  ReplayConfig config;
  config.capacity = 100;
  ReplayBuffer a(config, spec, 2);
  Rng rng(9);
  RandomObs obs(spec, 2), fin(spec, 2);
  obs.Fill(rng);
  a.Start(obs.view());
  for (int t = 0; t < 80; ++t) {
    const float actions[4] = {1, 2, 3, 4}, rewards[2] = {float(t), -float(t)};
    const uint8_t term[2] = {uint8_t(t % 9 == 0), 0}, trunc[2] = {0, 0};
    const uint8_t demos[2] = {uint8_t(t % 4 == 0), 1};
    obs.Fill(rng);
    fin.Fill(rng);
    a.Add(actions, rewards, term, trunc, obs.view(), fin.view(), nullptr, demos);
  }
  a.Save(dir / "r.h5");
  ReplayBuffer b(config, spec, 2);
  b.Load(dir / "r.h5");
  EXPECT_EQ(a.size(), b.size());
  ReplayBatch x, y;
  a.Sample(32, &x);
  b.Sample(32, &y);
  EXPECT_EQ(x.local_maps, y.local_maps);
  EXPECT_EQ(x.next_ped_maps, y.next_ped_maps);
  EXPECT_EQ(x.next_vector_obs, y.next_vector_obs);
  EXPECT_EQ(x.rewards, y.rewards);
  EXPECT_EQ(x.demos, y.demos);
  EXPECT_NE(std::count(x.demos.begin(), x.demos.end(), 1), 0);

  // Another capacity: refused, naming it.
  ReplayConfig other = config;
  other.capacity = 200;
  ReplayBuffer c(other, spec, 2);
  try {
    c.Load(dir / "r.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("replay.capacity"), std::string::npos) << e.what();
  }
  // A flipped byte inside a dataset's data (HDF5 does not notice): refused by the checksum,
  // and the buffer is left empty.
  haddr_t offset;
  {
    hid_t file = H5Fopen((dir / "r.h5").c_str(), H5F_ACC_RDONLY, H5P_DEFAULT);
    ASSERT_GE(file, 0);
    hid_t ds = H5Dopen2(file, "vector_obs", H5P_DEFAULT);
    offset = H5Dget_offset(ds);
    H5Dclose(ds);
    H5Fclose(file);
  }
  ASSERT_NE(offset, HADDR_UNDEF);
  {
    std::fstream f(dir / "r.h5", std::ios::in | std::ios::out | std::ios::binary);
    f.seekp(std::streamoff(offset + 5));
    char ch;
    f.read(&ch, 1);
    f.seekp(std::streamoff(offset + 5));
    ch = char(ch ^ 0x40);
    f.write(&ch, 1);
  }
  try {
    b.Load(dir / "r.h5");
    FAIL();
  } catch (const InputError& e) {
    EXPECT_NE(std::string(e.what()).find("checksum"), std::string::npos) << e.what();
  }
  EXPECT_THROW(b.Load(dir / "r.h5"), InputError);
  EXPECT_EQ(b.size(), 0);
  std::filesystem::resize_file(dir / "r.h5", 100);
  EXPECT_THROW(b.Load(dir / "r.h5"), InputError);
  std::filesystem::remove_all(dir);
}

// ClassifyTransitions against the observation: a collision step is a collision; else "near" is
// a visible pedestrian (the first slot's flag +1) within replay.near_ped_m, read from the
// encoded distance of the observation after the step (the final one where the episode ended).
// A buffer built with the rays encoder's settings hands out the features that the encoder
// would compute from the maps, for first and next observations (final ones included), also
// after the ring wrapped and after Save/Load (the features are recomputed, not stored).
TEST(ReplayTest, KeptRayFeaturesEqualThoseOfTheMaps) {
  const auto dir = testing::TempDir("replay-rays");
  const ObsSpec spec{40, 4};
  RaysConfig rays;
  rays.count = 16;
  ReplayConfig config;
  config.capacity = 100;
  config.final_capacity = 8;
  ReplayBuffer plain(config, spec, 2), kept(config, spec, 2, &rays);
  EXPECT_EQ(kept.ray_features(), 48);
  EXPECT_GT(ReplayBuffer::RequiredBytes(config, spec, 2, &rays),
            ReplayBuffer::RequiredBytes(config, spec, 2) + 100 * 48 * 4);
  Rng rng(5);
  RandomObs obs(spec, 2), fin(spec, 2);
  // Mostly free space, so that the rays run some way before a wall or a pedestrian.
  auto fill = [&](RandomObs& o) {
    o.Fill(rng);
    for (auto& c : o.local) c = rng.Below(12) == 0 ? uint8_t(kEgoOccupied) : uint8_t(kEgoFree);
    for (auto& c : o.ped) c = uint8_t(rng.Below(30) == 0);
  };
  fill(obs);
  plain.Start(obs.view());
  kept.Start(obs.view());
  for (int t = 0; t < 150; ++t) {
    const float actions[4] = {1, 2, 3, 4}, rewards[2] = {float(t), 0};
    const uint8_t term[2] = {uint8_t(t % 7 == 0), 0}, trunc[2] = {0, uint8_t(t % 11 == 0)};
    fill(obs);
    fill(fin);
    plain.Add(actions, rewards, term, trunc, obs.view(), fin.view(), nullptr);
    kept.Add(actions, rewards, term, trunc, obs.view(), fin.view(), nullptr);
  }
  const RayFeatures features(rays, spec.map_cells);
  auto expect_features_of_maps = [&](ReplayBuffer& buffer, const char* what) {
    ReplayBatch maps, got;
    plain.Sample(64, &maps);
    buffer.Sample(64, &got);
    EXPECT_TRUE(maps.has_maps);
    EXPECT_FALSE(got.has_maps) << what;
    EXPECT_EQ(got.obs().local_maps, nullptr) << what;
    EXPECT_EQ(got.rewards, maps.rewards) << what;  // the same rows
    std::vector<float> want(got.rays.size()), want_next(got.rays.size());
    features.Compute(maps.local_maps.data(), maps.ped_maps.data(), 64, want.data());
    features.Compute(maps.next_local_maps.data(), maps.next_ped_maps.data(), 64, want_next.data());
    EXPECT_EQ(got.rays, want) << what;
    EXPECT_EQ(got.next_rays, want_next) << what;
    // The features vary: the comparison is not between two constant arrays.
    EXPECT_GT(std::set<float>(want.begin(), want.end()).size(), 10u) << what;
  };
  expect_features_of_maps(kept, "as added");
  kept.Save(dir / "r.h5");
  ReplayBuffer loaded(config, spec, 2, &rays);
  loaded.Load(dir / "r.h5");
  expect_features_of_maps(loaded, "after Save/Load");
  // maps = false: neither maps nor features.
  ReplayBatch none;
  kept.Sample(8, &none, false);
  EXPECT_TRUE(none.rays.empty());
  EXPECT_FALSE(none.has_maps);
}

TEST(ClassifyTransitions, AgreesWithTheObservationsPedestrianSlot) {
  WorldConfig w;
  w.env.threads = 1;
  w.env.seed = 11;
  w.crowd.peds_min = w.crowd.peds_max = 6;
  w.episode.max_steps = 80;
  ReplayConfig rc;
  rc.near_ped_m = 1.5;
  BatchEnv env(w, 16, {"proc:3:12"});
  env.Reset();
  std::vector<uint8_t> kinds(16);
  int counts[3] = {0, 0, 0};
  for (int t = 0; t < 300; ++t) {
    ActTrivial(TrivialPolicy::kStraight, env, 1, t);
    env.Step();
    ClassifyTransitions(env, rc, kinds.data());
    for (int e = 0; e < 16; ++e) {
      ++counts[kinds[e]];
      if (env.info()[e] & kInfoPedCollision) {
        EXPECT_EQ(kinds[e], kKindCollision);
        continue;
      }
      const bool ended = env.terminated()[e] || env.truncated()[e];
      const float* v = (ended ? env.final_vector_obs() : env.vector_obs()) + e * env.vector_size();
      const double d = (double(v[kObsPedOffset]) + 1.0) * 0.5 * w.sensor.ped_dist_scale_m;
      if (std::abs(d - rc.near_ped_m) < 1e-3) continue;  // the float encoding's rounding
      const bool near = v[kObsPedOffset + 3] >= 1.0f && d <= rc.near_ped_m;
      EXPECT_EQ(kinds[e], near ? kKindNearPed : kKindOther) << "step " << t << " env " << e;
    }
  }
  EXPECT_GT(counts[kKindNearPed], 0);
  EXPECT_GT(counts[kKindOther], 0);
}

}  // namespace
}  // namespace socnav
