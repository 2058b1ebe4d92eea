#pragma once
// Test and benchmark helpers for core/localization: synthetic rooms, a ray-casting laser
// simulator, and an occupancy map built from a CARMEN log's poses (a stand-in for
// `incline slam --known-poses`, which another module provides). Not real-time safe.

#include <algorithm>
#include <cmath>
#include <limits>
#include <vector>

#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"
#include "core/localization/rng.h"
#include "maps/carmen/carmen_log.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::testing {

/// Fills the axis-aligned box [x0,x1]×[y0,y1] (metres) with `v`.
inline void fill_box(maps::OccupancyGrid& g, double x0, double y0, double x1, double y1,
                     std::int8_t v = maps::cell::kOccupied) {
  const auto a = g.geometry().world_to_cell(x0, y0);
  const auto b = g.geometry().world_to_cell(x1, y1);
  for (int y = std::max(0, a.y); y <= std::min(g.height() - 1, b.y); ++y) {
    for (int x = std::max(0, a.x); x <= std::min(g.width() - 1, b.x); ++x) g.set(x, y, v);
  }
}

/// A 10 m × 8 m room at 5 cm with 10 cm walls and an asymmetric set of boxes and pillars,
/// so that one pose explains a scan and global localization has a unique answer.
inline maps::OccupancyGrid make_room() {
  maps::GridGeometry geo;
  geo.width = 200;
  geo.height = 160;
  geo.resolution_m = 0.05;
  geo.origin = {0.0, 0.0, 0.0};
  maps::OccupancyGrid g(geo, maps::cell::kFree);
  fill_box(g, 0.0, 0.0, 10.0, 0.1);
  fill_box(g, 0.0, 7.9, 10.0, 8.0);
  fill_box(g, 0.0, 0.0, 0.1, 8.0);
  fill_box(g, 9.9, 0.0, 10.0, 8.0);
  fill_box(g, 2.0, 2.0, 3.0, 2.6);  // a table-sized box
  fill_box(g, 6.5, 1.0, 6.8, 3.5);  // a partition
  fill_box(g, 4.0, 5.5, 4.3, 5.8);  // a pillar
  fill_box(g, 7.5, 6.0, 9.9, 6.2);  // a counter along the north-east
  fill_box(g, 0.1, 4.0, 1.2, 4.2);  // a shelf off the west wall
  return g;
}

/// Casts one ray through the grid (0.25-cell steps) and returns the range to the first
/// occupied cell, or +inf beyond `max_range_m`.
inline double cast_ray(const maps::OccupancyGrid& g, double x, double y, double angle,
                       double max_range_m) {
  const double step = g.resolution() * 0.25;
  const double c = std::cos(angle);
  const double s = std::sin(angle);
  for (double r = 0.0; r <= max_range_m; r += step) {
    const auto cell = g.geometry().world_to_cell(x + r * c, y + r * s);
    if (!g.geometry().contains(cell)) return std::numeric_limits<double>::infinity();
    if (g.at(cell) >= 50) return r;
  }
  return std::numeric_limits<double>::infinity();
}

/// A simulated scan from `laser` (pose of the laser in the map): `beams` beams over
/// `fov_rad`, Gaussian range noise `sigma_m`, NaN where nothing is hit within range.
inline void simulate_scan(const maps::OccupancyGrid& g, const Pose2D& laser, LaserScan& scan,
                          Rng& rng, double sigma_m = 0.01, int beams = 181,
                          double fov_rad = 3.14159265358979, double max_range_m = 30.0) {
  scan.count = beams;
  scan.angle_min_rad = static_cast<float>(-fov_rad / 2.0);
  scan.angle_increment_rad = static_cast<float>(fov_rad / (beams - 1));
  scan.range_min_m = 0.05f;
  scan.range_max_m = static_cast<float>(max_range_m);
  for (int i = 0; i < beams; ++i) {
    const double r = cast_ray(g, laser.x_m, laser.y_m,
                              laser.yaw_rad + static_cast<double>(scan.angle(i)), max_range_m);
    scan.ranges_m[static_cast<std::size_t>(i)] =
        std::isfinite(r) ? static_cast<float>(r + rng.gaussian(sigma_m)) : LaserScan::kInvalid;
  }
}

/// Ray-casting occupancy counts over a fixed grid: every ray clears the cells it crosses and
/// hits its end cell; a cell is occupied when at least a quarter of the rays that reached it
/// ended there, free when rays only crossed it, unknown when none did.
class OccupancyBuilder {
 public:
  explicit OccupancyBuilder(const maps::GridGeometry& geo)
      : geo_(geo), hits_(geo.size(), 0), misses_(geo.size(), 0) {}
  void add_ray(double x0, double y0, double x1, double y1) {
    const auto o = geo_.world_to_cell(x0, y0);
    const auto e = geo_.world_to_cell(x1, y1);
    // Bresenham from the sensor cell to the end cell.
    int x = o.x;
    int y = o.y;
    const int dx = std::abs(e.x - x);
    const int dy = -std::abs(e.y - y);
    const int sx = x < e.x ? 1 : -1;
    const int sy = y < e.y ? 1 : -1;
    int err = dx + dy;
    while (!(x == e.x && y == e.y)) {
      if (geo_.contains({x, y})) ++misses_[geo_.index({x, y})];
      const int e2 = 2 * err;
      if (e2 >= dy) {
        err += dy;
        x += sx;
      }
      if (e2 <= dx) {
        err += dx;
        y += sy;
      }
    }
    if (geo_.contains(e)) ++hits_[geo_.index(e)];
  }
  [[nodiscard]] maps::OccupancyGrid finish() const {
    maps::OccupancyGrid g(geo_, maps::cell::kUnknown);
    for (std::size_t i = 0; i < geo_.size(); ++i) {
      if (hits_[i] > 0 && 3 * hits_[i] >= misses_[i]) {
        g.data()[i] = maps::cell::kOccupied;
      } else if (misses_[i] + hits_[i] > 0) {
        g.data()[i] = maps::cell::kFree;
      }
    }
    return g;
  }

 private:
  maps::GridGeometry geo_;
  std::vector<int> hits_;
  std::vector<int> misses_;
};

/// Occupancy map from a log's poses (the laser poses written in the lines): beams shorter
/// than `max_range_m` go into an OccupancyBuilder over the poses' bounding box plus a margin.
inline maps::OccupancyGrid map_from_log_poses(const maps::CarmenLog& log, double resolution_m,
                                              double max_range_m = 20.0) {
  double x0 = 1e300;
  double y0 = 1e300;
  double x1 = -1e300;
  double y1 = -1e300;
  for (const auto& s : log.scans) {
    x0 = std::min(x0, s.pose.x_m);
    y0 = std::min(y0, s.pose.y_m);
    x1 = std::max(x1, s.pose.x_m);
    y1 = std::max(y1, s.pose.y_m);
  }
  const double margin = max_range_m + 1.0;
  maps::GridGeometry geo;
  geo.resolution_m = resolution_m;
  geo.origin = {x0 - margin, y0 - margin, 0.0};
  geo.width = static_cast<int>(std::ceil((x1 - x0 + 2 * margin) / resolution_m));
  geo.height = static_cast<int>(std::ceil((y1 - y0 + 2 * margin) / resolution_m));
  OccupancyBuilder b(geo);
  for (const auto& s : log.scans) {
    const auto n = static_cast<int>(s.ranges_m.size());
    for (int i = 0; i < n; ++i) {
      const double r = s.ranges_m[static_cast<std::size_t>(i)];
      if (!(r > 0.0 && r < max_range_m)) continue;
      const double a = s.pose.yaw_rad + static_cast<double>(s.angle_min_rad) +
                       i * static_cast<double>(s.angle_increment_rad);
      b.add_ray(s.pose.x_m, s.pose.y_m, s.pose.x_m + r * std::cos(a), s.pose.y_m + r * std::sin(a));
    }
  }
  return b.finish();
}

}  // namespace incline::core::testing
