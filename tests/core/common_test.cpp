#include <numbers>

#include <gtest/gtest.h>

#include "core/common/pose2d.h"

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

}  // namespace
}  // namespace incline::core
