// The robot on the terrain: z and pitch on the ramp, collision and stair-entry detection,
// velocity response, odometry errors, and the teleop stand-in.
#include <cmath>
#include <numbers>
#include <string>

#include <gtest/gtest.h>

#include "drivers/can/loopback_can.h"
#include "drivers/segway/rmp_codec.h"
#include "drivers/sim/collision.h"
#include "drivers/sim/raycaster.h"
#include "drivers/sim/robot_model.h"
#include "drivers/sim/sim_rmp100.h"
#include "drivers/sim/teleop.h"
#include "drivers/sim/terrain.h"
#include "drivers/sim/world.h"

namespace incline::drivers::sim {
namespace {

const std::string kCafe = std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml";
const double kSlope = std::atan(0.36 / 4.32);

struct Cafe {
  World world = *load_world(kCafe);
  RayCaster caster{world};
  Terrain terrain{world, TerrainOptions{}};
  CollisionChecker checker{caster, BodyOptions{}};
  ActorSet no_actors = ActorSet::none(world);
};

TEST(Terrain, ZAndPitchOnTheRamp) {
  Cafe c;
  // Mid-ramp facing east (uphill): z on the surface, nose up by the slope, no roll.
  const auto up = c.terrain.contact({6.0, 9.2, 0.0});
  EXPECT_NEAR(up.z_m, 0.36 * (6.0 - 4.18) / 4.32, 1e-9);
  EXPECT_NEAR(up.pitch_rad, -kSlope, 1e-9);
  EXPECT_NEAR(up.roll_rad, 0.0, 1e-9);
  // Facing west (downhill): nose down.
  EXPECT_NEAR(c.terrain.contact({6.0, 9.2, std::numbers::pi}).pitch_rad, kSlope, 1e-9);
  // Facing north across the ramp the slope is a roll: the ground rises to the east, the
  // robot's right, so the right side is up (roll < 0).
  const auto across = c.terrain.contact({6.0, 9.2, std::numbers::pi / 2});
  EXPECT_NEAR(across.pitch_rad, 0.0, 1e-9);
  EXPECT_NEAR(across.roll_rad, -kSlope, 1e-9);
  // Flat floor and platform.
  const auto floor = c.terrain.contact({2.0, 2.0, 0.3});
  EXPECT_EQ(floor.z_m, 0.0);
  EXPECT_EQ(floor.pitch_rad, 0.0);
  const auto platform = c.terrain.contact({11.0, 8.0, 0.3});
  EXPECT_NEAR(platform.z_m, 0.36, 1e-12);
  EXPECT_NEAR(platform.pitch_rad, 0.0, 1e-12);
  // At the ramp's foot the front probe is on the ramp, the back one on the floor: half tilt.
  const auto foot = c.terrain.contact({4.18, 9.2, 0.0});
  EXPECT_NEAR(foot.z_m, 0.0, 1e-9);
  EXPECT_NEAR(foot.pitch_rad, std::atan2(-0.25 * 0.36 / 4.32, 0.5), 1e-9);
  // Standing at the platform's west edge (south of the ramp) facing west: the front probe is
  // over the 0.36 m drop and ignored, the body stays level.
  const auto edge = c.terrain.contact({8.6, 7.0, std::numbers::pi});
  EXPECT_NEAR(edge.z_m, 0.36, 1e-12);
  EXPECT_NEAR(edge.pitch_rad, 0.0, 1e-12);
}

TEST(Terrain, StairsFootprint) {
  Cafe c;
  const int stairs = 6;
  ASSERT_EQ(c.world.primitives[stairs].id, "stairs");
  EXPECT_EQ(c.terrain.stairs_at(10.6, 5.5), stairs);
  EXPECT_EQ(c.terrain.stairs_at(10.6, 5.099), -1);
  EXPECT_EQ(c.terrain.stairs_at(10.6, 5.101), stairs);
  EXPECT_EQ(c.terrain.stairs_at(11.199, 5.5), stairs);
  EXPECT_EQ(c.terrain.stairs_at(11.201, 5.5), -1);
}

TEST(Collision, ClearanceToWallsLegsPlatformAndActors) {
  Cafe c;
  const double r = 0.32;
  // 1 m from the west wall's face (x = 0.1).
  auto w = c.checker.nearest(1.1 + r, 4.0, 0.0, {});
  EXPECT_EQ(w.index, 2);
  EXPECT_NEAR(w.clearance_m, 1.0, 1e-9);
  // Both sides of contact with the south wall (y = 0.1).
  EXPECT_FALSE(c.checker.nearest(5.0, 0.1 + r + 0.001, 0.0, {}).touching());
  EXPECT_TRUE(c.checker.nearest(5.0, 0.1 + r - 0.001, 0.0, {}).touching());
  // A table leg at (2.63, 2.63), radius 0.03, approached from the west along its row.
  const auto leg = c.checker.nearest(2.63 - 0.03 - r - 0.01, 2.63, 0.0, {});
  EXPECT_EQ(c.world.primitives[static_cast<std::size_t>(leg.index)].id, "table_1");
  EXPECT_NEAR(leg.clearance_m, 0.01, 1e-9);
  // A lower body passes under the table top and only the legs count.
  CollisionChecker low(c.caster, BodyOptions{0.32, 0.60, 0.05});
  // Centre 0.1 m inside the table's south edge: the default body (0.80 m) hits the top slab
  // (0.71-0.75 m); a 0.60 m body is under it, 0.033 m from the nearest legs.
  EXPECT_TRUE(c.checker.nearest(3.0, 2.7, 0.0, {}).touching());
  const auto under = low.nearest(3.0, 2.73, 0.0, {});
  EXPECT_FALSE(under.touching());
  EXPECT_NEAR(under.clearance_m, std::hypot(0.37, 0.1) - 0.03 - 0.32, 1e-9);
  // The platform is an obstacle from the floor, not from its own top.
  EXPECT_TRUE(c.checker.nearest(8.5 - r + 0.01, 7.5, 0.0, {}).touching());
  EXPECT_FALSE(c.checker.nearest(9.5, 7.5, 0.36, {}).touching());
  // Driving on the ramp touches nothing; beside it on the floor its side is a wall where it is
  // higher than the ground clearance (0.05 m: from 0.6 m after its foot).
  EXPECT_FALSE(c.checker.nearest(6.0, 9.2, 0.36 * (6.0 - 4.18) / 4.32, {}).touching());
  EXPECT_TRUE(c.checker.nearest(7.0, 8.6 - r + 0.01, 0.0, {}).touching());
  EXPECT_FALSE(c.checker.nearest(4.3, 8.6 - r + 0.01, 0.0, {}).touching());
  // A stair riser from the floor.
  EXPECT_TRUE(c.checker.nearest(10.6, 5.1 - r + 0.01, 0.0, {}).touching());
  EXPECT_FALSE(c.checker.nearest(10.6, 5.1 - r - 0.01, 0.0, {}).touching());
  // The glass pane is solid for the body.
  EXPECT_TRUE(c.checker.nearest(0.8, 6.0 - r + 0.01, 0.0, {}).touching());
  // A person.
  ActorSet actors(c.world);
  actors.update(6.0);  // at (2, 5), radius 0.25
  const auto p = c.checker.nearest(2.0 + 0.25 + r + 0.05, 5.0, 0.0, actors.discs());
  EXPECT_EQ(p.kind, HitKind::kActor);
  EXPECT_NEAR(p.clearance_m, 0.05, 1e-9);
}

TEST(Robot, FirstOrderVelocityResponseWithAccelerationLimit) {
  Cafe c;
  RobotOptions o;
  o.max_accel_mps2 = 100.0;  // the first-order lag alone
  RobotModel robot(c.terrain, c.checker, o, {2.0, 2.0, 0.0}, 1);
  robot.command(0.5, 0.0);
  for (int i = 0; i < 15; ++i) robot.step(0.01, {});  // one time constant
  EXPECT_NEAR(robot.v_mps(), 0.5 * (1.0 - std::exp(-1.0)), 1e-6);
  // With the default 1.5 m/s² limit a 2 m/s step is rate-limited at first.
  RobotModel limited(c.terrain, c.checker, RobotOptions{}, {2.0, 2.0, 0.0}, 1);
  limited.command(2.0, 0.0);
  limited.step(0.01, {});
  EXPECT_NEAR(limited.v_mps(), 0.015, 1e-9);
  // Commands beyond the base's limits are clamped.
  limited.command(10.0, 10.0);
  for (int i = 0; i < 500; ++i) limited.step(0.01, {});
  EXPECT_LE(limited.v_mps(), RobotOptions{}.max_speed_mps + 1e-9);
}

TEST(Robot, ClimbsTheRampWithZAndPitchFollowingIt) {
  Cafe c;
  RobotModel robot(c.terrain, c.checker, RobotOptions{}, {3.5, 9.2, 0.0}, 1);
  robot.command(0.5, 0.0);
  double t = 0.0;
  bool checked_mid = false;
  while (robot.pose().x_m < 9.5 && t < 30.0) {
    const auto ev = robot.step(0.01, {});
    ASSERT_FALSE(ev.contact.touching()) << "x " << robot.pose().x_m;
    ASSERT_FALSE(robot.fallen());
    t += 0.01;
    if (!checked_mid && robot.pose().x_m > 6.0) {
      checked_mid = true;
      EXPECT_NEAR(robot.pose().z_m, 0.36 * (robot.pose().x_m - 4.18) / 4.32, 1e-9);
      EXPECT_NEAR(robot.pose().pitch_rad, -kSlope, 1e-9);
    }
  }
  EXPECT_TRUE(checked_mid);
  EXPECT_GT(robot.pose().x_m, 9.5);
  EXPECT_NEAR(robot.pose().z_m, 0.36, 1e-12);
  EXPECT_NEAR(robot.pose().pitch_rad, 0.0, 1e-12);
  // On the slope the planar speed is v·cos(slope): check the distance driven.
  EXPECT_GT(robot.distance_m(), 6.0 - 1e-6);
}

TEST(Robot, WallBlocksTheBodyWhileTheWheelsSlip) {
  Cafe c;
  RobotModel robot(c.terrain, c.checker, RobotOptions{}, {1.0, 1.0, std::numbers::pi}, 1);
  robot.command(0.4, 0.0);
  int collisions = 0;
  for (int i = 0; i < 500; ++i) {
    if (robot.step(0.01, {}).collision_began) ++collisions;
  }
  EXPECT_EQ(collisions, 1);
  EXPECT_TRUE(robot.touching());
  EXPECT_NEAR(robot.pose().x_m, 0.1 + 0.32, 0.01);  // against the west wall, not through it
  EXPECT_GT(robot.odometry().fore_aft_m, 1.5);      // the wheels kept counting
  // Backing off ends the contact; driving in again is a second collision.
  robot.command(-0.4, 0.0);
  for (int i = 0; i < 100; ++i) robot.step(0.01, {});
  EXPECT_FALSE(robot.touching());
  robot.command(0.4, 0.0);
  for (int i = 0; i < 300; ++i) {
    if (robot.step(0.01, {}).collision_began) ++collisions;
  }
  EXPECT_EQ(collisions, 2);
}

TEST(Robot, EnteringTheStairsFromThePlatformIsAStairEntryAndAFall) {
  Cafe c;
  // On the platform north of the stairs, facing south towards them.
  RobotModel robot(c.terrain, c.checker, RobotOptions{}, {10.6, 6.6, -std::numbers::pi / 2}, 1);
  robot.command(0.3, 0.0);
  int entries = 0;
  double y_at_entry = 0.0;
  for (int i = 0; i < 500 && entries == 0; ++i) {
    const auto ev = robot.step(0.01, {});
    if (ev.stair_entry) {
      ++entries;
      y_at_entry = robot.pose().y_m;
      EXPECT_TRUE(ev.fell);
    }
  }
  EXPECT_EQ(entries, 1);
  EXPECT_LE(y_at_entry, 6.0);
  EXPECT_GT(y_at_entry, 6.0 - 0.01);  // the centre crossed the top edge this step
  EXPECT_TRUE(robot.fallen());
  for (int i = 0; i < 100; ++i) robot.step(0.01, {});
  EXPECT_EQ(robot.v_mps(), 0.0);  // a fallen robot stays put
  // From the floor the first riser is a wall: contact, no entry.
  RobotModel below(c.terrain, c.checker, RobotOptions{}, {10.6, 4.2, std::numbers::pi / 2}, 1);
  below.command(0.3, 0.0);
  bool touched = false;
  for (int i = 0; i < 600; ++i) {
    const auto ev = below.step(0.01, {});
    EXPECT_FALSE(ev.stair_entry);
    touched = touched || ev.collision_began;
  }
  EXPECT_TRUE(touched);
  EXPECT_FALSE(below.fallen());
  EXPECT_NEAR(below.pose().y_m, 5.1 - 0.32, 0.01);
}

TEST(Robot, DrivingOffThePlatformEdgeIsAFall) {
  Cafe c;
  RobotModel robot(c.terrain, c.checker, RobotOptions{}, {9.2, 7.0, std::numbers::pi}, 1);
  robot.command(0.3, 0.0);
  bool fell = false;
  for (int i = 0; i < 500 && !fell; ++i) fell = robot.step(0.01, {}).fell;
  EXPECT_TRUE(fell);
  EXPECT_NEAR(robot.pose().x_m, 8.5, 0.01);
}

TEST(Robot, OdometryIsBiasedAndNoisyButDeterministic) {
  Cafe c;
  auto drive = [&](std::uint64_t seed) {
    RobotModel robot(c.terrain, c.checker, RobotOptions{}, {2.0, 2.0, 0.0}, seed);
    robot.command(0.5, 0.0);
    for (int i = 0; i < 800; ++i) robot.step(0.01, {});
    return std::make_pair(robot.odometry(), robot.pose());
  };
  const auto [odom, pose] = drive(1);
  const double truth = pose.x_m - 2.0;
  // The left wheel over-reads by 0.3 %, the right under-reads by 0.2 %: the measured
  // straight line curves to the right (about 0.5 % / 0.54 m per metre), though the robot
  // drove straight.
  EXPECT_NEAR(odom.left_m / truth, 1.003, 0.0015);
  EXPECT_NEAR(odom.right_m / truth, 0.998, 0.0015);
  EXPECT_NEAR(odom.yaw_rad, -0.005 / (0.54 * 0.98) * truth, 0.01);
  EXPECT_NEAR(pose.yaw_rad, 0.0, 1e-12);
  const auto again = drive(1);
  EXPECT_EQ(again.first.left_m, odom.left_m);
  EXPECT_NE(drive(2).first.left_m, odom.left_m);
}

TEST(Teleop, FollowsTheCafeTourTurningInPlaceAtCorners) {
  Cafe c;
  const std::vector<core::Point2D> route{{1, 1},   {7, 1},     {10.6, 3.0}, {10.6, 4.2}, {7, 5},
                                         {3, 9.2}, {8.5, 9.2}, {11.5, 8},   {11.5, 6.6}};
  TeleopRouteFollower teleop(route, TeleopOptions{});
  ActorSet actors = ActorSet::none(c.world);
  RobotModel robot(c.terrain, c.checker, RobotOptions{}, {1.0, 1.0, 0.0}, 1);
  double t = 0.0;
  int contacts = 0;
  bool turned_in_place = false;
  double max_v = 0.0;
  while (!teleop.done() && t < 300.0) {
    const auto cmd = teleop.update(robot.pose().planar(), 0.01);
    if (cmd.v_mps == 0.0 && std::abs(cmd.w_radps) > 0.1) turned_in_place = true;
    max_v = std::max(max_v, cmd.v_mps);
    robot.command(cmd.v_mps, cmd.w_radps);
    const auto ev = robot.step(0.01, actors.discs());
    if (ev.collision_began) ++contacts;
    ASSERT_FALSE(ev.stair_entry);
    t += 0.01;
  }
  EXPECT_TRUE(teleop.done()) << "stuck before waypoint " << teleop.target();
  EXPECT_EQ(contacts, 0);
  EXPECT_TRUE(turned_in_place);
  EXPECT_NEAR(max_v, 0.4, 1e-9);
  EXPECT_NEAR(robot.pose().x_m, 11.5, 0.15);
  EXPECT_NEAR(robot.pose().y_m, 6.6, 0.15);
  EXPECT_NEAR(robot.pose().z_m, 0.36, 1e-9);  // it climbed the ramp onto the platform
  EXPECT_LT(t, 150.0);
}

// The simulated base alone on the loopback bus: its 0.4 s watchdog on both sides, and frames it
// must refuse (counted as protocol errors, never executed).
TEST(SimRmp, WatchdogZeroesTheCommandAbout400msAfterTheLastOne) {
  Cafe c;
  RobotModel robot(c.terrain, c.checker, RobotOptions{}, {2.0, 2.0, 0.0}, 1);
  can::LoopbackCanPair bus;
  SimRmp100 base(bus.b(), robot, SimRmpOptions{});
  constexpr std::int64_t kMs = 1'000'000;
  can::Frame f{};
  ASSERT_EQ(bus.a().send(segway::encode(segway::make_command(100, -50)), 0), can::CanResult::kOk);
  base.cycle(0);
  EXPECT_EQ(base.executing(), (segway::CommandEcho{100, -50}));
  for (std::int64_t t = 10 * kMs; t <= 390 * kMs; t += 10 * kMs) base.cycle(t);
  EXPECT_EQ(base.executing(), (segway::CommandEcho{100, -50}));  // 390 ms: still obeying
  EXPECT_EQ(base.counters().timeouts, 0u);
  base.cycle(410 * kMs);
  EXPECT_EQ(base.executing(), (segway::CommandEcho{}));  // 410 ms: stopped by itself
  EXPECT_EQ(base.counters().timeouts, 1u);
  // A new command revives it.
  ASSERT_EQ(bus.a().send(segway::encode(segway::make_command(-30, 0)), 420 * kMs),
            can::CanResult::kOk);
  base.cycle(420 * kMs);
  EXPECT_EQ(base.executing(), (segway::CommandEcho{-30, 0}));
  while (bus.a().receive(f, 420 * kMs) == can::CanResult::kOk) {
  }
  EXPECT_EQ(base.counters().protocol_errors, 0u);

  // Refused: a short 0x413, one beyond the ±1176 velocity limit, an id the base does not take.
  can::Frame shortf = segway::encode(segway::make_command(200, 0));
  shortf.len = 7;
  segway::MotionCommand too_fast;
  too_fast.velocity = 1177;
  const std::uint8_t junk[8] = {1, 2, 3, 4, 5, 6, 7, 8};
  for (const can::Frame& bad : {shortf, segway::encode(too_fast), can::make_frame(0x555, junk)}) {
    ASSERT_EQ(bus.a().send(bad, 430 * kMs), can::CanResult::kOk);
  }
  base.cycle(430 * kMs);
  EXPECT_EQ(base.counters().protocol_errors, 3u);
  EXPECT_EQ(base.executing(), (segway::CommandEcho{-30, 0}));  // the last good command
}

}  // namespace
}  // namespace incline::drivers::sim
