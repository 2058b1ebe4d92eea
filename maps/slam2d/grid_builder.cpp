#include "maps/slam2d/grid_builder.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace incline::maps::slam2d {

namespace {

bool usable(const core::LaserScan& s, int i, double max_range) {
  return s.valid(i) && static_cast<double>(s.ranges_m[static_cast<std::size_t>(i)]) <= max_range;
}

}  // namespace

core::Expected<OccupancyGrid> build_occupancy_grid(const std::vector<core::Pose2D>& poses,
                                                   const std::vector<core::LaserScan>& scans,
                                                   const GridBuilderOptions& options) {
  if (poses.size() != scans.size()) {
    return core::Error{"build_occupancy_grid: " + std::to_string(poses.size()) + " poses for " +
                       std::to_string(scans.size()) + " scans"};
  }
  if (!(options.resolution_m > 0.0)) return core::Error{"build_occupancy_grid: resolution <= 0"};
  double lo_x = std::numeric_limits<double>::max();
  double lo_y = lo_x;
  double hi_x = -lo_x;
  double hi_y = -lo_x;
  auto extend = [&](double x, double y) {
    lo_x = std::min(lo_x, x);
    lo_y = std::min(lo_y, y);
    hi_x = std::max(hi_x, x);
    hi_y = std::max(hi_y, y);
  };
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const auto& p = poses[k];
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad)) continue;
    extend(p.x_m, p.y_m);
    for (int i = 0; i < scans[k].count; ++i) {
      if (!usable(scans[k], i, options.max_range_m)) continue;
      const auto r = static_cast<double>(scans[k].ranges_m[static_cast<std::size_t>(i)]);
      const double a = p.yaw_rad + static_cast<double>(scans[k].angle(i));
      extend(p.x_m + r * std::cos(a), p.y_m + r * std::sin(a));
    }
  }
  if (lo_x > hi_x) return core::Error{"build_occupancy_grid: no scan with a finite pose"};
  const double res = options.resolution_m;
  GridGeometry g;
  g.resolution_m = res;
  g.origin = {lo_x - options.margin_m, lo_y - options.margin_m, 0.0};
  g.width = static_cast<int>(std::ceil((hi_x - lo_x + 2.0 * options.margin_m) / res)) + 1;
  g.height = static_cast<int>(std::ceil((hi_y - lo_y + 2.0 * options.margin_m) / res)) + 1;
  if (static_cast<double>(g.width) * g.height > options.max_cells) {
    return core::Error{"build_occupancy_grid: map of " + std::to_string(g.width) + " x " +
                       std::to_string(g.height) + " cells exceeds the limit"};
  }
  std::vector<float> lo(g.size(), 0.0f);
  std::vector<unsigned char> seen(g.size(), 0);
  const auto clamp = static_cast<float>(options.clamp_log_odds);
  auto bump = [&](CellIndex c, double v) {
    if (!g.contains(c)) return;
    const std::size_t k = g.index(c);
    lo[k] = std::clamp(lo[k] + static_cast<float>(v), -clamp, clamp);
    seen[k] = 1;
  };
  for (std::size_t k = 0; k < scans.size(); ++k) {
    const auto& p = poses[k];
    if (!std::isfinite(p.x_m) || !std::isfinite(p.y_m) || !std::isfinite(p.yaw_rad)) continue;
    const CellIndex from = g.world_to_cell(p.x_m, p.y_m);
    for (int i = 0; i < scans[k].count; ++i) {
      if (!usable(scans[k], i, options.max_range_m)) continue;
      const auto r = static_cast<double>(scans[k].ranges_m[static_cast<std::size_t>(i)]);
      const double a = p.yaw_rad + static_cast<double>(scans[k].angle(i));
      const CellIndex to = g.world_to_cell(p.x_m + r * std::cos(a), p.y_m + r * std::sin(a));
      // Bresenham from the sensor to the cell before the return.
      int x = from.x;
      int y = from.y;
      const int dx = std::abs(to.x - x);
      const int dy = -std::abs(to.y - y);
      const int sx = x < to.x ? 1 : -1;
      const int sy = y < to.y ? 1 : -1;
      int err = dx + dy;
      while (x != to.x || y != to.y) {
        bump({x, y}, options.miss_log_odds);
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
      bump(to, options.hit_log_odds);
    }
  }
  OccupancyGrid grid(g, cell::kUnknown);
  const double occ = std::log(options.occupied_probability / (1.0 - options.occupied_probability));
  const double fre = std::log(options.free_probability / (1.0 - options.free_probability));
  for (std::size_t k = 0; k < g.size(); ++k) {
    if (seen[k] == 0) continue;
    const auto l = static_cast<double>(lo[k]);
    if (l >= occ) {
      grid.data()[k] = cell::kOccupied;
    } else if (l <= fre) {
      grid.data()[k] = cell::kFree;
    }
  }
  return grid;
}

}  // namespace incline::maps::slam2d
