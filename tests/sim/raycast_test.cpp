// Ray casting, the laser and the depth camera against analytic answers in the café and in
// small worlds, and against an independent ray-marching reference.
#include <cmath>
#include <cstring>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "drivers/sim/depth_model.h"
#include "drivers/sim/laser_model.h"
#include "drivers/sim/noise.h"
#include "drivers/sim/raycaster.h"
#include "drivers/sim/world.h"

namespace incline::drivers::sim {
namespace {

const std::string kCafe = std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml";
constexpr double kDeg = std::numbers::pi / 180.0;

World cafe() {
  auto w = load_world(kCafe);
  EXPECT_TRUE(w) << w.error();
  return *w;
}

World small(const std::string& prims) {
  auto w = parse_world(
      "name: t\nextent: [10, 10, 3]\nprimitives:" + (prims.empty() ? " []\n" : "\n" + prims),
      "t.yaml");
  EXPECT_TRUE(w) << w.error();
  return *w;
}

Ray ray(double x, double y, double z, double dx, double dy, double dz) {
  Ray r;
  r.origin = {x, y, z};
  r.direction = Eigen::Vector3d(dx, dy, dz).normalized();
  return r;
}

int prim(const World& w, const char* id) {
  for (std::size_t i = 0; i < w.primitives.size(); ++i) {
    if (w.primitives[i].id == id) return static_cast<int>(i);
  }
  return -2;
}

TEST(Noise, ZigguratNormalHasTheMomentsAndTailsOfAGaussian) {
  Rng rng(123);
  constexpr int kN = 2'000'000;
  double s1 = 0, s2 = 0, s4 = 0;
  int beyond1 = 0, beyond3 = 0;
  for (int i = 0; i < kN; ++i) {
    const double x = rng.normal();
    s1 += x;
    s2 += x * x;
    s4 += x * x * x * x;
    beyond1 += std::abs(x) > 1.0;
    beyond3 += std::abs(x) > 3.0;
  }
  EXPECT_NEAR(s1 / kN, 0.0, 0.003);
  EXPECT_NEAR(s2 / kN, 1.0, 0.004);
  EXPECT_NEAR(s4 / kN, 3.0, 0.03);
  EXPECT_NEAR(static_cast<double>(beyond1) / kN, 0.317311, 0.0015);
  EXPECT_NEAR(static_cast<double>(beyond3) / kN, 0.0026998, 0.0001);
  // Streams: same seed same sequence; different streams differ.
  Rng a(5, NoiseStream::kLaser);
  Rng b(5, NoiseStream::kLaser);
  Rng c(5, NoiseStream::kDepth);
  EXPECT_EQ(a.normal(), b.normal());
  EXPECT_NE(a.normal(), c.normal());
}

TEST(RayCaster, DecomposesTheCafe) {
  const World w = cafe();
  const RayCaster rc(w);
  // 4 walls + platform + ramp + 3 steps + column + 2 x (4 legs + top) + glass.
  EXPECT_EQ(rc.piece_count(), 21u);
  EXPECT_EQ(rc.cell_count(), 26u * 20u);  // 0.5 m cells
}

TEST(RayCaster, HorizontalRayMeetsTheRampWhereItsSurfaceReachesTheRayHeight) {
  const World w = cafe();
  const RayCaster rc(w);
  const double k = 0.36 / 4.32;  // rise per metre
  for (double z : {0.10, 0.30, 0.35}) {
    const auto h = rc.cast(ray(1.0, 9.2, z, 1, 0, 0), 30.0, Visibility::kLaser);
    ASSERT_EQ(h.kind, HitKind::kPrimitive) << z;
    EXPECT_EQ(h.index, prim(w, "ramp"));
    EXPECT_NEAR(h.range_m, 4.18 + z / k - 1.0, 1e-9) << z;
  }
  // Just above the platform top the ray flies over ramp and platform to the east wall.
  const auto over = rc.cast(ray(1.0, 9.2, 0.37, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(over.index, prim(w, "wall_e"));
  EXPECT_NEAR(over.range_m, 12.9 - 1.0, 1e-9);
}

TEST(RayCaster, DownwardRayMeetsTheRampSurface) {
  const World w = cafe();
  const RayCaster rc(w);
  const double surface = 0.36 * (6.0 - 4.18) / 4.32;
  const auto h = rc.cast(ray(6.0, 9.2, 2.0, 0, 0, -1), 30.0, Visibility::kDepth);
  EXPECT_EQ(h.index, prim(w, "ramp"));
  EXPECT_NEAR(h.range_m, 2.0 - surface, 1e-9);
  // A slanted ray: solve o.z + t·dz = a + k·(o.x + t·dx - 4.18) for t.
  const Ray r = ray(5.0, 9.2, 1.0, 1, 0, -1);
  const double k = 0.36 / 4.32;
  const double dx = r.direction.x();
  const double dz = r.direction.z();
  const double t = (k * (5.0 - 4.18) - 1.0) / (dz - k * dx);
  EXPECT_NEAR(rc.cast(r, 30.0, Visibility::kDepth).range_m, t, 1e-9);
}

TEST(RayCaster, TheRampsOpenSideIsAWallOnlyBelowItsSurface) {
  const World w = cafe();
  const RayCaster rc(w);
  const double height_at_7 = 0.36 * (7.0 - 4.18) / 4.32;  // 0.235 m
  const auto below = rc.cast(ray(7.0, 8.0, height_at_7 - 0.01, 0, 1, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(below.index, prim(w, "ramp"));
  EXPECT_NEAR(below.range_m, 0.6, 1e-9);  // south side face at y = 8.6
  const auto above = rc.cast(ray(7.0, 8.0, height_at_7 + 0.01, 0, 1, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(above.index, prim(w, "wall_n"));
  EXPECT_NEAR(above.range_m, 1.9, 1e-9);
}

TEST(RayCaster, TableLegsAndTop) {
  const World w = cafe();
  const RayCaster rc(w);
  const int table = prim(w, "table_1");
  // Leg centres at (3 ± 0.37, 3 ± 0.37), radius 0.03.
  const auto leg = rc.cast(ray(2.0, 2.63, 0.30, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(leg.index, table);
  EXPECT_EQ(leg.part, 0);
  EXPECT_NEAR(leg.range_m, 0.60, 1e-9);
  // Off the leg axis by 0.029 m: the chord.
  const auto chord = rc.cast(ray(2.0, 2.63 + 0.029, 0.30, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(chord.index, table);
  EXPECT_NEAR(chord.range_m, 0.63 - std::sqrt(0.03 * 0.03 - 0.029 * 0.029), 1e-9);
  // 0.031 m off: misses both legs of that row and the laser reaches the east wall.
  const auto miss = rc.cast(ray(2.0, 2.63 + 0.031, 0.30, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(miss.index, prim(w, "wall_e"));
  EXPECT_NEAR(miss.range_m, 10.9, 1e-9);
  // Between the legs under the top (0.71 m) nothing; in the top slab its edge.
  const auto under = rc.cast(ray(2.0, 3.0, 0.70, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_NE(under.index, table);
  const auto top = rc.cast(ray(2.0, 3.0, 0.72, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(top.index, table);
  EXPECT_EQ(top.part, 4);
  EXPECT_NEAR(top.range_m, 0.60, 1e-9);
}

TEST(RayCaster, StairRisers) {
  const World w = cafe();
  const RayCaster rc(w);
  const int stairs = prim(w, "stairs");
  struct Case {
    double z;
    int step;
    double range;
  };
  // Risers at y = 5.1, 5.4, 5.7 with tops 0.12, 0.24, 0.36.
  for (const Case c : {Case{0.06, 0, 1.1}, Case{0.119, 0, 1.1}, Case{0.121, 1, 1.4},
                       Case{0.18, 1, 1.4}, Case{0.30, 2, 1.7}}) {
    const auto h = rc.cast(ray(10.6, 4.0, c.z, 0, 1, 0), 30.0, Visibility::kLaser);
    EXPECT_EQ(h.index, stairs) << c.z;
    EXPECT_EQ(h.part, c.step) << c.z;
    EXPECT_NEAR(h.range_m, c.range, 1e-9) << c.z;
  }
  const auto over = rc.cast(ray(10.6, 4.0, 0.40, 0, 1, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(over.index, prim(w, "wall_n"));
  EXPECT_NEAR(over.range_m, 5.9, 1e-9);
  // A tread from above: step 1 top at 0.24.
  const auto tread = rc.cast(ray(10.6, 5.55, 1.0, 0, 0, -1), 30.0, Visibility::kDepth);
  EXPECT_EQ(tread.part, 1);
  EXPECT_NEAR(tread.range_m, 0.76, 1e-9);
}

TEST(RayCaster, GlassIsSeeThroughForTheLaserOnly) {
  const World w = cafe();
  const RayCaster rc(w);
  const Ray r = ray(1.0, 5.0, 0.3, 0, 1, 0);
  const auto laser = rc.cast(r, 30.0, Visibility::kLaser);
  EXPECT_EQ(laser.index, prim(w, "wall_n"));
  EXPECT_NEAR(laser.range_m, 4.9, 1e-9);
  const auto depth = rc.cast(r, 30.0, Visibility::kDepth);
  EXPECT_EQ(depth.index, prim(w, "glass"));
  EXPECT_NEAR(depth.range_m, 1.0, 1e-9);
  EXPECT_EQ(rc.cast(r, 30.0, Visibility::kSolid).index, prim(w, "glass"));
  // Beyond the glass pane's end (x > 1.5) the laser and the depth camera agree.
  const Ray past = ray(1.6, 5.0, 0.3, 0, 1, 0);
  EXPECT_EQ(rc.cast(past, 30.0, Visibility::kDepth).index, prim(w, "wall_n"));
}

TEST(RayCaster, ColumnFloorAndRangeLimit) {
  const World w = cafe();
  const RayCaster rc(w);
  const auto col = rc.cast(ray(1.0, 7.5, 1.0, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(col.index, prim(w, "column"));
  EXPECT_NEAR(col.range_m, 0.8, 1e-9);
  const auto floor = rc.cast(ray(5.0, 2.0, 0.5, 1, 0, -1), 30.0, Visibility::kDepth);
  EXPECT_EQ(floor.kind, HitKind::kFloor);
  EXPECT_NEAR(floor.range_m, 0.5 * std::sqrt(2.0), 1e-9);
  // Below the range limit a hit; just above it none.
  EXPECT_TRUE(rc.cast(ray(1.0, 7.5, 1.0, 1, 0, 0), 0.8001, Visibility::kLaser).hit());
  EXPECT_FALSE(rc.cast(ray(1.0, 7.5, 1.0, 1, 0, 0), 0.7999, Visibility::kLaser).hit());
  // Upward rays out of the roofless world hit nothing.
  EXPECT_FALSE(rc.cast(ray(5.0, 5.0, 1.0, 0, 0, 1), 30.0, Visibility::kLaser).hit());
}

TEST(RayCaster, YawedBoxAndFloatingBox) {
  const World w = small(
      "  - box: {min: [4, 4, 0], max: [6, 6, 1], yaw: 0.7853981633974483}\n"
      "  - box: {min: [1, 8, 0.5], max: [2, 9, 1.0]}\n");
  const RayCaster rc(w);
  // A 2 m square turned 45°: its corner points at the ray, sqrt(2) from the centre.
  const auto h = rc.cast(ray(1.0, 5.0, 0.5, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(h.index, 0);
  EXPECT_NEAR(h.range_m, 4.0 - std::sqrt(2.0), 1e-9);
  // The floating box: under it (z 0.4) nothing, through it (z 0.6) its face.
  EXPECT_FALSE(rc.cast(ray(0.5, 8.5, 0.4, 1, 0, 0), 30.0, Visibility::kLaser).hit());
  const auto f = rc.cast(ray(0.5, 8.5, 0.6, 1, 0, 0), 30.0, Visibility::kLaser);
  EXPECT_EQ(f.index, 1);
  EXPECT_NEAR(f.range_m, 0.5, 1e-9);
}

TEST(RayCaster, ActorsAreCylindersSeenByEverySensor) {
  const World w = cafe();
  const RayCaster rc(w);
  ActorSet actors(w);
  actors.update(5.0);  // before start_s: absent
  EXPECT_TRUE(actors.discs().empty());
  actors.update(6.0);  // at (2, 5)
  ASSERT_EQ(actors.discs().size(), 1u);
  for (auto v : {Visibility::kLaser, Visibility::kDepth}) {
    const auto h = rc.cast(ray(0.5, 5.0, 1.0, 1, 0, 0), 30.0, v, actors.discs());
    EXPECT_EQ(h.kind, HitKind::kActor);
    EXPECT_EQ(h.index, 0);
    EXPECT_NEAR(h.range_m, 1.25, 1e-9);
  }
  // Above the head (1.7 m) the ray passes.
  EXPECT_NE(rc.cast(ray(0.5, 5.0, 1.75, 1, 0, 0), 30.0, Visibility::kLaser, actors.discs()).kind,
            HitKind::kActor);
  auto none = ActorSet::with_active(w, {});
  ASSERT_TRUE(none);
  none->update(6.0);
  EXPECT_TRUE(none->discs().empty());
  EXPECT_FALSE(ActorSet::with_active(w, {"ghost"}));
}

// Independent reference: is a point inside any solid? Straight from the world definitions.
bool inside(const World& w, const Eigen::Vector3d& p, Visibility vis) {
  if (p.z() < 0.0) return p.x() >= 0 && p.y() >= 0 && p.x() <= w.extent[0] && p.y() <= w.extent[1];
  for (const auto& pr : w.primitives) {
    if ((pr.see_through & static_cast<std::uint8_t>(vis)) != 0) continue;
    auto strip = [&](core::Point2D a, core::Point2D b, double width, double& u, double& len) {
      len = std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
      const double ux = (b.x_m - a.x_m) / len;
      const double uy = (b.y_m - a.y_m) / len;
      u = (p.x() - a.x_m) * ux + (p.y() - a.y_m) * uy;
      const double v = -(p.x() - a.x_m) * uy + (p.y() - a.y_m) * ux;
      return u >= 0 && u <= len && std::abs(v) <= width / 2;
    };
    if (const auto* b = std::get_if<Box>(&pr.shape)) {
      const double cx = (b->min[0] + b->max[0]) / 2;
      const double cy = (b->min[1] + b->max[1]) / 2;
      const double lx = std::cos(b->yaw_rad) * (p.x() - cx) + std::sin(b->yaw_rad) * (p.y() - cy);
      const double ly = -std::sin(b->yaw_rad) * (p.x() - cx) + std::cos(b->yaw_rad) * (p.y() - cy);
      if (std::abs(lx) <= (b->max[0] - b->min[0]) / 2 &&
          std::abs(ly) <= (b->max[1] - b->min[1]) / 2 && p.z() >= b->min[2] && p.z() <= b->max[2]) {
        return true;
      }
    } else if (const auto* r = std::get_if<Ramp>(&pr.shape)) {
      double u = 0;
      double len = 0;
      if (strip(r->start, r->end, r->width_m, u, len) &&
          p.z() <= r->z0_m + (r->z1_m - r->z0_m) * u / len) {
        return true;
      }
    } else if (const auto* s = std::get_if<Stairs>(&pr.shape)) {
      double u = 0;
      double len = 0;
      if (strip(s->start, s->end, s->width_m, u, len)) {
        const int k = std::min(s->steps - 1, static_cast<int>(u / (len / s->steps)));
        if (p.z() <= s->z0_m + (k + 1) * s->rise_m()) return true;
      }
    } else if (const auto* c = std::get_if<Cylinder>(&pr.shape)) {
      if (std::hypot(p.x() - c->centre.x_m, p.y() - c->centre.y_m) <= c->radius_m &&
          p.z() >= c->z_min_m && p.z() <= c->z_max_m) {
        return true;
      }
    } else if (const auto* t = std::get_if<Table>(&pr.shape)) {
      const double dx = std::abs(p.x() - t->centre.x_m);
      const double dy = std::abs(p.y() - t->centre.y_m);
      if (dx <= t->size_x_m / 2 && dy <= t->size_y_m / 2 && p.z() <= t->height_m &&
          p.z() >= t->height_m - t->top_m) {
        return true;
      }
      const double lx = t->size_x_m / 2 - t->leg_radius_m;
      const double ly = t->size_y_m / 2 - t->leg_radius_m;
      if (std::hypot(dx - lx, dy - ly) <= t->leg_radius_m && p.z() <= t->height_m - t->top_m) {
        return true;
      }
    }
  }
  return false;
}

class RayMarch : public ::testing::TestWithParam<std::size_t> {};

// Both search strategies (piece by piece, grid walk) against the reference.
INSTANTIATE_TEST_SUITE_P(Search, RayMarch, ::testing::Values(std::size_t{1000}, std::size_t{0}));

TEST_P(RayMarch, AgreesWithRayMarchingOnRandomRays) {
  const World w = cafe();
  RayCaster::Options opt;
  opt.brute_force_max_pieces = GetParam();
  const RayCaster rc(w, opt);
  Rng rng(42);
  int hits = 0;
  for (int i = 0; i < 600; ++i) {
    // One draw per statement: argument evaluation order differs between compilers.
    const double ox = rng.uniform(0.2, 12.8);
    const double oy = rng.uniform(0.2, 9.8);
    const double oz = rng.uniform(0.05, 1.2);
    const Eigen::Vector3d o(ox, oy, oz);
    if (inside(w, o, Visibility::kSolid)) continue;
    const double az = rng.uniform(-std::numbers::pi, std::numbers::pi);
    const double el = rng.uniform(-0.6, 0.3);
    Ray r;
    r.origin = o;
    r.direction = {std::cos(el) * std::cos(az), std::cos(el) * std::sin(az), std::sin(el)};
    const auto vis = i % 2 == 0 ? Visibility::kLaser : Visibility::kDepth;
    const auto h = rc.cast(r, 20.0, vis);
    // March in 4 mm steps, then bisect the first step that ends inside a solid.
    double t_ref = -1.0;
    constexpr double kStep = 0.004;
    for (double t = kStep; t < 20.0; t += kStep) {
      if (inside(w, o + t * r.direction, vis)) {
        double lo = t - kStep;
        double hi = t;
        for (int b = 0; b < 30; ++b) {
          const double mid = 0.5 * (lo + hi);
          (inside(w, o + mid * r.direction, vis) ? hi : lo) = mid;
        }
        t_ref = hi;
        break;
      }
      const Eigen::Vector3d q = o + t * r.direction;
      if (q.z() > 3.0 || q.x() < 0 || q.y() < 0 || q.x() > 13 || q.y() > 10) break;
    }
    if (t_ref < 0) {
      EXPECT_FALSE(h.hit()) << "ray " << i << " range " << h.range_m;
    } else {
      ++hits;
      ASSERT_TRUE(h.hit()) << "ray " << i << " ref " << t_ref;
      // The march may step over a sliver thinner than a step; allow that much.
      EXPECT_NEAR(h.range_m, t_ref, kStep + 1e-6) << "ray " << i;
    }
  }
  EXPECT_GT(hits, 400);
}

TEST(Laser, LevelScanSeesWallsAndLegsOnlyAtItsHeight) {
  const World w = cafe();
  const RayCaster rc(w);
  const LaserModel laser(LaserOptions{});
  // Robot at (2, 1.5) facing +y (north); the laser is 0.15 m ahead of the axle, at
  // (2, 1.65, 0.30), and its forward beam (540) meets the column at (2, 7.5).
  const Pose3D robot{2.0, 1.5, 0.0, 0.0, 0.0, std::numbers::pi / 2};
  const auto fwd = laser.cast_beam(rc, robot.isometry(), 540, {});
  EXPECT_EQ(fwd.index, prim(w, "column"));
  EXPECT_NEAR(fwd.range_m, 7.5 - 0.2 - 1.65, 1e-9);
  // Beam 0 points 135° clockwise from forward: south-east.
  EXPECT_EQ(laser.cast_beam(rc, robot.isometry(), 0, {}).index, prim(w, "wall_s"));
  EXPECT_NEAR(laser.cast_beam(rc, robot.isometry(), 0, {}).range_m, (1.65 - 0.1) * std::sqrt(2.0),
              1e-9);
}

TEST(Laser, FollowsPitchSoATiltedLaserHitsTheFloorOrTheRamp) {
  const World w = cafe();
  const RayCaster rc(w);
  const LaserModel laser(LaserOptions{});
  const double slope = std::atan(0.36 / 4.32);
  // On the floor west of the ramp, level: the forward beam meets the ramp where it is 0.30 m
  // high (x = 4.18 + 3.6).
  const Pose3D level{2.0, 9.2, 0.0, 0.0, 0.0, 0.0};
  const auto a = laser.cast_beam(rc, level.isometry(), 540, {});
  EXPECT_EQ(a.index, prim(w, "ramp"));
  EXPECT_NEAR(a.range_m, 4.18 + 3.6 - 2.15, 1e-9);
  // Climbing the ramp (nose up: pitch = -slope) the scan plane is parallel to the surface and
  // passes over the platform to the east wall.
  const double zr = 0.36 * (6.0 - 4.18) / 4.32;
  const Pose3D up{6.0, 9.2, zr, 0.0, -slope, 0.0};
  EXPECT_EQ(laser.cast_beam(rc, up.isometry(), 540, {}).index, prim(w, "wall_e"));
  // Driving down the ramp (facing west, nose down: pitch = +slope) the tilted beam meets the
  // floor ahead at the analytic distance.
  const Pose3D down{6.0, 9.2, zr, 0.0, slope, std::numbers::pi};
  const auto d = laser.cast_beam(rc, down.isometry(), 540, {});
  EXPECT_EQ(d.kind, HitKind::kFloor);
  const Eigen::Isometry3d l = down.isometry() * LaserOptions{}.mount.isometry();
  const double h = l.translation().z();
  EXPECT_NEAR(d.range_m, h / std::sin(slope), 1e-9);
  // The same pose with the pitch ignored would see the west wall: pitch matters.
  const Pose3D flat{6.0, 9.2, zr, 0.0, 0.0, std::numbers::pi};
  EXPECT_EQ(laser.cast_beam(rc, flat.isometry(), 540, {}).index, prim(w, "wall_w"));
  // Roll tilts the side beams: rolled right-side-down, the right beam (-90°) hits the floor.
  const Pose3D rolled{6.0, 5.0, 0.0, 10 * kDeg, 0.0, 0.0};
  EXPECT_EQ(laser.cast_beam(rc, rolled.isometry(), 180, {}).kind, HitKind::kFloor);
}

TEST(Laser, NoiseAndInvalidBeams) {
  const World w = small("  - box: {min: [6, 0, 0], max: [7, 10, 3]}\n");
  const RayCaster rc(w);
  LaserOptions opt;
  opt.range_max_m = 4.5;
  const LaserModel laser(opt);
  Rng rng(7, NoiseStream::kLaser);
  core::LaserScan scan;
  double sum = 0.0;
  double sum2 = 0.0;
  int n = 0;
  const Pose3D robot{1.85, 5.0, 0.0, 0.0, 0.0, 0.0};  // laser at x = 2.0, 4 m from the box
  for (int k = 0; k < 200; ++k) {
    laser.render(rc, robot.isometry(), {}, rng, scan);
    ASSERT_EQ(scan.count, 1081);
    const double e = static_cast<double>(scan.ranges_m[540]) - 4.0;
    sum += e;
    sum2 += e * e;
    ++n;
    // Beyond 4.5 m (the back: no walls; beyond range) beams are invalid.
    EXPECT_FALSE(scan.valid(0));
  }
  const double mean = sum / n;
  const double sd = std::sqrt(sum2 / n - mean * mean);
  EXPECT_NEAR(mean, 0.0, 0.003);
  EXPECT_NEAR(sd, 0.01, 0.0015);
  // Same seed, same scan; another seed, another scan.
  Rng r1(3);
  Rng r2(3);
  Rng r3(4);
  core::LaserScan s1;
  core::LaserScan s2;
  core::LaserScan s3;
  laser.render(rc, robot.isometry(), {}, r1, s1);
  laser.render(rc, robot.isometry(), {}, r2, s2);
  laser.render(rc, robot.isometry(), {}, r3, s3);
  EXPECT_EQ(std::memcmp(s1.ranges_m.data(), s2.ranges_m.data(), sizeof(float) * 1081), 0);
  EXPECT_NE(s1.ranges_m[540], s3.ranges_m[540]);
}

TEST(Depth, IntrinsicsOfTheDecimatedImage) {
  const DepthModel cam(DepthCameraOptions{});
  EXPECT_EQ(cam.intrinsics().width_px, 160);
  EXPECT_EQ(cam.intrinsics().height_px, 120);
  EXPECT_NEAR(cam.intrinsics().fx_px, 142.575, 1e-9);
  EXPECT_NEAR(cam.intrinsics().cx_px, (319.5 - 2) / 4, 1e-9);  // samples pixel 4i + 2
  EXPECT_NEAR(cam.intrinsics().cy_px, (239.5 - 2) / 4, 1e-9);
  DepthCameraOptions full;
  full.decimation = 1;
  EXPECT_EQ(DepthModel(full).intrinsics().width_px, 640);
  EXPECT_TRUE(validate_depth_options(full));
  full.range_min_m = 5.0;
  EXPECT_FALSE(validate_depth_options(full));
}

TEST(Depth, FloorDepthMatchesThePinholeGeometry) {
  const World w = small("");
  const RayCaster rc(w);
  const DepthModel cam(DepthCameraOptions{});
  const Pose3D robot{2.0, 5.0, 0.0, 0.0, 0.0, 0.0};
  const double p = 15.0 * kDeg;
  const Eigen::Vector3d axis(std::cos(p), 0, -std::sin(p));
  const Eigen::Vector3d right(0, -1, 0);
  const Eigen::Vector3d down(-std::sin(p), 0, -std::cos(p));
  const auto& in = cam.intrinsics();
  for (int row : {40, 60, 119}) {
    for (int col : {0, 80, 159}) {
      const Eigen::Vector3d dir =
          axis + right * ((col - in.cx_px) / in.fx_px) + down * ((row - in.cy_px) / in.fy_px);
      const double expect = 0.55 / -dir.z();  // depth = t for a ray whose optical z is 1
      const double z = cam.depth_at(rc, robot.isometry(), col, row, {});
      if (expect > 4.0) {
        EXPECT_EQ(z, 0.0) << row << "," << col;
      } else {
        EXPECT_NEAR(z, expect, 1e-9) << row << "," << col;
      }
    }
  }
  // The image centre looks at the floor 0.55/tan(15°) ahead: depth 0.55/sin(15°) = 2.125 m.
  EXPECT_NEAR(0.5 * (cam.depth_at(rc, robot.isometry(), 79, 59, {}) +
                     cam.depth_at(rc, robot.isometry(), 80, 60, {})),
              0.55 / std::sin(p), 0.02);
}

TEST(Depth, SeesTheGlassAndReportsMillimetresWithNoise) {
  const World w = cafe();
  const RayCaster rc(w);
  const DepthModel cam(DepthCameraOptions{});
  // Facing the glass pane (y = 6.0) from 1.5 m south, camera at y = 4.5.
  const Pose3D robot{0.8, 4.5, 0.0, 0.0, 0.0, std::numbers::pi / 2};
  RayHit hit;
  EXPECT_GT(cam.depth_at(rc, robot.isometry(), 80, 20, {}, &hit), 0.0);
  EXPECT_EQ(hit.index, prim(w, "glass"));
  auto img = cam.make_image();
  double sum = 0.0;
  double sum2 = 0.0;
  int n = 0;
  const double truth = cam.depth_at(rc, robot.isometry(), 80, 20, {});
  for (std::uint64_t f = 0; f < 150; ++f) {
    cam.render(rc, robot.isometry(), {}, f, img);
    const double e = img.depth_mm[20 * 160 + 80] / 1000.0 - truth;
    sum += e;
    sum2 += e * e;
    ++n;
  }
  const double sd = std::sqrt(sum2 / n - (sum / n) * (sum / n));
  EXPECT_NEAR(sd, std::hypot(1.5e-3 * truth * truth, 0.001 / std::sqrt(12.0)), 0.0008);
  // Determinism per frame seed, and points in the optical frame.
  auto a = cam.make_image();
  auto b = cam.make_image();
  cam.render(rc, robot.isometry(), {}, 9, a);
  cam.render(rc, robot.isometry(), {}, 9, b);
  EXPECT_EQ(a.depth_mm, b.depth_mm);
  std::vector<Eigen::Vector3f> pts(160 * 120);
  const std::size_t np = cam.render_points(rc, robot.isometry(), {}, 9, pts);
  EXPECT_GT(np, 1000u);
  for (std::size_t i = 0; i < np; ++i) {
    EXPECT_GE(pts[i].z(), 0.5f);
    EXPECT_LE(pts[i].z(), 4.0f);
  }
}

TEST(Depth, TileCullingGivesTheSameImageAsCastingEveryPixel) {
  const World w = cafe();
  const RayCaster rc(w);
  ActorSet actors(w);
  actors.update(8.0);
  for (int dec : {4, 2}) {
    DepthCameraOptions opt;
    opt.decimation = dec;
    opt.noise_coeff_per_m = 0.0;
    const DepthModel cam(opt);
    auto img = cam.make_image();
    const double k = std::atan(0.36 / 4.32);
    for (const Pose3D& p : {Pose3D{1, 1, 0, 0, 0, 0.7}, Pose3D{2.2, 3.0, 0, 0, 0, 0.0},
                            Pose3D{3.0, 9.2, 0, 0, 0, 0.0}, Pose3D{6, 9.2, 0.18, 0, -k, 0},
                            Pose3D{10.6, 4.0, 0, 0, 0, 1.57}, Pose3D{11.5, 7.0, 0.36, 0, 0, -1.57},
                            Pose3D{1.0, 5.0, 0, 0, 0, 0.0}, Pose3D{0.8, 4.5, 0, 0.1, 0.05, 1.57}}) {
      cam.render(rc, p.isometry(), actors.discs(), 1, img);
      int differ = 0;
      for (int row = 0; row < cam.intrinsics().height_px; ++row) {
        for (int col = 0; col < cam.intrinsics().width_px; ++col) {
          const double z = cam.depth_at(rc, p.isometry(), col, row, actors.discs());
          const auto mm =
              img.depth_mm[static_cast<std::size_t>(row * cam.intrinsics().width_px + col)];
          if (mm != static_cast<std::uint16_t>(z * 1000.0 + 0.5)) ++differ;
        }
      }
      EXPECT_EQ(differ, 0) << "pose " << p.x_m << "," << p.y_m << " decimation " << dec;
    }
  }
}

}  // namespace
}  // namespace incline::drivers::sim
