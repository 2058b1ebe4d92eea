#pragma once
// Test support: a drivers/sim World as an octree_scene.h Scene (static primitives only, those
// the depth camera sees), and camera poses along a mapping route with the robot's z and pitch
// from the terrain. The stand-in used until the simulator's own depth renderer is on main.

#include <cmath>
#include <variant>
#include <vector>

#include "drivers/sim/world.h"
#include "drivers/sim/world_truth.h"
#include "tests/maps/octree_scene.h"

namespace incline::maps::testing {

inline Scene scene_from_world(const drivers::sim::World& w) {
  namespace sim = drivers::sim;
  Scene s;
  s.add_floor(-1.0, -1.0, w.extent[0] + 1.0, w.extent[1] + 1.0);
  for (const auto& p : w.primitives) {
    if (p.invisible_to(sim::Sensor::kDepth)) continue;
    if (const auto* b = std::get_if<sim::Box>(&p.shape)) {
      s.add_box(b->min[0], b->min[1], b->min[2], b->max[0], b->max[1], b->max[2], b->yaw_rad);
    } else if (const auto* r = std::get_if<sim::Ramp>(&p.shape)) {
      s.add_ramp({r->start.x_m, r->start.y_m}, {r->end.x_m, r->end.y_m}, r->width_m, r->z0_m,
                 r->z1_m);
    } else if (const auto* st = std::get_if<sim::Stairs>(&p.shape)) {
      // Step k (from the start) has its top at z0 + (k+1)·rise (world.h).
      s.add_stairs({st->start.x_m, st->start.y_m}, {st->end.x_m, st->end.y_m}, st->width_m,
                   st->steps, st->z0_m, st->z1_m);
    } else if (const auto* c = std::get_if<sim::Cylinder>(&p.shape)) {
      s.add_cylinder(c->centre.x_m, c->centre.y_m, c->radius_m, c->z_min_m, c->z_max_m);
    } else if (const auto* t = std::get_if<sim::Table>(&p.shape)) {
      s.add_table(t->centre.x_m, t->centre.y_m, t->size_x_m, t->size_y_m, t->height_m, t->top_m,
                  t->leg_radius_m);
    }
  }
  return s;
}

/// Camera poses along `route` (spacing and yaw steps of the tour), the robot standing on the
/// world's walking surface with the pitch of the surface along its heading.
inline std::vector<Eigen::Isometry3f> tour_camera_poses(const drivers::sim::World& w,
                                                        const Camera& cam,
                                                        const std::vector<Eigen::Vector2d>& route,
                                                        double spacing_m, double yaw_step_rad) {
  std::vector<Eigen::Isometry3f> out;
  for (const auto& p : tour(route, spacing_m, yaw_step_rad)) {
    const double z = drivers::sim::surface_height(w, p.x, p.y);
    const double ahead = 0.15;
    const double z_f = drivers::sim::surface_height(w, p.x + ahead * std::cos(p.yaw),
                                                    p.y + ahead * std::sin(p.yaw));
    const double z_b = drivers::sim::surface_height(w, p.x - ahead * std::cos(p.yaw),
                                                    p.y - ahead * std::sin(p.yaw));
    const double pitch = std::atan2(z_f - z_b, 2 * ahead);
    out.push_back(camera_pose(cam, p.x, p.y, p.yaw, z, pitch));
  }
  return out;
}

/// The café mapping route of ../shared/spec/tasks-and-reports.md.
inline std::vector<Eigen::Vector2d> cafe_route() {
  return {{1, 1}, {7, 1}, {10.6, 3.0}, {10.6, 4.2}, {7, 5}, {3, 9.2}, {8.5, 9.2}, {11.5, 8},
          {11.5, 6.6}};
}

}  // namespace incline::maps::testing
