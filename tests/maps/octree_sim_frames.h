#pragma once
// Test support for the octree and traversability tests and benchmarks: depth frames of a
// drivers/sim World rendered by the simulator's own depth camera (DepthModel: Xtion intrinsics
// decimated to 160x120 by default, 0.5-4 m, noise 1.5e-3·z²), seen from true poses along a
// route, the robot resting on the terrain (z, pitch, roll from drivers/sim Terrain), as a
// mapping tour with true poses sees them. Also small worlds built in code for the synthetic
// test set (ramps, stairs, tables, drop-offs).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <variant>
#include <vector>

#include <Eigen/Geometry>

#include "drivers/sim/depth_model.h"
#include "drivers/sim/frames.h"
#include "drivers/sim/raycaster.h"
#include "drivers/sim/terrain.h"
#include "drivers/sim/world.h"
#include "maps/octree/octree_map.h"

namespace incline::maps::testing {

/// One rendered frame: points in the camera's optical frame and the camera's pose in the map.
struct SimFrame {
  Eigen::Isometry3f sensor_in_map = Eigen::Isometry3f::Identity();
  std::vector<CloudPoint> points;
};

/// A planar pose along a route.
struct RoutePose {
  double x = 0, y = 0, yaw = 0;
};

/// Poses along a polyline, `spacing_m` apart, turning in place at corners in `yaw_step_rad`
/// steps (as the teleop stand-in drives a mapping route).
inline std::vector<RoutePose> tour(const std::vector<Eigen::Vector2d>& route, double spacing_m,
                                   double yaw_step_rad) {
  std::vector<RoutePose> out;
  if (route.size() < 2) return out;
  double yaw = std::atan2(route[1].y() - route[0].y(), route[1].x() - route[0].x());
  for (std::size_t i = 0; i + 1 < route.size(); ++i) {
    const Eigen::Vector2d a = route[i];
    const Eigen::Vector2d b = route[i + 1];
    const double target = std::atan2(b.y() - a.y(), b.x() - a.x());
    const double dy = std::remainder(target - yaw, 2 * std::numbers::pi);
    const int turns = static_cast<int>(std::ceil(std::abs(dy) / yaw_step_rad));
    for (int k = 1; k <= turns; ++k) out.push_back({a.x(), a.y(), yaw + dy * k / turns});
    yaw = target;
    const int n = std::max(1, static_cast<int>(std::ceil((b - a).norm() / spacing_m)));
    for (int k = 0; k < n; ++k) {
      const Eigen::Vector2d p = a + (b - a) * (static_cast<double>(k) / n);
      out.push_back({p.x(), p.y(), yaw});
    }
  }
  out.push_back({route.back().x(), route.back().y(), yaw});
  return out;
}

/// Renders the world's depth camera at every pose (deterministic for a seed).
class SimRenderer {
 public:
  explicit SimRenderer(const drivers::sim::World& world,
                       const drivers::sim::DepthCameraOptions& camera = {})
      : caster_(world), model_(camera), terrain_(world, {}) {}

  [[nodiscard]] SimFrame render(const RoutePose& p, std::uint64_t seed) const {
    const auto contact = terrain_.contact({p.x, p.y, p.yaw});
    const drivers::sim::Pose3D body{p.x,  p.y, contact.z_m, contact.roll_rad, contact.pitch_rad,
                                    p.yaw};
    const Eigen::Isometry3d world_T_base = body.isometry();
    std::vector<Eigen::Vector3f> pts(static_cast<std::size_t>(model_.intrinsics().width_px) *
                                     static_cast<std::size_t>(model_.intrinsics().height_px));
    const std::size_t n = model_.render_points(caster_, world_T_base, {}, seed, pts);
    SimFrame f;
    f.sensor_in_map = (world_T_base * model_.base_T_optical()).cast<float>();
    f.points.reserve(n);
    for (std::size_t i = 0; i < n; ++i) f.points.push_back({pts[i].x(), pts[i].y(), pts[i].z()});
    return f;
  }

  [[nodiscard]] std::vector<SimFrame> render_tour(const std::vector<RoutePose>& poses,
                                                  std::uint64_t seed) const {
    std::vector<SimFrame> out;
    out.reserve(poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i) out.push_back(render(poses[i], seed + i));
    return out;
  }

 private:
  drivers::sim::RayCaster caster_;
  drivers::sim::DepthModel model_;
  drivers::sim::Terrain terrain_;
};

/// The café mapping route (../shared/spec/tasks-and-reports.md, config/tasks/mapping_tour.yaml).
inline std::vector<Eigen::Vector2d> cafe_route() {
  return {{1, 1},   {7, 1},     {10.6, 3.0}, {10.6, 4.2}, {7, 5},
          {3, 9.2}, {8.5, 9.2}, {11.5, 8},   {11.5, 6.6}};
}

inline std::string source_path(const std::string& rel) {
  return std::string(INCLINE_SOURCE_DIR) + "/" + rel;
}

// --- worlds built in code -------------------------------------------------------------

inline drivers::sim::Primitive prim(
    std::string id, std::variant<drivers::sim::Box, drivers::sim::Ramp, drivers::sim::Stairs,
                                 drivers::sim::Cylinder, drivers::sim::Table>
                        shape) {
  drivers::sim::Primitive p;
  p.id = std::move(id);
  p.shape = std::move(shape);
  return p;
}

/// An empty hall with walls.
inline drivers::sim::World hall(double sx, double sy) {
  namespace sim = drivers::sim;
  sim::World w;
  w.name = "hall";
  w.extent = {sx, sy, 3.0};
  w.primitives.push_back(prim("wall_s", sim::Box{{0, 0, 0}, {sx, 0.1, 3}, 0}));
  w.primitives.push_back(prim("wall_n", sim::Box{{0, sy - 0.1, 0}, {sx, sy, 3}, 0}));
  w.primitives.push_back(prim("wall_w", sim::Box{{0, 0, 0}, {0.1, sy, 3}, 0}));
  w.primitives.push_back(prim("wall_e", sim::Box{{sx - 0.1, 0, 0}, {sx, sy, 3}, 0}));
  return w;
}

}  // namespace incline::maps::testing
