#include "maps/slam2d/correlation_grid.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace incline::maps::slam2d {

namespace {
constexpr int kLutSize = 1024;
}  // namespace

void append_map_points(const core::Pose2D& pose, const ScanPoints& scan,
                       std::vector<MapPoint>& out) {
  const double c = std::cos(pose.yaw_rad);
  const double s = std::sin(pose.yaw_rad);
  const Eigen::Vector2d t(pose.x_m, pose.y_m);
  for (int i = 0; i < scan.size(); ++i) {
    const auto k = static_cast<std::size_t>(i);
    const Eigen::Vector2d& p = scan.points[k];
    const Eigen::Vector2d& n = scan.normals[k];
    MapPoint m;
    m.point = t + Eigen::Vector2d(c * p.x() - s * p.y(), s * p.x() + c * p.y());
    m.normal = Eigen::Vector2d(c * n.x() - s * n.y(), s * n.x() + c * n.y());
    m.has_normal = scan.has_normal[k] != 0;
    out.push_back(m);
  }
}

CorrelationGrid::CorrelationGrid(const CorrelationGridOptions& options) : options_(options) {
  inv_resolution_ = 1.0 / options_.resolution_m;
  const double r2 = options_.kernel_radius_m * options_.kernel_radius_m;
  lut_scale_ = (kLutSize - 1) / r2;
  kernel_lut_.resize(kLutSize);
  const double inv_two_sigma2 = 1.0 / (2.0 * options_.kernel_sigma_m * options_.kernel_sigma_m);
  for (int i = 0; i < kLutSize; ++i) {
    const double d2 = i / lut_scale_;
    kernel_lut_[static_cast<std::size_t>(i)] =
        static_cast<std::uint8_t>(std::lround(255.0 * std::exp(-d2 * inv_two_sigma2)));
  }
}

namespace {
// Saturating floor to int: an unbounded region (±max double) or a non-finite coordinate must
// not overflow the conversion (undefined behaviour); far outside is far outside.
int saturated_cell(double c) noexcept {
  constexpr double kLimit = 1e8;                         // cells; differences stay far inside int
  if (!(c > -kLimit)) return -static_cast<int>(kLimit);  // also NaN
  if (c > kLimit) return static_cast<int>(kLimit);
  return static_cast<int>(std::floor(c));
}
}  // namespace

int CorrelationGrid::cell_x(double x_m) const noexcept {
  return saturated_cell((x_m - origin_.x()) * inv_resolution_);
}
int CorrelationGrid::cell_y(double y_m) const noexcept {
  return saturated_cell((y_m - origin_.y()) * inv_resolution_);
}

void CorrelationGrid::build(const std::vector<MapPoint>& points, int levels) {
  const Eigen::Vector2d everywhere = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  build(points, -everywhere, everywhere, levels);
}

void CorrelationGrid::build(const std::vector<MapPoint>& points, const Eigen::Vector2d& region_min,
                            const Eigen::Vector2d& region_max, int levels) {
  points_ = points;
  Eigen::Vector2d lo(std::numeric_limits<double>::max(), std::numeric_limits<double>::max());
  Eigen::Vector2d hi = -lo;
  for (const auto& m : points_) {
    lo = lo.cwiseMin(m.point);
    hi = hi.cwiseMax(m.point);
  }
  if (points_.empty()) lo = hi = Eigen::Vector2d::Zero();
  const double grow = options_.kernel_radius_m + options_.resolution_m;
  lo.array() -= grow;
  hi.array() += grow;
  lo = lo.cwiseMax(region_min);
  hi = hi.cwiseMin(region_max);
  if (!(lo.x() < hi.x() && lo.y() < hi.y())) {
    // Nothing of the map is in the region: a one-cell grid that reads 0.
    hi = lo + Eigen::Vector2d::Constant(options_.resolution_m);
  }
  build_box(lo, hi, levels);
}

void CorrelationGrid::build_box(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, int levels) {
  levels = std::max(1, levels);
  const double res = options_.resolution_m;
  // Level h at x pools [x, x + 2^h): a window starting left of (below) the grid reads 0
  // only if it cannot reach a non-zero cell, hence a border of 2^(levels-1) - 1 zero cells on
  // the low sides.
  const int border = (1 << (levels - 1)) - 1;
  const int max_inner = std::max(1, options_.max_cells_per_side - border);
  auto cells = [&](double extent) {
    return std::clamp(static_cast<int>(std::ceil(extent * inv_resolution_)), 1, max_inner);
  };
  const int inner_w = cells(hi.x() - lo.x());
  const int inner_h = cells(hi.y() - lo.y());
  // Clipped grids stay centred on the box.
  const Eigen::Vector2d centre = 0.5 * (lo + hi);
  origin_ = centre - 0.5 * res * Eigen::Vector2d(inner_w, inner_h) -
            Eigen::Vector2d::Constant(border * res);
  width_ = inner_w + border;
  height_ = inner_h + border;
  const auto n = static_cast<std::size_t>(width_) * static_cast<std::size_t>(height_);

  levels_.resize(static_cast<std::size_t>(levels));
  auto& base = levels_[0];
  base.assign(n, 0);
  nearest_.assign(n, -1);
  const int rad = static_cast<int>(std::ceil(options_.kernel_radius_m * inv_resolution_));
  const double r2max = options_.kernel_radius_m * options_.kernel_radius_m;
  // Squared distance of the nearest point per cell so far: picks nearest_ exactly (the
  // quantised values tie).
  best_d2_.assign(n, std::numeric_limits<float>::infinity());
  for (std::size_t pi = 0; pi < points_.size(); ++pi) {
    const Eigen::Vector2d& q = points_[pi].point;
    const int qx = cell_x(q.x());
    const int qy = cell_y(q.y());
    for (int cy = std::max(0, qy - rad); cy <= std::min(height_ - 1, qy + rad); ++cy) {
      const double dy = origin_.y() + (cy + 0.5) * res - q.y();
      for (int cx = std::max(0, qx - rad); cx <= std::min(width_ - 1, qx + rad); ++cx) {
        const double dx = origin_.x() + (cx + 0.5) * res - q.x();
        const double d2 = dx * dx + dy * dy;
        if (d2 > r2max) continue;
        const std::size_t k = static_cast<std::size_t>(cy) * static_cast<std::size_t>(width_) +
                              static_cast<std::size_t>(cx);
        if (static_cast<float>(d2) >= best_d2_[k]) continue;
        best_d2_[k] = static_cast<float>(d2);
        base[k] = kernel_lut_[static_cast<std::size_t>(d2 * lut_scale_)];
        nearest_[k] = static_cast<std::int32_t>(pi);
      }
    }
  }

  // Level h at (x, y) = max of level 0 over [x, x + 2^h) × [y, y + 2^h), built from level h-1
  // with the window doubling: one shifted max along x, then one along y.
  scratch_.resize(n);
  const auto w = static_cast<std::size_t>(width_);
  for (int h = 1; h < levels; ++h) {
    const int s = 1 << (h - 1);
    const auto& prev = levels_[static_cast<std::size_t>(h - 1)];
    auto& cur = levels_[static_cast<std::size_t>(h)];
    cur.resize(n);
    for (int y = 0; y < height_; ++y) {
      const std::uint8_t* row = prev.data() + static_cast<std::size_t>(y) * w;
      std::uint8_t* out = scratch_.data() + static_cast<std::size_t>(y) * w;
      const int split = std::max(0, width_ - s);
      const auto us = static_cast<std::size_t>(s);
      const auto usplit = static_cast<std::size_t>(split);
      for (std::size_t x = 0; x < usplit; ++x) out[x] = std::max(row[x], row[x + us]);
      for (std::size_t x = usplit; x < w; ++x) out[x] = row[x];
    }
    for (int y = 0; y < height_; ++y) {
      const std::uint8_t* a = scratch_.data() + static_cast<std::size_t>(y) * w;
      std::uint8_t* out = cur.data() + static_cast<std::size_t>(y) * w;
      if (y + s < height_) {
        const std::uint8_t* b = scratch_.data() + static_cast<std::size_t>(y + s) * w;
        for (std::size_t x = 0; x < w; ++x) out[x] = std::max(a[x], b[x]);
      } else {
        std::copy(a, a + w, out);
      }
    }
  }
}

double CorrelationGrid::likelihood(const Eigen::Vector2d& world) const noexcept {
  const double u = (world.x() - origin_.x()) * inv_resolution_ - 0.5;
  const double v = (world.y() - origin_.y()) * inv_resolution_ - 0.5;
  const double fu = std::floor(u);
  const double fv = std::floor(v);
  const int x0 = static_cast<int>(fu);
  const int y0 = static_cast<int>(fv);
  const double ax = u - fu;
  const double ay = v - fv;
  const double v00 = value(0, x0, y0);
  const double v10 = value(0, x0 + 1, y0);
  const double v01 = value(0, x0, y0 + 1);
  const double v11 = value(0, x0 + 1, y0 + 1);
  const double top = v00 + ax * (v10 - v00);
  const double bottom = v01 + ax * (v11 - v01);
  return (top + ay * (bottom - top)) / 255.0;
}

}  // namespace incline::maps::slam2d
