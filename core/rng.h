#pragma once
// Counter-based random streams. A stream is keyed by (seed, k1, k2, k3) -- typically
// (seed, env slot, episode, purpose) -- so results never depend on the thread count or on which
// other envs share a batch. The generator is SplitMix64: output i is mix(key + i * golden).
#include <cmath>
#include <cstdint>

namespace socnav {

inline uint64_t Mix64(uint64_t z) {
  z = (z ^ (z >> 30)) * 0xbf58476d1ce4e5b9ULL;
  z = (z ^ (z >> 27)) * 0x94d049bb133111ebULL;
  return z ^ (z >> 31);
}

class Rng {
 public:
  static constexpr uint64_t kGolden = 0x9e3779b97f4a7c15ULL;
  explicit Rng(uint64_t seed = 0, uint64_t k1 = 0, uint64_t k2 = 0, uint64_t k3 = 0)
      : state_(Mix64(Mix64(Mix64(Mix64(seed) + k1) + k2) + k3)) {}

  uint64_t Next() { return Mix64(state_ += kGolden); }
  // Uniform in [0, 1) with 53 random bits.
  double Uniform() { return double(Next() >> 11) * 0x1.0p-53; }
  double Uniform(double lo, double hi) { return lo + (hi - lo) * Uniform(); }
  // Uniform integer in [0, n); n > 0. Lemire's multiply-shift (bias < 2^-32 for n < 2^32).
  uint64_t Below(uint64_t n) {
    return uint64_t((static_cast<unsigned __int128>(Next()) * n) >> 64);
  }
  int Int(int lo, int hi_inclusive) { return lo + int(Below(uint64_t(hi_inclusive - lo + 1))); }
  double Normal() {
    const double u1 = 1.0 - Uniform(), u2 = Uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  uint64_t state_;
};

}  // namespace socnav
