#pragma once
// Seeded random numbers for the simulator: a small counter-based generator (SplitMix64) so
// that every noise stream is a pure function of (seed, stream id), independent of the order in
// which other streams draw. Lockstep runs with the same seed are byte-identical, and a renderer
// may split a frame into rows on several threads without changing the result.
// All members are real-time safe (no allocation, no exceptions).
// Noise streams are deterministic for a given build; they are not meant to be identical across
// different libm implementations (exp/log in the rare wedge and tail cases).

#include <cmath>
#include <cstdint>

namespace incline::drivers::sim {

/// Mixes two 64-bit values into a well-spread seed (for deriving per-stream seeds).
[[nodiscard]] constexpr std::uint64_t mix_seed(std::uint64_t a, std::uint64_t b) noexcept {
  std::uint64_t z = a + 0x9E3779B97F4A7C15ULL * (b + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

/// Stream ids, so two sensors never share a noise sequence.
enum class NoiseStream : std::uint64_t {
  kLaser = 1,
  kDepth = 2,
  kOdometry = 3,
  kFaults = 4,
  kRobot = 5,
};

namespace detail {
/// Ziggurat tables for the standard normal (Marsaglia & Tsang 2000, 128 layers).
struct NormalTables {
  std::uint32_t k[128];
  double w[128];
  double f[128];
};
const NormalTables& normal_tables() noexcept;
}  // namespace detail

class Rng {
 public:
  explicit Rng(std::uint64_t seed) noexcept : state_(seed), tables_(&detail::normal_tables()) {}
  Rng(std::uint64_t seed, NoiseStream stream) noexcept
      : Rng(mix_seed(seed, static_cast<std::uint64_t>(stream))) {}

  /// Next 64 random bits. Real-time safe.
  std::uint64_t next_u64() noexcept {
    std::uint64_t z = (state_ += 0x9E3779B97F4A7C15ULL);
    z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
    z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
    return z ^ (z >> 31);
  }
  /// Uniform in [0, 1). Real-time safe.
  double uniform() noexcept { return static_cast<double>(next_u64() >> 11) * 0x1.0p-53; }
  /// Uniform in [lo, hi). Real-time safe.
  double uniform(double lo, double hi) noexcept { return lo + (hi - lo) * uniform(); }
  /// Standard normal: Marsaglia and Tsang's ziggurat (128 layers), one 64-bit draw in ~99 %
  /// of the calls. Real-time safe (the tables are built once, by the first Rng constructed;
  /// a few microseconds).
  double normal() noexcept;
  /// Normal with standard deviation `sigma`. Real-time safe.
  double normal(double sigma) noexcept { return sigma * normal(); }

 private:
  std::uint64_t state_;
  const detail::NormalTables* tables_;
};

inline double Rng::normal() noexcept {
  constexpr double kR = 3.442619855899;  // start of the tail
  const detail::NormalTables& t = *tables_;
  for (;;) {
    const std::uint64_t bits = next_u64();
    const auto hz = static_cast<std::int32_t>(static_cast<std::uint32_t>(bits));
    const std::uint32_t iz = static_cast<std::uint32_t>(bits >> 32) & 127u;
    const std::uint32_t mag = hz < 0 ? static_cast<std::uint32_t>(-static_cast<std::int64_t>(hz))
                                     : static_cast<std::uint32_t>(hz);
    const double x = hz * t.w[iz];
    if (mag < t.k[iz]) return x;  // inside the layer's rectangle
    if (iz == 0) {
      // The tail beyond kR, by Marsaglia's exponential method.
      double xt = 0.0;
      double y = 0.0;
      do {
        xt = -std::log(1.0 - uniform()) / kR;
        y = -std::log(1.0 - uniform());
      } while (y + y < xt * xt);
      return hz > 0 ? kR + xt : -kR - xt;
    }
    // The wedge between the rectangle and the curve.
    if (t.f[iz] + uniform() * (t.f[iz - 1] - t.f[iz]) < std::exp(-0.5 * x * x)) return x;
  }
}

}  // namespace incline::drivers::sim
