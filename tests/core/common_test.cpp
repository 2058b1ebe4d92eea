#include <array>
#include <cstdint>
#include <numbers>

#include <gtest/gtest.h>

#include "core/common/pose2d.h"
#include "core/common/xoshiro.h"

namespace incline::core {
namespace {

constexpr double kPi = std::numbers::pi;

TEST(NormalizeAngle, WrapsIntoHalfOpenRange) {
  EXPECT_DOUBLE_EQ(normalize_angle(0.0), 0.0);
  EXPECT_DOUBLE_EQ(normalize_angle(kPi), kPi);
  EXPECT_DOUBLE_EQ(normalize_angle(-kPi), kPi);
  EXPECT_NEAR(normalize_angle(3.0 * kPi), kPi, 1e-12);
  EXPECT_NEAR(normalize_angle(-0.5 * kPi - 4.0 * kPi), -0.5 * kPi, 1e-12);
}

TEST(AngleDiff, TakesTheShortWayAcrossPi) {
  EXPECT_NEAR(angle_diff(kPi - 0.1, -kPi + 0.1), -0.2, 1e-12);
  EXPECT_NEAR(angle_diff(-kPi + 0.1, kPi - 0.1), 0.2, 1e-12);
}

TEST(Pose2D, ComposeWithInverseIsIdentity) {
  const Pose2D a{1.5, -2.0, 0.7};
  const Pose2D id = compose(a, inverse(a));
  EXPECT_NEAR(id.x_m, 0.0, 1e-12);
  EXPECT_NEAR(id.y_m, 0.0, 1e-12);
  EXPECT_NEAR(id.yaw_rad, 0.0, 1e-12);
}

TEST(Pose2D, BetweenRecoversTheRelativeMotion) {
  const Pose2D a{1.0, 2.0, kPi / 2};
  const Pose2D rel{0.5, 0.25, -0.3};
  const Pose2D b = compose(a, rel);
  EXPECT_NEAR(b.x_m, 1.0 - 0.25, 1e-12);
  EXPECT_NEAR(b.y_m, 2.0 + 0.5, 1e-12);
  const Pose2D back = between(a, b);
  EXPECT_NEAR(back.x_m, rel.x_m, 1e-12);
  EXPECT_NEAR(back.y_m, rel.y_m, 1e-12);
  EXPECT_NEAR(back.yaw_rad, rel.yaw_rad, 1e-12);
}

TEST(Pose2D, TransformPoint) {
  double x = 0.0;
  double y = 0.0;
  transform_point({1.0, 1.0, kPi / 2}, 1.0, 0.0, x, y);
  EXPECT_NEAR(x, 1.0, 1e-12);
  EXPECT_NEAR(y, 2.0, 1e-12);
}

// The first outputs for seed 1, from an independent implementation of splitmix64 seeding and
// xoshiro256** (a Python transcription of the reference C code).
TEST(Xoshiro256, MatchesTheReferenceSequence) {
  Xoshiro256 r(1);
  EXPECT_EQ(r.next(), 0xb3f2af6d0fc710c5ULL);
  EXPECT_EQ(r.next(), 0x853b559647364ceaULL);
  EXPECT_EQ(r.next(), 0x92f89756082a4514ULL);
  r.reseed(1);
  EXPECT_EQ(r.next(), 0xb3f2af6d0fc710c5ULL);
}

TEST(Xoshiro256, SeedsGiveDistinctSequencesZeroIncluded) {
  Xoshiro256 a(0);
  Xoshiro256 b(1);
  EXPECT_NE(a.next(), 0U);
  EXPECT_NE(a.next(), b.next());
}

TEST(Xoshiro256, UniformStaysInItsInterval) {
  Xoshiro256 r(3);
  for (int i = 0; i < 10000; ++i) {
    const double u = r.uniform();
    ASSERT_GE(u, 0.0);
    ASSERT_LT(u, 1.0);
    const double v = r.uniform(-2.0, 5.0);
    ASSERT_GE(v, -2.0);
    ASSERT_LT(v, 5.0);
  }
}

TEST(Xoshiro256, BelowStaysInRangeAndSpreadsEvenly) {
  Xoshiro256 r(5);
  EXPECT_EQ(r.below(1), 0U);
  // n just above 2^31 takes the rejection branch on almost half of the draws.
  constexpr std::uint32_t kN = 0x80000001U;
  int low_half = 0;
  constexpr int kDraws = 20000;
  for (int i = 0; i < kDraws; ++i) {
    const std::uint32_t k = r.below(kN);
    ASSERT_LT(k, kN);
    if (k < kN / 2) ++low_half;
  }
  EXPECT_NEAR(low_half / static_cast<double>(kDraws), 0.5, 0.016);  // 4.5 sigma
  std::array<int, 3> counts{};
  for (int i = 0; i < 30000; ++i) ++counts[r.below(3)];
  for (int c : counts) EXPECT_NEAR(c, 10000, 500);  // 6 sigma
}

}  // namespace
}  // namespace incline::core
