#pragma once
// The project's seeded generator for planning and localization: xoshiro256** (Blackman & Vigna
// 2018) seeded through splitmix64, with its own uniform draws, so that a seed gives the same
// plan and the same particles with every compiler and standard library
// (std::uniform_*_distribution are implementation-defined). The simulator has its own
// counter-based streams (drivers/sim/noise.h), so that sensors draw independently.
// All members are real-time safe (no allocation, no exceptions).

#include <cstdint>

namespace incline::core {

class Xoshiro256 {
 public:
  explicit Xoshiro256(std::uint64_t seed = 1) noexcept { reseed(seed); }

  /// Restarts the sequence from `seed` (any value, 0 included: splitmix64 spreads it over the
  /// whole state). Real-time safe.
  void reseed(std::uint64_t seed) noexcept {
    std::uint64_t x = seed;
    for (auto& s : s_) {
      x += 0x9E3779B97F4A7C15ULL;
      std::uint64_t z = x;
      z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
      z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
      s = z ^ (z >> 31);
    }
  }

  /// 64 random bits. Real-time safe.
  std::uint64_t next() noexcept {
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

  /// Uniform in [0, 1) with 53 random bits. Real-time safe.
  double uniform() noexcept { return static_cast<double>(next() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi). Real-time safe.
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }

  /// Uniform integer in [0, n) for n > 0 (Lemire's multiply-shift with rejection: unbiased;
  /// it draws again with probability below n / 2^32). Real-time safe.
  std::uint32_t below(std::uint32_t n) noexcept {
    std::uint64_t m = static_cast<std::uint64_t>(static_cast<std::uint32_t>(next() >> 32)) * n;
    auto low = static_cast<std::uint32_t>(m);
    if (low < n) {
      const std::uint32_t threshold = (0U - n) % n;
      while (low < threshold) {
        m = static_cast<std::uint64_t>(static_cast<std::uint32_t>(next() >> 32)) * n;
        low = static_cast<std::uint32_t>(m);
      }
    }
    return static_cast<std::uint32_t>(m >> 32);
  }

 private:
  static std::uint64_t rotl(std::uint64_t x, int k) noexcept { return (x << k) | (x >> (64 - k)); }

  std::uint64_t s_[4] = {};
};

}  // namespace incline::core
