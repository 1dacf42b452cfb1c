// Seeded random numbers of the plant: xoshiro256** (Blackman & Vigna 2018)
// seeded through splitmix64 from (scenario seed, stream id), so every noise
// source draws from its own reproducible stream and adding one source does not
// shift the others. Gaussians by Box-Muller from two uniforms (no cached spare),
// so the sequence is the same on every platform and standard library.
#pragma once

#include <cmath>
#include <cstdint>

namespace dqp {

class Rng {
 public:
  Rng() { seed(0, 0); }
  Rng(std::uint64_t seed_value, std::uint64_t stream) { seed(seed_value, stream); }

  void seed(std::uint64_t seed_value, std::uint64_t stream) {
    std::uint64_t x = seed_value ^ (0x9E3779B97F4A7C15ULL * (stream + 1));
    for (auto& si : s_) si = splitmix64(x);
  }

  std::uint64_t next() {
    const std::uint64_t result = rotl(s_[1] * 5, 7) * 9;
    const std::uint64_t t = s_[1] << 17;
    s_[2] ^= s_[0];
    s_[3] ^= s_[1];
    s_[1] ^= s_[2];
    s_[0] ^= s_[3];
    s_[2] ^= t;
    s_[3] = rotl(s_[3], 45);
    return result;
  }

  // Uniform on (0, 1]: never 0, so log() is safe.
  double uniform() { return (double((next() >> 11)) + 1.0) * 0x1.0p-53; }

  // Standard normal (Box-Muller, cosine branch).
  double normal() {
    const double u1 = uniform();
    const double u2 = uniform();
    return std::sqrt(-2.0 * std::log(u1)) * std::cos(6.283185307179586 * u2);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) { return (x << k) | (x >> (64 - k)); }
  static std::uint64_t splitmix64(std::uint64_t& x) {
    std::uint64_t z = (x += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  std::uint64_t s_[4];
};

// Stream ids: one per noise source (never reuse one).
enum Stream : std::uint64_t {
  kStreamWind = 1,
  kStreamGyro = 2,
  kStreamAccel = 3,
  kStreamMocap = 4,
  kStreamRadio = 5,
  kStreamInit = 6,
  kStreamServoLoad = 7,
};

}  // namespace dqp
