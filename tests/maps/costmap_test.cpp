// Unit tests of maps/costmap: window placement and scrolling, marking and ray-traced clearing
// on both sides of the range thresholds, expiry, the static layer, the inflation profile, and
// slope awareness (ramp hits are ground, an obstacle on the ramp is marked, pitch counts).

#include <cmath>
#include <functional>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "maps/costmap/local_costmap.h"

namespace incline::maps {
namespace {

using core::LaserScan;
using core::Pose2D;

// One beam straight ahead (angle 0) of range r, the rest invalid.
LaserScan single_beam(double r, int beams = 1, double fov = 0.0) {
  LaserScan s;
  s.count = beams;
  s.angle_min_rad = static_cast<float>(-fov / 2);
  s.angle_increment_rad = beams > 1 ? static_cast<float>(fov / (beams - 1)) : 0.0f;
  s.range_min_m = 0.02f;
  s.range_max_m = 30.0f;
  for (int i = 0; i < beams; ++i) s.ranges_m[static_cast<std::size_t>(i)] = LaserScan::kInvalid;
  s.ranges_m[static_cast<std::size_t>(beams / 2)] = static_cast<float>(r);
  return s;
}

LocalCostmapOptions flat_options() {
  LocalCostmapOptions o;
  o.laser = {0.0, 0.0, 0.3, 0.0, 0.0};  // on the axle, to make ranges easy
  return o;
}

RobotAttitude at(double x, double y, double yaw = 0.0) {
  RobotAttitude a;
  a.pose = {x, y, yaw};
  return a;
}

TEST(CostmapWindow, IsThreeByFourMetresCentredOnTheRobot) {
  LocalCostmap cm;
  ASSERT_TRUE(cm.init(LocalCostmapOptions{}).ok());
  EXPECT_EQ(cm.geometry().width, 60);
  EXPECT_EQ(cm.geometry().height, 80);
  ASSERT_EQ(cm.update_without_scan(at(5.02, 5.0), 0.0).status, CostmapStatus::kOk);
  EXPECT_NEAR(cm.geometry().origin.x_m, 3.5, 1e-9);
  EXPECT_NEAR(cm.geometry().origin.y_m, 3.0, 1e-9);
}

TEST(CostmapMarking, MarksTheHitAndClearsTheCellsBefore) {
  LocalCostmap cm;
  ASSERT_TRUE(cm.init(flat_options()).ok());
  const auto r = cm.update(at(5.02, 5.02), single_beam(1.0), 0.0);
  ASSERT_EQ(r.status, CostmapStatus::kOk);
  EXPECT_EQ(r.marked, 1);
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
  EXPECT_EQ(cm.cost_at_world(6.02, 5.02), cost::kLethal);
  EXPECT_FALSE(cm.obstacle_marked_at_world(5.92, 5.02));
  EXPECT_EQ(cm.cost_at_world(5.2, 5.02), cost::kFree);
}

TEST(CostmapMarking, MarkRangeOnBothSides) {
  for (const double r : {2.45, 2.55}) {
    LocalCostmap cm;
    auto o = flat_options();
    o.width_m = 8.0;
    ASSERT_TRUE(cm.init(o).ok());
    const auto res = cm.update(at(5.02, 5.02), single_beam(r), 0.0);
    EXPECT_EQ(res.marked, r < o.mark_range_max_m ? 1 : 0) << r;
  }
}

TEST(CostmapClearing, ABeamThroughAMarkClearsItOneThatStopsShortDoesNot) {
  LocalCostmap cm;
  ASSERT_TRUE(cm.init(flat_options()).ok());
  cm.update(at(5.02, 5.02), single_beam(1.0), 0.0);
  ASSERT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
  cm.update(at(5.02, 5.02), single_beam(0.6), 0.1);  // a person stepped in closer
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
  EXPECT_TRUE(cm.obstacle_marked_at_world(5.62, 5.02));
  cm.update(at(5.02, 5.02), single_beam(1.4), 0.2);  // both gone: the beam passes through
  EXPECT_FALSE(cm.obstacle_marked_at_world(6.02, 5.02));
  EXPECT_FALSE(cm.obstacle_marked_at_world(5.62, 5.02));
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.42, 5.02));
}

TEST(CostmapClearing, RaytraceRangeOnBothSides) {
  LocalCostmap cm;
  auto o = flat_options();
  o.width_m = 10.0;
  o.mark_range_max_m = 4.0;
  o.raytrace_range_max_m = 3.0;
  ASSERT_TRUE(cm.init(o).ok());
  cm.update(at(5.02, 5.02), single_beam(2.9), 0.0);
  cm.update(at(5.02, 5.02), single_beam(3.3), 0.0);
  ASSERT_TRUE(cm.obstacle_marked_at_world(8.32, 5.02));
  EXPECT_FALSE(cm.obstacle_marked_at_world(7.92, 5.02));  // within 3 m: cleared
  cm.update(at(5.02, 5.02), single_beam(3.8), 0.0);
  EXPECT_TRUE(cm.obstacle_marked_at_world(8.32, 5.02));  // beyond 3 m: not cleared
  EXPECT_TRUE(cm.obstacle_marked_at_world(8.82, 5.02));
}

TEST(CostmapClearing, MarksOfOneScanSurviveOtherBeamsOfIt) {
  // A beam grazing past the cell another beam of the same scan hit must not erase it.
  LocalCostmap cm;
  ASSERT_TRUE(cm.init(flat_options()).ok());
  LaserScan s = single_beam(1.0, 3, 0.04);
  s.ranges_m[0] = 1.6f;  // at −0.02 rad, passing by the 1 m hit's cell
  s.ranges_m[2] = 1.6f;
  cm.update(at(5.02, 5.02), s, 0.0);
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
}

TEST(CostmapClearing, NanBeamsNeitherMarkNorClear) {
  LocalCostmap cm;
  ASSERT_TRUE(cm.init(flat_options()).ok());
  cm.update(at(5.02, 5.02), single_beam(1.0), 0.0);
  LaserScan s = single_beam(1.0);
  s.ranges_m[0] = LaserScan::kInvalid;
  const auto r = cm.update(at(5.02, 5.02), s, 0.1);
  EXPECT_EQ(r.beams_used, 0);
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
}

TEST(CostmapWindow, MarksStayInTheWorldWhileTheWindowScrolls) {
  LocalCostmap cm;
  ASSERT_TRUE(cm.init(flat_options()).ok());
  cm.update(at(5.02, 5.02), single_beam(1.0), 0.0);
  cm.update_without_scan(at(5.75, 5.43), 0.1);
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
  EXPECT_FALSE(cm.obstacle_marked_at_world(5.97, 5.02));
  cm.update_without_scan(at(9.02, 5.02), 0.2);  // the mark left the window: forgotten
  cm.update_without_scan(at(5.02, 5.02), 0.3);
  EXPECT_FALSE(cm.obstacle_marked_at_world(6.02, 5.02));
}

TEST(CostmapExpiry, UnseenMarksExpireAfterTheTimeout) {
  LocalCostmap cm;
  auto o = flat_options();
  o.obstacle_timeout_s = 1.0;
  ASSERT_TRUE(cm.init(o).ok());
  cm.update(at(5.02, 5.02), single_beam(1.0), 100.0);
  EXPECT_EQ(cm.update_without_scan(at(5.02, 5.02), 100.9).expired, 0);
  EXPECT_TRUE(cm.obstacle_marked_at_world(6.02, 5.02));
  EXPECT_EQ(cm.update_without_scan(at(5.02, 5.02), 101.1).expired, 1);
  EXPECT_FALSE(cm.obstacle_marked_at_world(6.02, 5.02));
}

TEST(CostmapInflation, CostFollowsTheFootprintAndTheExponentialProfile) {
  LocalCostmap cm;
  auto o = flat_options();
  o.inflation_radius_m = 0.72;  // off the 5 cm grid of distances, no ties
  ASSERT_TRUE(cm.init(o).ok());
  cm.update(at(5.02, 5.02), single_beam(1.0), 0.0);
  const auto hit = cm.geometry().world_to_cell(6.02, 5.02);
  for (int dx = 1; dx <= 16; ++dx) {
    const double d = dx * o.resolution_m;
    std::uint8_t expect = cost::kFree;
    if (d <= o.footprint_radius_m) {
      expect = cost::kInscribed;
    } else if (d <= o.inflation_radius_m) {
      expect = static_cast<std::uint8_t>(
          std::lround(252.0 * std::exp(-o.cost_scaling_per_m * (d - o.footprint_radius_m))));
    }
    EXPECT_EQ(cm.cost({hit.x - dx, hit.y}), expect) << d;
  }
  EXPECT_NEAR(cm.distance_at_world(5.52, 5.02), 0.5, 1e-6);
  EXPECT_EQ(cm.cost({-1, 0}), cost::kLethal);  // outside the window
}

TEST(CostmapStatic, TheTraversableMapIsUnderneath) {
  OccupancyGrid map(GridGeometry{200, 200, 0.05, {}}, cell::kFree);
  map.set(map.geometry().world_to_cell(5.5, 5.5), cell::kOccupied);
  map.set(map.geometry().world_to_cell(4.5, 4.5), cell::kUnknown);
  for (const bool unknown_lethal : {true, false}) {
    LocalCostmap cm;
    auto o = flat_options();
    o.static_unknown_is_lethal = unknown_lethal;
    ASSERT_TRUE(cm.init(o).ok());
    cm.set_static_map(&map);
    cm.update_without_scan(at(5.02, 5.02), 0.0);
    EXPECT_EQ(cm.cost_at_world(5.5, 5.5), cost::kLethal);
    EXPECT_EQ(cm.cost_at_world(4.5, 4.5) == cost::kLethal, unknown_lethal);
    // Laser clearing never clears the static layer.
    cm.update(at(5.02, 5.02, std::atan2(0.5, 0.5)), single_beam(1.5), 0.1);
    EXPECT_EQ(cm.cost_at_world(5.5, 5.5), cost::kLethal);
  }
}

TEST(CostmapStatus, RejectsBadInput) {
  LocalCostmap cm;
  EXPECT_EQ(cm.update(at(0, 0), single_beam(1.0), 0.0).status, CostmapStatus::kNotInitialized);
  auto o = flat_options();
  o.inflation_radius_m = 0.1;  // smaller than the footprint
  EXPECT_FALSE(cm.init(o).ok());
  ASSERT_TRUE(cm.init(flat_options()).ok());
  EXPECT_EQ(cm.update(at(std::nan(""), 0), single_beam(1.0), 0.0).status,
            CostmapStatus::kInvalidPose);
  RobotAttitude a = at(0, 0);
  a.pitch_rad = std::numeric_limits<double>::infinity();
  EXPECT_EQ(cm.update(a, single_beam(1.0), 0.0).status, CostmapStatus::kInvalidPose);
  LaserScan s = single_beam(1.0);
  s.count = LaserScan::kMaxBeams + 1;
  EXPECT_EQ(cm.update(at(0, 0), s, 0.0).status, CostmapStatus::kInvalidScan);
}

// ---------------------------------------------------------------------------------------------
// Slope awareness. A world: floor z = 0, a 1:12 ramp rising along +x from x = 2 m (as the
// café's), optional boxes standing on it. Ranges are found by marching each 3D beam in 1 mm
// steps until it goes under the surface or into a box: independent of the costmap's geometry.

struct Box {
  double x0, x1, y0, y1, z1;
};

struct RampWorld {
  double ramp_start_x = 2.0;
  double slope = 1.0 / 12.0;
  std::vector<Box> boxes;
  [[nodiscard]] double ground(double x) const {
    return x > ramp_start_x ? (x - ramp_start_x) * slope : 0.0;
  }
  // A ground surface grid covering [0, 12] × [0, 8] at 5 cm.
  void fill(std::vector<float>& h, std::vector<std::uint8_t>& k, GroundSurface& g) const {
    g.geometry = GridGeometry{240, 160, 0.05, {}};
    h.assign(g.geometry.size(), 0.0f);
    k.assign(g.geometry.size(), static_cast<std::uint8_t>(GroundKind::kFloor));
    for (int y = 0; y < 160; ++y) {
      for (int x = 0; x < 240; ++x) {
        double wx = 0.0;
        double wy = 0.0;
        g.geometry.cell_to_world({x, y}, wx, wy);
        const auto i = g.geometry.index({x, y});
        h[i] = static_cast<float>(ground(wx));
        if (wx > ramp_start_x) k[i] = static_cast<std::uint8_t>(GroundKind::kRamp);
      }
    }
    g.height_m = h;
    g.kind = k;
  }
};

// Scan from the robot state as the costmap's mount would see it.
LaserScan cast_scan(const RampWorld& w, const RobotAttitude& a, const LaserMount& m, int beams,
                    double fov) {
  LaserScan s = single_beam(1.0, beams, fov);
  const Eigen::Matrix3d rb = (Eigen::AngleAxisd(a.pose.yaw_rad, Eigen::Vector3d::UnitZ()) *
                              Eigen::AngleAxisd(a.pitch_rad, Eigen::Vector3d::UnitY()) *
                              Eigen::AngleAxisd(a.roll_rad, Eigen::Vector3d::UnitX()))
                                 .toRotationMatrix();
  const double z = std::isfinite(a.z_m) ? a.z_m : w.ground(a.pose.x_m);
  const Eigen::Vector3d o =
      Eigen::Vector3d(a.pose.x_m, a.pose.y_m, z) + rb * Eigen::Vector3d(m.x_m, m.y_m, m.z_m);
  for (int i = 0; i < beams; ++i) {
    const double ang = static_cast<double>(s.angle(i)) + m.yaw_rad;
    const Eigen::Vector3d d = rb * Eigen::AngleAxisd(m.pitch_rad, Eigen::Vector3d::UnitY()) *
                              Eigen::Vector3d(std::cos(ang), std::sin(ang), 0.0);
    float range = LaserScan::kInvalid;
    for (double r = 0.05; r < 30.0; r += 0.001) {
      const Eigen::Vector3d p = o + r * d;
      bool hit = p.z() <= w.ground(p.x()) || p.z() >= 2.5;  // ceiling at 2.5 m
      for (const auto& b : w.boxes) {
        hit = hit ||
              (p.x() >= b.x0 && p.x() <= b.x1 && p.y() >= b.y0 && p.y() <= b.y1 && p.z() <= b.z1);
      }
      if (hit) {
        range = static_cast<float>(r);
        break;
      }
    }
    s.ranges_m[static_cast<std::size_t>(i)] = range;
  }
  return s;
}

struct SlopeCase {
  LocalCostmap cm;
  std::vector<float> h;
  std::vector<std::uint8_t> k;
  GroundSurface ground;
  LocalCostmapOptions o;
  explicit SlopeCase(const RampWorld& w, bool with_ground) {
    o.width_m = 12.0;  // big enough to see up the ramp: the paper's failure case
    o.mark_range_max_m = 6.0;
    o.raytrace_range_max_m = 6.5;
    EXPECT_TRUE(cm.init(o).ok());
    w.fill(h, k, ground);
    if (with_ground) cm.set_ground_surface(&ground);
  }
};

TEST(CostmapSlope, ARampAheadIsAnObstacleWithoutGroundInfoAndGroundWithIt) {
  RampWorld w;
  const RobotAttitude a = at(0.5, 4.02);
  for (const bool with_ground : {false, true}) {
    SlopeCase c(w, with_ground);
    const auto scan = cast_scan(w, a, c.o.laser, 31, 0.6);
    const auto r = c.cm.update(a, scan, 0.0);
    // The 0.30 m high laser meets the ramp where it is 0.30 m high: 3.6 m up it.
    if (with_ground) {
      EXPECT_EQ(r.marked, 0);
      EXPECT_GT(r.ground_hits, 20);
      EXPECT_LT(c.cm.cost_at_world(6.0, 4.0), cost::kInscribed);
    } else {
      EXPECT_GT(r.marked, 20);
      EXPECT_GE(c.cm.cost_at_world(2.0 + 3.6, 4.0), cost::kInscribed);
      EXPECT_TRUE(c.cm.obstacle_marked_at_world(2.0 + 3.6 + 0.02, 4.02) ||
                  c.cm.obstacle_marked_at_world(2.0 + 3.6 - 0.03, 4.02));
    }
  }
}

TEST(CostmapSlope, AnObstacleStandingOnTheRampIsStillMarked) {
  RampWorld w;
  w.boxes.push_back({4.0, 4.3, 3.7, 4.3, 1.0});  // a person-sized box 2 m up the ramp
  SlopeCase c(w, true);
  const RobotAttitude a = at(0.5, 4.02);
  const auto r = c.cm.update(a, cast_scan(w, a, c.o.laser, 31, 0.6), 0.0);
  EXPECT_GT(r.marked, 0);
  EXPECT_TRUE(c.cm.obstacle_marked_at_world(4.02, 4.02) ||
              c.cm.obstacle_marked_at_world(3.97, 4.02));
  EXPECT_GT(r.ground_hits, 0);  // the beams that miss the box still land on the ramp
}

TEST(CostmapSlope, GroundToleranceOnBothSides) {
  // A step standing dz above the ramp surface where the beam hits it: below the tolerance it
  // is ground, above it an obstacle. At range ~3 m the tolerance is 0.05 + 0.01·3 = 0.08 m.
  for (const double dz : {0.06, 0.11}) {
    RampWorld w;
    SlopeCase c(w, true);
    RobotAttitude a = at(0.5, 4.02);
    // The beam (0.30 m high) meets a box whose top is at the laser height, with its face at
    // x where the ramp is 0.30 − dz high.
    const double x_face = w.ramp_start_x + (0.30 - dz) / w.slope;
    w.boxes.push_back({x_face, x_face + 0.2, 3.9, 4.1, 0.31});
    const auto scan = cast_scan(w, a, c.o.laser, 1, 0.0);
    ASSERT_TRUE(std::isfinite(scan.ranges_m[0]));
    const auto r = c.cm.update(a, scan, 0.0);
    EXPECT_EQ(r.marked, dz < 0.08 ? 0 : 1) << dz << " range " << scan.ranges_m[0];
  }
}

TEST(CostmapSlope, PitchIsAccountedFor) {
  // Nose down 6° on level floor (braking, a bump): the beam plane meets the floor ~2.9 m
  // ahead. Told the pitch, those hits are floor; told 0, they look like a wall.
  RampWorld w;
  w.ramp_start_x = 100.0;  // no ramp
  RobotAttitude a = at(0.5, 4.02);
  a.pitch_rad = 6.0 * M_PI / 180.0;
  for (const bool told : {true, false}) {
    SlopeCase c(w, true);
    const auto scan = cast_scan(w, a, c.o.laser, 31, 0.6);
    RobotAttitude reported = a;
    if (!told) reported.pitch_rad = 0.0;
    const auto r = c.cm.update(reported, scan, 0.0);
    if (told) {
      EXPECT_EQ(r.marked, 0);
      EXPECT_GT(r.ground_hits, 20);
    } else {
      EXPECT_GT(r.marked, 20);
    }
  }
}

TEST(CostmapSlope, NearTheTopTheBeamLandingOnThePlatformIsGround) {
  // Near the top of the ramp, tipping onto the platform (0.36 m high) slightly nose down:
  // the beam lands on the platform floor a few metres ahead and must stay ground.
  RampWorld w;
  const double top = w.ramp_start_x + 0.36 / w.slope;  // 6.32 m
  // Ground: ramp up to `top`, then a platform at 0.36 m.
  std::vector<float> h;
  std::vector<std::uint8_t> k;
  GroundSurface g;
  w.fill(h, k, g);
  for (int y = 0; y < g.geometry.height; ++y) {
    for (int x = 0; x < g.geometry.width; ++x) {
      double wx = 0.0;
      double wy = 0.0;
      g.geometry.cell_to_world({x, y}, wx, wy);
      if (wx > top) {
        h[g.geometry.index({x, y})] = 0.36f;
        k[g.geometry.index({x, y})] = static_cast<std::uint8_t>(GroundKind::kFloor);
      }
    }
  }
  LocalCostmap cm;
  LocalCostmapOptions o;
  o.width_m = 12.0;
  o.mark_range_max_m = 6.0;
  ASSERT_TRUE(cm.init(o).ok());
  cm.set_ground_surface(&g);
  RobotAttitude a = at(top - 1.0, 4.0);
  a.pitch_rad = 0.05;  // the body tipping onto the platform: slightly nose down of level
  a.z_m = w.ground(a.pose.x_m);
  // Beam: straight ahead from (top − 1 + 0.15, z + 0.3) going down at 0.05 rad → meets the
  // platform at 0.36: range ≈ (z + 0.3 − 0.36) / sin(0.05).
  const double zl = a.z_m + 0.30 * std::cos(0.05) - 0.15 * std::sin(0.05);
  const double r = (zl - 0.36) / std::sin(0.05);
  ASSERT_GT(r, 1.0);
  ASSERT_LT(r, 6.0);
  LaserScan s = single_beam(r);
  const auto res = cm.update(a, s, 0.0);
  EXPECT_EQ(res.marked, 0);
  EXPECT_EQ(res.ground_hits, 1);
}

TEST(CostmapSlope, HitsAboveTheRobotAreIgnored) {
  RampWorld w;
  w.ramp_start_x = 100.0;
  SlopeCase c(w, true);
  RobotAttitude a = at(0.5, 4.02);
  a.pitch_rad = -0.6;  // nose far up: the beams reach the 2.5 m ceiling within ~3.9 m
  const auto r = c.cm.update(a, cast_scan(w, a, c.o.laser, 11, 0.3), 0.0);
  EXPECT_EQ(r.marked, 0);
  EXPECT_GT(r.overhead_hits, 5);
}

// A person (0.25 m radius, 1.7 m tall) standing on the ramp ahead of a robot climbing it (pitched
// nose up, every beam parallel to the ramp): marked, and the footprint does not fit 0.30 m before
// the person's front but does 0.40 m before it.
TEST(CostmapSlope, APersonStandingOnTheRampAheadOfAClimbingRobotIsMarked) {
  RampWorld w;
  // The person as a 0.5 m square column, 3 m up the ramp, 1.7 m tall above the ramp there.
  const double px = 5.0;
  w.boxes.push_back({px - 0.25, px + 0.25, 3.77, 4.27, w.ground(px) + 1.7});
  SlopeCase c(w, true);
  RobotAttitude a = at(3.5, 4.02);
  a.pitch_rad = -std::atan(w.slope);  // climbing: nose up
  const auto r = c.cm.update(a, cast_scan(w, a, c.o.laser, 61, 0.8), 0.0);
  EXPECT_GT(r.marked, 5);
  EXPECT_TRUE(c.cm.obstacle_marked_at_world(px - 0.24, 4.02) ||
              c.cm.obstacle_marked_at_world(px - 0.26, 4.02));
  // The front face is at x = 4.75; distances are between cell centres, less half a cell.
  auto clearance = [&](double x) { return c.cm.distance_at_world(x, 4.02) - 0.025; };
  EXPECT_LT(clearance(4.75 - 0.30), 0.34);
  EXPECT_GT(clearance(4.75 - 0.40), 0.34);
  EXPECT_NEAR(clearance(4.75 - 0.35), 0.35, 0.03);
}

}  // namespace
}  // namespace incline::maps
