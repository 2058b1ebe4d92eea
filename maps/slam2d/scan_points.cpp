#include "maps/slam2d/scan_points.h"

#include <algorithm>
#include <cmath>

namespace incline::maps::slam2d {

namespace {

// Smallest-eigenvalue eigenvector of a symmetric 2x2 scatter [a b; b c], and the ratio of the
// eigenvalues (small / large). Closed form: no iteration, no allocation.
bool line_normal(double a, double b, double c, Eigen::Vector2d& normal, double& ratio) {
  const double tr = a + c;
  const double det = a * c - b * b;
  const double disc = std::sqrt(std::max(0.0, 0.25 * tr * tr - det));
  const double large = 0.5 * tr + disc;
  const double small = 0.5 * tr - disc;
  if (large <= 0.0) return false;
  ratio = std::max(0.0, small) / large;
  // (A - small I) n = 0 → n ∝ (b, small - a) or (small - c, b), whichever is better conditioned.
  Eigen::Vector2d n1(b, small - a);
  Eigen::Vector2d n2(small - c, b);
  const Eigen::Vector2d& n = n1.squaredNorm() > n2.squaredNorm() ? n1 : n2;
  const double len = n.norm();
  if (len <= 0.0) return false;
  normal = n / len;
  return true;
}

}  // namespace

int level_scan(core::LaserScan& scan, const ScanPointsOptions& options,
               const LaserTilt& tilt) noexcept {
  if (scan.count < 0 || scan.count > core::LaserScan::kMaxBeams) return 0;
  const bool reject_floor = tilt.origin_height_m > 0.0;
  int floor_hits = 0;
  for (int i = 0; i < scan.count; ++i) {
    float& range = scan.ranges_m[static_cast<std::size_t>(i)];
    const auto r = static_cast<double>(range);
    if (!std::isfinite(r) || r <= 0.0) continue;
    const auto a = static_cast<double>(scan.angle(i));
    const Eigen::Vector3d d = tilt.level_R_laser * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    if (reject_floor && tilt.origin_height_m + r * d.z() < options.min_hit_height_m) {
      range = core::LaserScan::kInvalid;
      ++floor_hits;
      continue;
    }
    range = static_cast<float>(r * std::hypot(d.x(), d.y()));
  }
  return floor_hits;
}

ScanPointsStatus extract_scan_points(const core::LaserScan& scan, const ScanPointsOptions& options,
                                     ScanPoints& out, const LaserTilt& tilt) {
  out.clear();
  if (scan.count < 0 || scan.count > core::LaserScan::kMaxBeams) {
    return ScanPointsStatus::kTooManyBeams;
  }
  if (!std::isfinite(scan.angle_min_rad) || !std::isfinite(scan.angle_increment_rad)) {
    return ScanPointsStatus::kBadGeometry;
  }
  const auto sensor_max = static_cast<double>(scan.range_max_m);
  const auto sensor_min = static_cast<double>(scan.range_min_m);
  const double max_range =
      std::min(options.max_range_m,
               std::isfinite(sensor_max) && sensor_max > 0.0 ? sensor_max : options.max_range_m);
  const double min_range =
      std::max(options.min_range_m, std::isfinite(sensor_min) ? sensor_min : 0.0);
  out.points.reserve(static_cast<std::size_t>(scan.count));
  const bool level = tilt.level_R_laser.isIdentity(0.0);
  const bool reject_floor = tilt.origin_height_m > 0.0;
  for (int i = 0; i < scan.count; ++i) {
    const auto r = static_cast<double>(scan.ranges_m[static_cast<std::size_t>(i)]);
    if (!std::isfinite(r) || r < min_range || r > max_range) continue;
    const auto a = static_cast<double>(scan.angle(i));
    if (level && !reject_floor) {
      out.points.emplace_back(r * std::cos(a), r * std::sin(a));
    } else {
      const Eigen::Vector3d d = tilt.level_R_laser * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
      if (reject_floor && tilt.origin_height_m + r * d.z() < options.min_hit_height_m) {
        ++out.floor_hits;
        continue;
      }
      out.points.emplace_back(r * d.x(), r * d.y());
    }
    out.max_point_range_m = std::max(out.max_point_range_m, r);
  }
  const int n = out.size();
  out.normals.assign(static_cast<std::size_t>(n), Eigen::Vector2d::Zero());
  out.has_normal.assign(static_cast<std::size_t>(n), 0);
  const int k = std::max(1, options.normal_half_window);
  for (int i = 0; i < n; ++i) {
    const Eigen::Vector2d& p = out.points[static_cast<std::size_t>(i)];
    const double reach =
        options.normal_neighbour_distance_m + options.normal_neighbour_range_factor * p.norm();
    const double reach2 = reach * reach;
    Eigen::Vector2d sum = Eigen::Vector2d::Zero();
    int m = 0;
    const int lo = std::max(0, i - k);
    const int hi = std::min(n - 1, i + k);
    for (int j = lo; j <= hi; ++j) {
      const Eigen::Vector2d& q = out.points[static_cast<std::size_t>(j)];
      if ((q - p).squaredNorm() > reach2) continue;
      sum += q;
      ++m;
    }
    if (m < 3) continue;
    const Eigen::Vector2d mean = sum / m;
    double a = 0.0;
    double b = 0.0;
    double c = 0.0;
    for (int j = lo; j <= hi; ++j) {
      const Eigen::Vector2d& q = out.points[static_cast<std::size_t>(j)];
      if ((q - p).squaredNorm() > reach2) continue;
      const Eigen::Vector2d d = q - mean;
      a += d.x() * d.x();
      b += d.x() * d.y();
      c += d.y() * d.y();
    }
    Eigen::Vector2d normal;
    double ratio = 1.0;
    if (!line_normal(a, b, c, normal, ratio) || ratio > options.normal_max_eigen_ratio) continue;
    if (normal.dot(p) > 0.0) normal = -normal;  // face the sensor
    out.normals[static_cast<std::size_t>(i)] = normal;
    out.has_normal[static_cast<std::size_t>(i)] = 1;
  }
  if (options.min_point_spacing_m > 0.0 && n > 0 && n > options.thin_above_points) {
    const double s2 = options.min_point_spacing_m * options.min_point_spacing_m;
    std::size_t kept = 1;
    for (std::size_t i = 1; i < out.points.size(); ++i) {
      if ((out.points[i] - out.points[kept - 1]).squaredNorm() < s2) continue;
      out.points[kept] = out.points[i];
      out.normals[kept] = out.normals[i];
      out.has_normal[kept] = out.has_normal[i];
      ++kept;
    }
    out.points.resize(kept);
    out.normals.resize(kept);
    out.has_normal.resize(kept);
  }
  return ScanPointsStatus::kOk;
}

}  // namespace incline::maps::slam2d
