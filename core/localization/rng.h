#pragma once
// The particle filter's random numbers: the project's seeded generator (core/common/xoshiro.h)
// plus the normal draws the motion model and the filter's noise need.
// All members are real-time safe (no allocation, no exceptions).

#include <cmath>
#include <cstdint>

#include "core/common/xoshiro.h"

namespace incline::core {

class Rng {
 public:
  explicit Rng(std::uint64_t seed = 1) noexcept : bits_(seed) {}

  /// Restarts the sequence from `seed`. Real-time safe.
  void reseed(std::uint64_t seed) noexcept {
    bits_.reseed(seed);
    has_spare_ = false;
  }

  /// 64 random bits. Real-time safe.
  std::uint64_t next() noexcept { return bits_.next(); }
  /// Uniform in [0, 1). Real-time safe.
  double uniform() noexcept { return bits_.uniform(); }
  /// Uniform in [lo, hi). Real-time safe.
  double uniform(double lo, double hi) noexcept { return bits_.uniform(lo, hi); }
  /// Uniform integer in [0, n), n > 0, unbiased. Real-time safe.
  std::uint32_t below(std::uint32_t n) noexcept { return bits_.below(n); }

  /// Zero-mean normal with standard deviation `sigma` (Marsaglia's polar method). Real-time
  /// safe: the rejection loop ends with probability 1 and takes 1.27 tries on average.
  double gaussian(double sigma) noexcept {
    if (has_spare_) {
      has_spare_ = false;
      return sigma * spare_;
    }
    double u = 0.0;
    double v = 0.0;
    double s = 0.0;
    do {
      u = 2.0 * uniform() - 1.0;
      v = 2.0 * uniform() - 1.0;
      s = u * u + v * v;
    } while (s >= 1.0 || s == 0.0);
    const double m = std::sqrt(-2.0 * std::log(s) / s);
    spare_ = v * m;
    has_spare_ = true;
    return sigma * u * m;
  }

 private:
  Xoshiro256 bits_;
  double spare_ = 0.0;
  bool has_spare_ = false;
};

}  // namespace incline::core
