#pragma once
// A tiny 2D world of wall segments and a ray-casting laser for the slam2d tests: scans from
// known poses, with seeded range noise, so matchers and the SLAM loop can be checked against
// the truth.

#include <cmath>
#include <numbers>
#include <random>
#include <vector>

#include <Eigen/Core>

#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"

namespace incline::maps::slam2d::testing {

struct Segment {
  Eigen::Vector2d a;
  Eigen::Vector2d b;
};

struct LaserModel {
  int beams = 271;
  double fov_rad = 1.5 * std::numbers::pi;  // 270°
  double max_range_m = 20.0;
  double range_noise_m = 0.0;
};

class TestWorld {
 public:
  void add_segment(double x0, double y0, double x1, double y1) {
    segments_.push_back({{x0, y0}, {x1, y1}});
  }
  void add_box(double x0, double y0, double x1, double y1) {
    add_segment(x0, y0, x1, y0);
    add_segment(x1, y0, x1, y1);
    add_segment(x1, y1, x0, y1);
    add_segment(x0, y1, x0, y0);
  }

  /// Distance along the ray from `o` in direction `d` (unit) to the nearest wall, or inf.
  [[nodiscard]] double cast(const Eigen::Vector2d& o, const Eigen::Vector2d& d) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& s : segments_) {
      const Eigen::Vector2d e = s.b - s.a;
      const double den = d.x() * e.y() - d.y() * e.x();
      if (std::abs(den) < 1e-12) continue;
      const Eigen::Vector2d w = s.a - o;
      const double t = (w.x() * e.y() - w.y() * e.x()) / den;
      const double u = (w.x() * d.y() - w.y() * d.x()) / den;
      if (t > 1e-9 && u >= 0.0 && u <= 1.0) best = std::min(best, t);
    }
    return best;
  }

  [[nodiscard]] core::LaserScan scan(const core::Pose2D& laser, const LaserModel& model = {},
                                     unsigned seed = 1, std::int64_t stamp_ns = 0) const {
    core::LaserScan s;
    s.stamp_ns = stamp_ns;
    s.count = model.beams;
    s.angle_min_rad = static_cast<float>(-0.5 * model.fov_rad);
    s.angle_increment_rad = static_cast<float>(model.fov_rad / (model.beams - 1));
    s.range_min_m = 0.05f;
    s.range_max_m = static_cast<float>(model.max_range_m);
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, model.range_noise_m);
    for (int i = 0; i < model.beams; ++i) {
      const double a = laser.yaw_rad + static_cast<double>(s.angle(i));
      double r = cast({laser.x_m, laser.y_m}, {std::cos(a), std::sin(a)});
      if (model.range_noise_m > 0.0) r += noise(rng);
      s.ranges_m[static_cast<std::size_t>(i)] =
          r <= model.max_range_m ? static_cast<float>(r) : core::LaserScan::kInvalid;
    }
    return s;
  }

 private:
  std::vector<Segment> segments_;
};

/// A 12 m × 9 m room with furniture-like boxes placed without symmetry.
inline TestWorld room_world() {
  TestWorld w;
  w.add_box(0.0, 0.0, 12.0, 9.0);
  w.add_box(2.0, 2.0, 3.0, 2.6);
  w.add_box(7.5, 1.0, 8.2, 3.5);
  w.add_box(4.0, 6.0, 6.5, 6.8);
  w.add_box(9.5, 6.5, 10.1, 7.1);
  w.add_segment(0.0, 4.5, 1.5, 4.5);
  w.add_segment(12.0, 3.0, 10.8, 3.0);
  return w;
}

/// A featureless corridor 40 m long and 2 m wide along x: matching cannot tell where along it.
inline TestWorld corridor_world() {
  TestWorld w;
  w.add_segment(-20.0, -1.0, 20.0, -1.0);
  w.add_segment(-20.0, 1.0, 20.0, 1.0);
  return w;
}

/// A wall with identical alcoves every 1 m: shifted by one period, a scan fits as well.
inline TestWorld periodic_world() {
  TestWorld w;
  for (int k = -15; k < 15; ++k) {
    const double x = k;
    w.add_segment(x, 2.0, x + 0.7, 2.0);
    w.add_segment(x + 0.7, 2.0, x + 0.7, 2.4);
    w.add_segment(x + 0.7, 2.4, x + 1.0, 2.4);
    w.add_segment(x + 1.0, 2.4, x + 1.0, 2.0);
  }
  return w;
}

/// A ring corridor 2 m wide around a 16 m × 10 m block, with alcoves and pillars placed
/// without symmetry so that places can be told apart when the loop closes.
inline TestWorld ring_world() {
  TestWorld w;
  w.add_box(0.0, 0.0, 20.0, 14.0);  // outer wall
  w.add_box(2.0, 2.0, 18.0, 12.0);  // inner block
  w.add_box(5.0, 0.4, 5.4, 0.8);    // pillars along the south corridor
  w.add_box(11.0, 1.3, 11.3, 1.6);
  w.add_box(19.2, 4.0, 19.6, 4.8);  // east
  w.add_box(19.5, 9.0, 20.0, 9.3);
  w.add_box(14.0, 13.3, 15.2, 13.8);  // north
  w.add_box(7.0, 12.2, 7.3, 12.5);
  w.add_box(0.3, 8.0, 0.9, 8.3);  // west
  w.add_box(1.4, 4.0, 1.8, 4.6);
  return w;
}

}  // namespace incline::maps::slam2d::testing
