#pragma once
// Test support for the octree and traversability tests and benchmarks: synthetic depth clouds,
// i.e. points sampled on analytic surfaces as a depth camera at a given pose sees them (one ray
// per decimated pixel against convex solids and vertical cylinders), with seeded noise
// σ = k·z². A scene can be built by hand (ramps, stairs, tables, platforms) or from a
// drivers/sim World. Not the simulator's renderer: a small, separate stand-in so that these
// tests do not depend on it.

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <numbers>
#include <random>
#include <variant>
#include <vector>

#include "maps/octree/octree_map.h"

namespace incline::maps::testing {

/// Intersection of half-spaces n·p <= d.
struct Convex {
  std::vector<Eigen::Vector4d> planes;  // (n, d)
};
/// Vertical solid cylinder.
struct VCylinder {
  double cx = 0, cy = 0, r = 0, z0 = 0, z1 = 0;
};

class Scene {
 public:
  void add_box(double x0, double y0, double z0, double x1, double y1, double z1,
               double yaw = 0.0) {
    const double cx = 0.5 * (x0 + x1);
    const double cy = 0.5 * (y0 + y1);
    const double hx = 0.5 * (x1 - x0);
    const double hy = 0.5 * (y1 - y0);
    const double c = std::cos(yaw);
    const double s = std::sin(yaw);
    Convex k;
    const Eigen::Vector2d ax(c, s);
    const Eigen::Vector2d ay(-s, c);
    const Eigen::Vector2d ctr(cx, cy);
    k.planes.emplace_back(ax.x(), ax.y(), 0, ax.dot(ctr) + hx);
    k.planes.emplace_back(-ax.x(), -ax.y(), 0, -ax.dot(ctr) + hx);
    k.planes.emplace_back(ay.x(), ay.y(), 0, ay.dot(ctr) + hy);
    k.planes.emplace_back(-ay.x(), -ay.y(), 0, -ay.dot(ctr) + hy);
    k.planes.emplace_back(0, 0, 1, z1);
    k.planes.emplace_back(0, 0, -1, -z0);
    convex_.push_back(std::move(k));
  }
  /// Solid from z = 0 up to a top rising linearly from z0 at `a` to z1 at `b`.
  void add_ramp(Eigen::Vector2d a, Eigen::Vector2d b, double width, double z0, double z1) {
    const Eigen::Vector2d d = b - a;
    const double len = d.norm();
    const Eigen::Vector2d u = d / len;
    const Eigen::Vector2d v(-u.y(), u.x());
    Convex k;
    k.planes.emplace_back(-u.x(), -u.y(), 0, -u.dot(a));
    k.planes.emplace_back(u.x(), u.y(), 0, u.dot(a) + len);
    k.planes.emplace_back(v.x(), v.y(), 0, v.dot(a) + width / 2);
    k.planes.emplace_back(-v.x(), -v.y(), 0, -v.dot(a) + width / 2);
    k.planes.emplace_back(0, 0, -1, 0.0);
    // z <= z0 + (z1 - z0) * (u·p - u·a) / len
    const double g = (z1 - z0) / len;
    k.planes.emplace_back(-g * u.x(), -g * u.y(), 1, z0 - g * u.dot(a));
    convex_.push_back(std::move(k));
  }
  /// `steps` boxes from `a` to `b`, step k's top at z0 + (k+1)·(z1 - z0)/steps.
  void add_stairs(Eigen::Vector2d a, Eigen::Vector2d b, double width, int steps, double z0,
                  double z1) {
    const Eigen::Vector2d d = b - a;
    const double len = d.norm();
    const double yaw = std::atan2(d.y(), d.x());
    const double run = len / steps;
    for (int k = 0; k < steps; ++k) {
      const Eigen::Vector2d c = a + d * ((k + 0.5) / steps);
      const double top = z0 + (k + 1) * (z1 - z0) / steps;
      add_box(c.x() - run / 2, c.y() - width / 2, 0.0, c.x() + run / 2, c.y() + width / 2, top,
              yaw);
    }
  }
  void add_cylinder(double cx, double cy, double r, double z0, double z1) {
    cyl_.push_back({cx, cy, r, z0, z1});
  }
  void add_table(double cx, double cy, double sx, double sy, double height, double top,
                 double leg_r) {
    add_box(cx - sx / 2, cy - sy / 2, height - top, cx + sx / 2, cy + sy / 2, height);
    for (int i = 0; i < 4; ++i) {
      const double lx = cx + ((i & 1) != 0 ? 1 : -1) * (sx / 2 - leg_r);
      const double ly = cy + ((i & 2) != 0 ? 1 : -1) * (sy / 2 - leg_r);
      add_cylinder(lx, ly, leg_r, 0.0, height - top);
    }
  }
  /// The floor z <= 0 over a big square.
  void add_floor(double x0, double y0, double x1, double y1) {
    add_box(x0, y0, -0.5, x1, y1, 0.0);
  }

  /// Distance along a unit ray to the first surface, or +inf.
  [[nodiscard]] double cast(const Eigen::Vector3d& o, const Eigen::Vector3d& dir) const {
    double best = std::numeric_limits<double>::infinity();
    for (const auto& k : convex_) {
      double t0 = 0.0;
      double t1 = best;
      bool ok = true;
      for (const auto& pl : k.planes) {
        const Eigen::Vector3d n = pl.head<3>();
        const double dn = n.dot(dir);
        const double dist = pl[3] - n.dot(o);
        if (std::abs(dn) < 1e-12) {
          if (dist < 0) {
            ok = false;
            break;
          }
          continue;
        }
        const double t = dist / dn;
        if (dn < 0) {
          t0 = std::max(t0, t);
        } else {
          t1 = std::min(t1, t);
        }
        if (t0 > t1) {
          ok = false;
          break;
        }
      }
      if (ok && t0 > 1e-9 && t0 < best) best = t0;
    }
    for (const auto& c : cyl_) {
      const double ox = o.x() - c.cx;
      const double oy = o.y() - c.cy;
      const double a = dir.x() * dir.x() + dir.y() * dir.y();
      if (a < 1e-12) continue;
      const double b = 2 * (ox * dir.x() + oy * dir.y());
      const double cc = ox * ox + oy * oy - c.r * c.r;
      const double disc = b * b - 4 * a * cc;
      if (disc < 0) continue;
      const double t = (-b - std::sqrt(disc)) / (2 * a);
      if (t <= 1e-9 || t >= best) continue;
      const double z = o.z() + t * dir.z();
      if (z >= c.z0 && z <= c.z1) best = t;
    }
    return best;
  }

 private:
  std::vector<Convex> convex_;
  std::vector<VCylinder> cyl_;
};

/// The depth camera of the spec: Xtion intrinsics decimated, range limits, noise k·z².
struct Camera {
  int width = 160;
  int height = 120;
  double focal_px = 570.3 / 4.0;
  double min_range_m = 0.5;
  double max_range_m = 4.0;
  double noise_k = 1.5e-3;
  double mount_height_m = 0.55;
  double mount_forward_m = 0.0;
  double tilt_down_rad = 15.0 * std::numbers::pi / 180.0;
};

/// Pose of the camera (x forward, y left, z up; REP-103 body axes) for a robot at (x, y, yaw)
/// standing at height z with pitch (nose up positive).
inline Eigen::Isometry3f camera_pose(const Camera& cam, double x, double y, double yaw,
                                     double z = 0.0, double pitch = 0.0) {
  Eigen::Isometry3d base = Eigen::Isometry3d::Identity();
  base.translation() = Eigen::Vector3d(x, y, z);
  base.linear() = (Eigen::AngleAxisd(yaw, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(-pitch, Eigen::Vector3d::UnitY()))
                      .toRotationMatrix();
  Eigen::Isometry3d mount = Eigen::Isometry3d::Identity();
  mount.translation() = Eigen::Vector3d(cam.mount_forward_m, 0, cam.mount_height_m);
  mount.linear() = Eigen::AngleAxisd(cam.tilt_down_rad, Eigen::Vector3d::UnitY()).toRotationMatrix();
  return (base * mount).cast<float>();
}

/// Renders one frame: points in the camera's body frame (x forward), depth-range limited.
inline std::vector<CloudPoint> render(const Scene& scene, const Camera& cam,
                                      const Eigen::Isometry3f& pose, std::mt19937& rng) {
  std::vector<CloudPoint> pts;
  pts.reserve(static_cast<std::size_t>(cam.width * cam.height));
  std::normal_distribution<double> unit(0.0, 1.0);
  const Eigen::Isometry3d p = pose.cast<double>();
  const Eigen::Vector3d o = p.translation();
  for (int v = 0; v < cam.height; ++v) {
    for (int u = 0; u < cam.width; ++u) {
      // Optical ray (right = -y, down = -z in body axes), depth along +x.
      const double rx = 1.0;
      const double ry = -((u + 0.5) - cam.width / 2.0) / cam.focal_px;
      const double rz = -((v + 0.5) - cam.height / 2.0) / cam.focal_px;
      const Eigen::Vector3d body(rx, ry, rz);
      const Eigen::Vector3d dir = (p.linear() * body).normalized();
      const double t = scene.cast(o, dir);
      if (!std::isfinite(t)) continue;
      const double depth = t / body.norm();  // along the optical axis
      if (depth < cam.min_range_m || depth > cam.max_range_m) continue;
      const double noisy = depth + cam.noise_k * depth * depth * unit(rng);
      const Eigen::Vector3d q = body * noisy;
      pts.push_back({static_cast<float>(q.x()), static_cast<float>(q.y()),
                     static_cast<float>(q.z())});
    }
  }
  return pts;
}

/// A pose along a route: x, y, yaw (z and pitch from the terrain are added by the caller).
struct RoutePose {
  double x = 0, y = 0, yaw = 0;
};

/// Poses along a polyline driven at a spacing, turning in place at corners in yaw steps.
inline std::vector<RoutePose> tour(const std::vector<Eigen::Vector2d>& route, double spacing_m,
                                   double yaw_step_rad, double start_yaw = 0.0) {
  std::vector<RoutePose> out;
  double yaw = start_yaw;
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    const Eigen::Vector2d a = route[i];
    const Eigen::Vector2d b = route[i + 1];
    const double target = std::atan2(b.y() - a.y(), b.x() - a.x());
    double dy = std::remainder(target - yaw, 2 * std::numbers::pi);
    const int turns = static_cast<int>(std::ceil(std::abs(dy) / yaw_step_rad));
    for (int k = 1; k <= turns; ++k) out.push_back({a.x(), a.y(), yaw + dy * k / turns});
    yaw = target;
    const double len = (b - a).norm();
    const int n = std::max(1, static_cast<int>(std::ceil(len / spacing_m)));
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
      out.push_back({p.x(), p.y(), yaw});
    }
  }
  out.push_back({route.back().x(), route.back().y(), yaw});
  return out;
}

}  // namespace incline::maps::testing
