#include "maps/costmap/local_costmap.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace incline::maps {
namespace {

bool finite_pose(const core::Pose2D& p) noexcept {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}

// REP-103 attitude: R = Rz(yaw) · Ry(pitch) · Rx(roll).
Eigen::Matrix3d rotation(double yaw, double pitch, double roll) noexcept {
  return (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
          Eigen::AngleAxisd(pitch, Eigen::Vector3d::UnitY()) *
          Eigen::AngleAxisd(roll, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

enum class Hit { kObstacle, kGround, kOverhead };

}  // namespace

core::Expected<void> LocalCostmap::init(const LocalCostmapOptions& o) {
  auto bad = [](const std::string& what) { return core::Error{"local costmap: " + what}; };
  if (!(o.resolution_m > 0.0) || !std::isfinite(o.resolution_m)) {
    return bad("resolution_m must be positive");
  }
  if (!(o.width_m >= 2 * o.resolution_m) || !(o.height_m >= 2 * o.resolution_m) ||
      !std::isfinite(o.width_m) || !std::isfinite(o.height_m)) {
    return bad("width_m and height_m must be at least two cells");
  }
  const double cells = (o.width_m / o.resolution_m) * (o.height_m / o.resolution_m);
  if (cells > 4.0e6) return bad("window too large (more than 4 million cells)");
  if (!(o.footprint_radius_m >= 0.0)) return bad("footprint_radius_m must be >= 0");
  if (!(o.inflation_radius_m >= o.footprint_radius_m)) {
    return bad("inflation_radius_m must be >= footprint_radius_m");
  }
  if (!(o.cost_scaling_per_m >= 0.0)) return bad("cost_scaling_per_m must be >= 0");
  if (!(o.mark_range_max_m >= 0.0) || !(o.raytrace_range_max_m >= 0.0)) {
    return bad("mark and raytrace ranges must be >= 0");
  }
  if (!(o.obstacle_timeout_s >= 0.0)) return bad("obstacle_timeout_s must be >= 0");
  if (!(o.slope.ground_tolerance_m >= 0.0) || !(o.slope.tolerance_per_m_rad >= 0.0) ||
      !(o.slope.max_obstacle_height_m > 0.0)) {
    return bad("slope tolerances must be >= 0 and max_obstacle_height_m > 0");
  }
  const auto& l = o.laser;
  if (!std::isfinite(l.x_m + l.y_m + l.z_m + l.yaw_rad + l.pitch_rad)) {
    return bad("laser mount must be finite");
  }
  o_ = o;
  geometry_ = GridGeometry{};
  geometry_.width = static_cast<int>(std::lround(o.width_m / o.resolution_m));
  geometry_.height = static_cast<int>(std::lround(o.height_m / o.resolution_m));
  geometry_.resolution_m = o.resolution_m;
  const auto n = geometry_.size();
  obstacle_.assign(n, 0);
  obstacle_tmp_.assign(n, 0);
  seen_s_.assign(n, 0.0f);
  seen_tmp_.assign(n, 0.0f);
  lethal_.assign(n, 0);
  cost_.assign(n, cost::kFree);
  distance_.reset(geometry_);
  mark_x_.assign(static_cast<std::size_t>(core::LaserScan::kMaxBeams), -1);
  mark_y_.assign(static_cast<std::size_t>(core::LaserScan::kMaxBeams), -1);
  placed_ = false;
  have_stamp_base_ = false;
  return {};
}

void LocalCostmap::clear_obstacles() noexcept {
  std::fill(obstacle_.begin(), obstacle_.end(), std::uint8_t{0});
}

void LocalCostmap::move_window(const core::Pose2D& pose) noexcept {
  const double res = o_.resolution_m;
  const long ix = static_cast<long>(std::floor((pose.x_m - 0.5 * o_.width_m) / res));
  const long iy = static_cast<long>(std::floor((pose.y_m - 0.5 * o_.height_m) / res));
  const int w = geometry_.width;
  const int h = geometry_.height;
  if (!placed_) {
    clear_obstacles();
    placed_ = true;
  } else if (ix != origin_ix_ || iy != origin_iy_) {
    // Keep the marks that stay inside: new cell (x, y) was old cell (x + dx, y + dy).
    const long dx = ix - origin_ix_;
    const long dy = iy - origin_iy_;
    for (int y = 0; y < h; ++y) {
      for (int x = 0; x < w; ++x) {
        const long ox = x + dx;
        const long oy = y + dy;
        const auto ni =
            static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
        if (ox >= 0 && oy >= 0 && ox < w && oy < h) {
          const auto oi = static_cast<std::size_t>(oy) * static_cast<std::size_t>(w) +
                          static_cast<std::size_t>(ox);
          obstacle_tmp_[ni] = obstacle_[oi];
          seen_tmp_[ni] = seen_s_[oi];
        } else {
          obstacle_tmp_[ni] = 0;
          seen_tmp_[ni] = 0.0f;
        }
      }
    }
    obstacle_.swap(obstacle_tmp_);
    seen_s_.swap(seen_tmp_);
  }
  origin_ix_ = ix;
  origin_iy_ = iy;
  geometry_.origin = {static_cast<double>(ix) * res, static_cast<double>(iy) * res, 0.0};
}

void LocalCostmap::clear_ray(int x0, int y0, int x1, int y1, bool include_end) noexcept {
  // Bresenham from the laser cell; the window is convex and the start inside it, so the first
  // step outside ends the ray.
  const int w = geometry_.width;
  const int h = geometry_.height;
  const int dx = std::abs(x1 - x0);
  const int dy = -std::abs(y1 - y0);
  const int sx = x0 < x1 ? 1 : -1;
  const int sy = y0 < y1 ? 1 : -1;
  int err = dx + dy;
  int x = x0;
  int y = y0;
  while (true) {
    const bool end = x == x1 && y == y1;
    if (end && !include_end) return;
    if (x < 0 || y < 0 || x >= w || y >= h) return;
    obstacle_[static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
              static_cast<std::size_t>(x)] = 0;
    if (end) return;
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
}

void LocalCostmap::insert_scan(const RobotAttitude& robot, const core::LaserScan& scan,
                               double stamp_s, CostmapUpdateResult& r) noexcept {
  const auto& p = robot.pose;
  double z_base = robot.z_m;
  if (!std::isfinite(z_base)) {
    z_base = 0.0;
    if (ground_ != nullptr) {
      const float g = ground_->height_at(p.x_m, p.y_m);
      if (std::isfinite(g)) z_base = static_cast<double>(g);
    }
  }
  const Eigen::Matrix3d rb = rotation(p.yaw_rad, robot.pitch_rad, robot.roll_rad);
  const Eigen::Matrix3d rl = rb * rotation(o_.laser.yaw_rad, o_.laser.pitch_rad, 0.0);
  const Eigen::Vector3d origin = Eigen::Vector3d(p.x_m, p.y_m, z_base) +
                                 rb * Eigen::Vector3d(o_.laser.x_m, o_.laser.y_m, o_.laser.z_m);
  const auto lc = geometry_.world_to_cell(origin.x(), origin.y());
  if (!geometry_.contains(lc)) return;  // a mount outside the window: nothing sensible to do
  const bool slope = o_.slope.enabled && ground_ != nullptr;

  // Pass 1: clear along every beam and remember the cells to mark; pass 2 marks, so a beam
  // grazing past an obstacle never erases what another beam of the same scan hit.
  int marks = 0;
  for (int i = 0; i < scan.count; ++i) {
    if (!scan.valid(i)) continue;
    ++r.beams_used;
    const double rng = static_cast<double>(scan.ranges_m[static_cast<std::size_t>(i)]);
    const double a = static_cast<double>(scan.angle(i));
    const Eigen::Vector3d dir = rl * Eigen::Vector3d(std::cos(a), std::sin(a), 0.0);
    const Eigen::Vector3d hit = origin + rng * dir;
    Hit kind = Hit::kObstacle;
    if (slope) {
      const float g = ground_->height_at(hit.x(), hit.y());
      const auto k = ground_->kind_at(hit.x(), hit.y());
      if (std::isfinite(g)) {
        const double dz = hit.z() - static_cast<double>(g);
        const double tol = o_.slope.ground_tolerance_m + o_.slope.tolerance_per_m_rad * rng;
        if ((k == GroundKind::kFloor || k == GroundKind::kRamp) && std::fabs(dz) <= tol) {
          kind = Hit::kGround;
        } else if (dz > o_.slope.max_obstacle_height_m) {
          kind = Hit::kOverhead;
        }
      }
    }
    if (kind == Hit::kGround) ++r.ground_hits;
    if (kind == Hit::kOverhead) ++r.overhead_hits;
    const double hx = hit.x() - origin.x();
    const double hy = hit.y() - origin.y();
    const double d2 = std::hypot(hx, hy);
    CellIndex end{};
    bool include_end = kind != Hit::kObstacle;
    if (d2 > o_.raytrace_range_max_m) {
      const double s = o_.raytrace_range_max_m / d2;
      end = geometry_.world_to_cell(origin.x() + s * hx, origin.y() + s * hy);
      include_end = true;
    } else {
      end = geometry_.world_to_cell(hit.x(), hit.y());
    }
    clear_ray(lc.x, lc.y, end.x, end.y, include_end);
    if (kind == Hit::kObstacle && d2 <= o_.mark_range_max_m) {
      const auto hc = geometry_.world_to_cell(hit.x(), hit.y());
      if (geometry_.contains(hc)) {
        mark_x_[static_cast<std::size_t>(marks)] = hc.x;
        mark_y_[static_cast<std::size_t>(marks)] = hc.y;
        ++marks;
      }
    }
  }
  const auto stamp = static_cast<float>(stamp_s - stamp_base_s_);
  for (int k = 0; k < marks; ++k) {
    const auto idx = geometry_.index(
        {mark_x_[static_cast<std::size_t>(k)], mark_y_[static_cast<std::size_t>(k)]});
    obstacle_[idx] = 1;
    seen_s_[idx] = stamp;
  }
  r.marked = marks;
}

void LocalCostmap::expire(double stamp_s, CostmapUpdateResult& r) noexcept {
  if (!(o_.obstacle_timeout_s > 0.0)) return;
  const double now = stamp_s - stamp_base_s_;
  for (std::size_t i = 0; i < obstacle_.size(); ++i) {
    if (obstacle_[i] != 0 && now - static_cast<double>(seen_s_[i]) > o_.obstacle_timeout_s) {
      obstacle_[i] = 0;
      ++r.expired;
    }
  }
}

void LocalCostmap::compute_costs(CostmapUpdateResult& r) noexcept {
  const int w = geometry_.width;
  const int h = geometry_.height;
  int lethal = 0;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const auto i =
          static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
      bool l = obstacle_[i] != 0;
      if (!l && static_map_ != nullptr) {
        double wx = 0.0;
        double wy = 0.0;
        geometry_.cell_to_world({x, y}, wx, wy);
        const auto v = static_map_->get(static_map_->geometry().world_to_cell(wx, wy));
        l = v >= 50 || (o_.static_unknown_is_lethal && v < 0);
      }
      lethal_[i] = l ? 1 : 0;
      lethal += l ? 1 : 0;
    }
  }
  distance_.compute_from_mask(lethal_.data());
  const auto& d = distance_.data();
  const double r_in = o_.footprint_radius_m;
  for (std::size_t i = 0; i < cost_.size(); ++i) {
    const double di = static_cast<double>(d[i]);
    std::uint8_t c = cost::kFree;
    if (lethal_[i] != 0) {
      c = cost::kLethal;
    } else if (di <= r_in) {
      c = cost::kInscribed;
    } else if (di <= o_.inflation_radius_m) {
      c = static_cast<std::uint8_t>(
          std::lround(cost::kMaxInflated * std::exp(-o_.cost_scaling_per_m * (di - r_in))));
    }
    cost_[i] = c;
  }
  r.lethal_cells = lethal;
}

CostmapUpdateResult LocalCostmap::update_without_scan(const RobotAttitude& robot,
                                                      double stamp_s) noexcept {
  CostmapUpdateResult r;
  if (!initialized()) return r;
  if (!finite_pose(robot.pose) || !std::isfinite(robot.pitch_rad) ||
      !std::isfinite(robot.roll_rad) || !std::isfinite(stamp_s)) {
    r.status = CostmapStatus::kInvalidPose;
    return r;
  }
  if (!have_stamp_base_) {
    stamp_base_s_ = stamp_s;
    have_stamp_base_ = true;
  }
  move_window(robot.pose);
  expire(stamp_s, r);
  compute_costs(r);
  r.status = CostmapStatus::kOk;
  return r;
}

CostmapUpdateResult LocalCostmap::update(const RobotAttitude& robot, const core::LaserScan& scan,
                                         double stamp_s) noexcept {
  CostmapUpdateResult r;
  if (!initialized()) return r;
  if (!finite_pose(robot.pose) || !std::isfinite(robot.pitch_rad) ||
      !std::isfinite(robot.roll_rad) || !std::isfinite(stamp_s)) {
    r.status = CostmapStatus::kInvalidPose;
    return r;
  }
  if (scan.count < 0 || scan.count > core::LaserScan::kMaxBeams ||
      !std::isfinite(scan.angle_min_rad) || !std::isfinite(scan.angle_increment_rad)) {
    r.status = CostmapStatus::kInvalidScan;
    return r;
  }
  if (!have_stamp_base_) {
    stamp_base_s_ = stamp_s;
    have_stamp_base_ = true;
  }
  move_window(robot.pose);
  insert_scan(robot, scan, stamp_s, r);
  expire(stamp_s, r);
  compute_costs(r);
  r.status = CostmapStatus::kOk;
  return r;
}

std::uint8_t LocalCostmap::cost(CellIndex c) const noexcept {
  return geometry_.contains(c) ? cost_[geometry_.index(c)] : cost::kLethal;
}

std::uint8_t LocalCostmap::cost_at_world(double x_m, double y_m) const noexcept {
  return cost(geometry_.world_to_cell(x_m, y_m));
}

double LocalCostmap::distance_at_world(double x_m, double y_m) const noexcept {
  return static_cast<double>(distance_.distance_m(geometry_.world_to_cell(x_m, y_m)));
}

bool LocalCostmap::obstacle_marked(CellIndex c) const noexcept {
  return geometry_.contains(c) && obstacle_[geometry_.index(c)] != 0;
}

bool LocalCostmap::obstacle_marked_at_world(double x_m, double y_m) const noexcept {
  return obstacle_marked(geometry_.world_to_cell(x_m, y_m));
}

}  // namespace incline::maps
