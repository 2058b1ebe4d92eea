// Unit tests of core/planning/mover_way (a walking person's way, laid where the robot would
// meet them) and core/common/arrival.h (when the robot can be somewhere at the earliest): the
// arrival against the closed-form profile on both sides of the acceleration distance; the way
// marked on both sides of the robot's arrival (plus the time margin), the horizon's end, the
// slowest mover that counts, the output's capacity, bad inputs and every option's range.

#include <cmath>
#include <limits>
#include <vector>

#include <gtest/gtest.h>

#include "core/common/arrival.h"
#include "core/planning/mover_way.h"

namespace incline::core::planning {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

TEST(EarliestArrival, AcceleratesToTheTopSpeedThenCruises) {
  // From rest at 0.5 m/s² to 1 m/s: 1 m of acceleration (2 s), then 1 m/s.
  EXPECT_NEAR(earliest_arrival_s(0.99, 0.0, 1.0, 0.5), std::sqrt(2.0 * 0.99 / 0.5), 1e-12);
  EXPECT_NEAR(earliest_arrival_s(1.0, 0.0, 1.0, 0.5), 2.0, 1e-12);
  EXPECT_NEAR(earliest_arrival_s(1.01, 0.0, 1.0, 0.5), 2.01, 1e-12);
  EXPECT_NEAR(earliest_arrival_s(3.0, 0.0, 1.0, 0.5), 4.0, 1e-12);
  // Rolling at 0.6 m/s: 0.64 m to reach the top speed in 0.8 s.
  EXPECT_NEAR(earliest_arrival_s(0.64 + 1.0, 0.6, 1.0, 0.5), 1.8, 1e-12);
  // Faster than the top speed already: it keeps its speed.
  EXPECT_NEAR(earliest_arrival_s(2.4, 1.2, 1.0, 0.5), 2.0, 1e-12);
  // Nothing to drive, a negative distance, and a speed that is negative or not finite.
  EXPECT_EQ(earliest_arrival_s(0.0, 0.3, 1.0, 0.5), 0.0);
  EXPECT_EQ(earliest_arrival_s(-1.0, 0.3, 1.0, 0.5), 0.0);
  EXPECT_NEAR(earliest_arrival_s(1.0, -0.4, 1.0, 0.5), 2.0, 1e-12);
  EXPECT_NEAR(earliest_arrival_s(1.0, kNan, 1.0, 0.5), 2.0, 1e-12);
}

// The robot at the origin, standing still; a person 3 m north walking east at 0.8 m/s along
// y = 3, from x = -2. Options as config/incline.yaml: 1 m/s, 0.5 m/s², footprint 0.32 m.
MoverWayOptions options() {
  return MoverWayOptions{};
}

MovingObstacle walker(Point2D at = {-2.0, 3.0}, Point2D v = {0.8, 0.0}) {
  return MovingObstacle{at, v, 0.25};
}

/// The marks' centre-line points (y == the walker's line) along x, the caps left out (a mark
/// with its two side marks after it).
std::vector<double> centre_xs(const std::vector<Point2D>& pts, double line_y) {
  std::vector<double> xs;
  for (std::size_t i = 0; i + 2 < pts.size(); ++i) {
    if (std::abs(pts[i].y_m - line_y) < 1e-9 && std::abs(pts[i + 1].x_m - pts[i].x_m) < 1e-9 &&
        std::abs(pts[i + 1].y_m - line_y) > 0.3) {
      xs.push_back(pts[i].x_m);
    }
  }
  return xs;
}

std::vector<Point2D> marks(const MoverWayOptions& o, Point2D robot, double speed,
                           const std::vector<MovingObstacle>& movers, std::size_t room = 4096) {
  std::vector<Point2D> out(room);
  out.resize(mover_way_points(o, robot, speed, movers, out));
  return out;
}

TEST(MoverWay, MarkedWhereTheWalkerIsStillThereWhenTheRobotCouldArrive) {
  const MoverWayOptions o = options();
  const auto pts = marks(o, {0.0, 0.0}, 0.0, {walker()});
  ASSERT_FALSE(pts.empty());
  const auto xs = centre_xs(pts, 3.0);
  ASSERT_FALSE(xs.empty());
  // Each step k along the way is marked iff k·0.1/0.8 + 0.6 >= the robot's arrival at the
  // contact distance (0.25 + 0.1 + 0.32 = 0.67 m short of the step's centre).
  const double reach = 0.25 + o.margin_m + o.robot_radius_m;
  int marked = 0;
  int unmarked = 0;
  for (int k = 0; k <= 32; ++k) {
    const double x = -2.0 + 0.1 * k;
    const double arrive = earliest_arrival_s(std::hypot(x, 3.0) - reach, 0.0, 1.0, 0.5);
    const bool want = 0.1 * k / 0.8 + o.time_margin_s >= arrive;
    bool got = false;
    for (const double m : xs) got = got || std::abs(m - x) < 1e-9;
    EXPECT_EQ(got, want) << "x = " << x;
    (want ? marked : unmarked) += 1;
  }
  // Both sides occur: where the walker is now (2.9 m from the robot edge to edge, it has left
  // in 0.44 s) nothing is marked, ahead of it (where the robot could be first) it is.
  EXPECT_GT(marked, 5);
  EXPECT_GT(unmarked, 5);
  EXPECT_TRUE(std::find(xs.begin(), xs.end(), -2.0) == xs.end());
  // The horizon's end: nothing beyond 4 s of walking (x = 1.2).
  for (const double x : xs) EXPECT_LE(x, 1.2 + 1e-9);
  // The disc's sides: every centre mark has its two side marks 0.35 m off the line.
  int sides = 0;
  for (const Point2D& p : pts) {
    if (std::abs(std::abs(p.y_m - 3.0) - 0.35) < 1e-9) ++sides;
  }
  EXPECT_EQ(sides, 2 * static_cast<int>(xs.size()));
  // A cap half a disc behind the first mark and beyond the last one.
  const double first = *std::min_element(xs.begin(), xs.end());
  const double last = *std::max_element(xs.begin(), xs.end());
  int caps = 0;
  for (const Point2D& p : pts) {
    if (std::abs(p.y_m - 3.0) < 1e-9 &&
        (std::abs(p.x_m - (first - 0.35)) < 1e-9 || std::abs(p.x_m - (last + 0.35)) < 1e-9)) {
      ++caps;
    }
  }
  EXPECT_EQ(caps, 2);
}

TEST(MoverWay, TheTimeMarginOnBothSidesOfAStep) {
  // One step of the way: the walker 1 m ahead of (2, 3) at 1 m/s, so the step at x = 2 (1 s
  // of walking) is marked iff 1 + margin >= the robot's arrival, 3 - 0.67 m away from rest.
  MoverWayOptions o = options();
  o.step_m = 0.1;
  const double arrive = earliest_arrival_s(std::hypot(2.0, 3.0) - 0.67, 0.0, 1.0, 0.5);
  const auto at = [&](double margin) {
    o.time_margin_s = margin;
    const auto xs = centre_xs(marks(o, {0.0, 0.0}, 0.0, {walker({1.0, 3.0}, {1.0, 0.0})}), 3.0);
    return std::any_of(xs.begin(), xs.end(), [](double x) { return std::abs(x - 2.0) < 1e-9; });
  };
  EXPECT_TRUE(at(arrive - 1.0 + 1e-6));
  EXPECT_FALSE(at(arrive - 1.0 - 1e-6));
}

TEST(MoverWay, ARollingRobotArrivesSoonerSoMoreIsMarked) {
  const MoverWayOptions o = options();
  const auto still = centre_xs(marks(o, {0.0, 0.0}, 0.0, {walker()}), 3.0);
  const auto rolling = centre_xs(marks(o, {0.0, 0.0}, 0.9, {walker()}), 3.0);
  EXPECT_GT(rolling.size(), still.size());
  EXPECT_LT(*std::min_element(rolling.begin(), rolling.end()),
            *std::min_element(still.begin(), still.end()));
}

TEST(MoverWay, SlowMoversAndBadInputsAreLeftOut) {
  const MoverWayOptions o = options();
  // Both sides of min_mover_speed_mps (0.2 m/s).
  EXPECT_TRUE(marks(o, {0.0, 0.0}, 0.0, {walker({-0.2, 1.5}, {0.199, 0.0})}).empty());
  EXPECT_FALSE(marks(o, {0.0, 0.0}, 0.0, {walker({-0.2, 1.5}, {0.2, 0.0})}).empty());
  // Not finite, a negative radius, a robot that is not finite: nothing, never a crash.
  EXPECT_TRUE(marks(o, {0.0, 0.0}, 0.0, {walker({kNan, 1.5})}).empty());
  EXPECT_TRUE(marks(o, {0.0, 0.0}, 0.0, {walker({0.0, 1.5}, {kInf, 0.0})}).empty());
  EXPECT_TRUE(marks(o, {0.0, 0.0}, 0.0, {MovingObstacle{{0.0, 1.5}, {0.8, 0.0}, -0.1}}).empty());
  EXPECT_TRUE(marks(o, {kNan, 0.0}, 0.0, {walker()}).empty());
  // The next mover still counts after a bad one.
  EXPECT_FALSE(marks(o, {0.0, 0.0}, 0.0, {walker({kNan, 1.5}), walker()}).empty());
}

TEST(MoverWay, WritesNoMoreThanFits) {
  const MoverWayOptions o = options();
  const auto all = marks(o, {0.0, 0.0}, 0.0, {walker(), walker({3.0, -2.0}, {0.0, 0.8})});
  ASSERT_GT(all.size(), 20u);
  EXPECT_LE(all.size(), 2 * max_mover_way_points(o));
  for (const std::size_t room : {std::size_t{0}, std::size_t{1}, std::size_t{7}, all.size() - 1}) {
    const auto some = marks(o, {0.0, 0.0}, 0.0, {walker(), walker({3.0, -2.0}, {0.0, 0.8})}, room);
    ASSERT_EQ(some.size(), room);
    for (std::size_t i = 0; i < room; ++i) EXPECT_EQ(some[i], all[i]) << i;
  }
}

TEST(MoverWay, EveryOptionOutOfItsRangeIsNamed) {
  EXPECT_TRUE(validate(options()).ok());
  const auto bad = [](auto set, const char* field) {
    MoverWayOptions o = options();
    set(o);
    const auto v = validate(o);
    ASSERT_FALSE(v.ok()) << field;
    EXPECT_NE(v.error().find(field), std::string::npos) << v.error();
  };
  bad([](MoverWayOptions& o) { o.horizon_s = 0.0; }, "horizon_s");
  bad([](MoverWayOptions& o) { o.horizon_s = 30.01; }, "horizon_s");
  bad([](MoverWayOptions& o) { o.horizon_s = kNan; }, "horizon_s");
  bad([](MoverWayOptions& o) { o.time_margin_s = -0.01; }, "time_margin_s");
  bad([](MoverWayOptions& o) { o.time_margin_s = kInf; }, "time_margin_s");
  bad([](MoverWayOptions& o) { o.margin_m = -0.01; }, "margin_m");
  bad([](MoverWayOptions& o) { o.robot_radius_m = 0.0; }, "robot_radius_m");
  bad([](MoverWayOptions& o) { o.cruise_speed_mps = 0.0; }, "cruise_speed_mps");
  bad([](MoverWayOptions& o) { o.accel_mps2 = kNan; }, "accel_mps2");
  bad([](MoverWayOptions& o) { o.min_mover_speed_mps = 0.0; }, "min_mover_speed_mps");
  bad([](MoverWayOptions& o) { o.step_m = 0.009; }, "step_m");
  bad([](MoverWayOptions& o) { o.step_m = 0.33; }, "step_m");  // > robot_radius_m: gaps
  MoverWayOptions edge = options();
  edge.step_m = edge.robot_radius_m;
  edge.time_margin_s = 0.0;
  edge.horizon_s = 30.0;
  EXPECT_TRUE(validate(edge).ok());
}

}  // namespace
}  // namespace incline::core::planning
