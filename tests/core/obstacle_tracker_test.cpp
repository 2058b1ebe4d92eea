// Unit tests of the moving-obstacle tracker (core/local_planner/obstacle_tracker.h) on
// ray-cast scans of discs, and of the keep-clear path watch's use of its movers: static
// clusters never move, a walker's velocity, association of two walkers, a crossing cleared
// in time against one stopped short of, and the seed-96 geometry (a walker behind nearer
// table legs, which the clearance watch cannot see in time); and the local planner's band on
// a tracked walker's way (local_planner.mover_sweep_s), on and off.

#include "core/local_planner/obstacle_tracker.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <numbers>
#include <random>
#include <utility>
#include <vector>

#include <gtest/gtest.h>

#include "core/local_planner/clearance.h"
#include "core/local_planner/keep_clear.h"
#include "core/local_planner/local_planner.h"
#include "core/local_planner/mover_clearance.h"

namespace incline::core {
namespace {

struct Disc {
  double x = 0.0;
  double y = 0.0;
  double r = 0.0;
};

// A UTM-30LX-like scan (270°, 1081 beams, σ noise) of discs from a laser pose.
LaserScan cast(const Pose2D& laser, const std::vector<Disc>& discs, double sigma_m,
               std::mt19937& rng) {
  LaserScan s;
  s.count = 1081;
  s.angle_min_rad = static_cast<float>(-0.75 * std::numbers::pi);
  s.angle_increment_rad = static_cast<float>(1.5 * std::numbers::pi / 1080.0);
  s.range_min_m = 0.02f;
  s.range_max_m = 30.0f;
  std::normal_distribution<double> noise(0.0, sigma_m);
  for (int i = 0; i < s.count; ++i) {
    const double a = laser.yaw_rad + static_cast<double>(s.angle(i));
    const double ux = std::cos(a);
    const double uy = std::sin(a);
    double best = std::numeric_limits<double>::infinity();
    for (const Disc& d : discs) {
      const double dx = d.x - laser.x_m;
      const double dy = d.y - laser.y_m;
      const double b = dx * ux + dy * uy;
      const double c = dx * dx + dy * dy - d.r * d.r;
      const double disc = b * b - c;
      if (disc < 0.0) continue;
      const double t = b - std::sqrt(disc);
      if (t > 0.0) best = std::min(best, t);
    }
    s.ranges_m[static_cast<std::size_t>(i)] =
        std::isfinite(best) ? static_cast<float>(best + noise(rng)) : LaserScan::kInvalid;
  }
  return s;
}

std::vector<Disc> table_legs(double cx, double cy) {
  return {{cx - 0.4, cy - 0.4, 0.03},
          {cx + 0.4, cy - 0.4, 0.03},
          {cx - 0.4, cy + 0.4, 0.03},
          {cx + 0.4, cy + 0.4, 0.03}};
}

ObstacleTracker make_tracker(const ObstacleTrackerOptions& o = {}) {
  ObstacleTracker t;
  EXPECT_TRUE(t.init(o).ok());
  return t;
}

std::size_t count_movers(const ObstacleTracker& t) {
  return static_cast<std::size_t>(
      std::count_if(t.tracks().begin(), t.tracks().end(), [](const auto& x) { return x.moving; }));
}

constexpr double kScanDt = 0.025;  // 40 Hz

TEST(ObstacleTracker, StaticClustersNeverBecomeMoversWhileTheRobotDrivesPast) {
  std::mt19937 rng(7);
  ObstacleTracker t = make_tracker();
  std::vector<Disc> world = table_legs(3.0, 2.0);
  world.push_back({5.0, -1.0, 0.25});  // a person standing still
  world.push_back({1.5, 1.2, 0.1});    // a column
  bool tracked = false;
  for (int i = 0; i < 160; ++i) {  // 4 s at 0.8 m/s, turning slowly
    const double ts = i * kScanDt;
    const Pose2D laser{0.8 * ts, 0.0, 0.05 * ts};
    t.update(cast(laser, world, 0.01, rng), laser, ts);
    EXPECT_EQ(count_movers(t), 0u) << "t=" << ts;
    tracked |= t.tracks().size() >= 5;
  }
  EXPECT_TRUE(tracked);  // they were seen, as static tracks
}

TEST(ObstacleTracker, AWalkerIsAMoverWithItsVelocityAfterHalfASecond) {
  std::mt19937 rng(11);
  ObstacleTracker t = make_tracker();
  const Pose2D laser{0.0, 0.0, std::numbers::pi / 2};
  bool early_mover = false;
  for (int i = 0; i <= 20; ++i) {  // 0.5 s
    const double ts = i * kScanDt;
    std::vector<Disc> world = table_legs(1.0, 2.0);
    world.push_back({-1.5 + 0.8 * ts, 3.0, 0.25});
    t.update(cast(laser, world, 0.01, rng), laser, ts);
    // Below min_age_s (0.3 s): not yet a mover.
    if (ts < 0.25) early_mover |= count_movers(t) > 0;
  }
  EXPECT_FALSE(early_mover);
  std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> m{};
  ASSERT_EQ(t.movers(m), 1u);
  EXPECT_NEAR(m[0].velocity.x_m, 0.8, 0.1);
  EXPECT_NEAR(m[0].velocity.y_m, 0.0, 0.1);
  EXPECT_NEAR(m[0].position.x_m, -1.5 + 0.8 * 0.5, 0.1);
  EXPECT_NEAR(m[0].position.y_m, 3.0, 0.1);
}

TEST(ObstacleTracker, MinSpeedThresholdOnBothSides) {
  for (const double speed : {0.2, 0.45}) {
    std::mt19937 rng(3);
    ObstacleTracker t = make_tracker();  // min_speed_mps 0.3, min_displacement_m 0.12
    const Pose2D laser{0.0, 0.0, 0.0};
    for (int i = 0; i <= 40; ++i) {
      const double ts = i * kScanDt;
      t.update(cast(laser, {{3.0, -1.0 + speed * ts, 0.25}}, 0.01, rng), laser, ts);
    }
    EXPECT_EQ(count_movers(t), speed > 0.3 ? 1u : 0u) << speed;
  }
}

TEST(ObstacleTracker, TwoWalkersKeepTheirTracksAndVelocities) {
  std::mt19937 rng(5);
  ObstacleTracker t = make_tracker();
  const Pose2D laser{0.0, 0.0, std::numbers::pi / 2};
  // Which walker each track id has been: an id never changes walker (no swap when they
  // pass); the one behind may be hidden for a while and get a new id.
  std::vector<int> walker_of(64, -1);
  std::size_t both = 0;
  for (int i = 0; i <= 120; ++i) {  // 3 s: they pass each other (0.8 m apart) at 1.25 s
    const double ts = i * kScanDt;
    const Disc a{-1.0 + 0.8 * ts, 3.0, 0.25};
    const Disc b{1.0 - 0.8 * ts, 3.8, 0.25};
    t.update(cast(laser, {a, b}, 0.01, rng), laser, ts);
    std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> m{};
    const std::size_t n = t.movers(m);
    if (n == 2) ++both;
    for (std::size_t k = 0; k < n; ++k) {
      const bool is_a = std::fabs(m[k].position.y_m - 3.0) < 0.3;
      const bool is_b = std::fabs(m[k].position.y_m - 3.8) < 0.3;
      ASSERT_TRUE(is_a || is_b) << ts;
      ASSERT_LT(m[k].id, walker_of.size());
      int& w = walker_of[m[k].id];
      if (w < 0) w = is_a ? 0 : 1;
      EXPECT_EQ(w, is_a ? 0 : 1) << "t=" << ts << " id " << m[k].id;
      EXPECT_NEAR(m[k].velocity.x_m, is_a ? 0.8 : -0.8, 0.15) << ts;
      EXPECT_NEAR(m[k].velocity.y_m, 0.0, 0.15) << ts;
    }
    if (ts < 0.6) continue;
    ASSERT_GE(n, 1u) << ts;  // the one in front is always seen
  }
  EXPECT_GT(both, 40u);  // both are movers most of the time (before and after the pass)
  std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> m{};
  EXPECT_EQ(t.movers(m), 2u);
}

TEST(ObstacleTracker, BadOptionsAreRejected) {
  ObstacleTracker t;
  ObstacleTrackerOptions o;
  o.min_points = 1;
  EXPECT_FALSE(t.init(o).ok());
  o = {};
  o.min_age_s = 1.0;  // longer than history_s
  EXPECT_FALSE(t.init(o).ok());
  o = {};
  o.gate_m = 0.0;
  EXPECT_FALSE(t.init(o).ok());
  EXPECT_TRUE(t.init({}).ok());
}

// ---- the path watch with movers ----------------------------------------------------------

// Analytic clearance of static discs (nothing else in the world).
class DiscClearance final : public ClearanceMap {
 public:
  explicit DiscClearance(std::vector<Disc> d) : d_(std::move(d)) {}
  [[nodiscard]] double clearance_m(double x, double y) const noexcept override {
    double best = 10.0;
    for (const Disc& d : d_) best = std::min(best, std::hypot(x - d.x, y - d.y) - d.r);
    return std::max(0.0, best);
  }
  [[nodiscard]] bool covers(double, double) const noexcept override { return true; }

 private:
  std::vector<Disc> d_;
};

// The robot drives north along x = 0 at up to `v0`, the walker east along y = line_y from
// x = start_x at 0.8 m/s; the tracker sees it on ray-cast scans. The keep-clear output
// drives a base that follows the command within 2 m/s².
struct MoverRun {
  KeepClear kc;
  ObstacleTracker tracker = make_tracker();
  std::mt19937 rng{17};
  Pose2D robot{0.0, 0.0, std::numbers::pi / 2};
  double v = 0.0;
  double stop_line_gap = std::numeric_limits<double>::infinity();  // centre to the line, stopped
  double min_person_gap = std::numeric_limits<double>::infinity();
  bool crossed = false;  // state kCrossing seen
  bool stopped = false;
  double first_conflict_s = -1.0;

  explicit MoverRun(const KeepClearOptions& o = {}) { EXPECT_TRUE(kc.init(o).ok()); }

  void run(double v0, double line_y, double start_x, double t_end, std::vector<Disc> statics = {},
           bool use_movers = true) {
    v = v0;
    const DiscClearance map(statics);
    constexpr double kDt = 0.01;
    for (int i = 0; i * kDt < t_end; ++i) {
      const double ts = i * kDt;
      const double px = start_x + 0.8 * ts;
      const Disc person{px, line_y, 0.25};
      if (i % 2 == 0) {  // a scan every other cycle (50 Hz here)
        const Pose2D laser = compose(robot, {0.15, 0.0, 0.0});
        std::vector<Disc> world = statics;
        world.push_back(person);
        tracker.update(cast(laser, world, 0.01, rng), laser, ts);
      }
      std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> m{};
      const std::size_t n = use_movers ? tracker.movers(m) : 0;
      const VelocityCommand req{v0, 0.0};
      const VelocityCommand cur{v, 0.0};
      const KeepClearOutput out =
          kc.step(ts, robot, req, cur, map, kDt, {}, std::span<const TrackedObstacle>(m.data(), n));
      crossed |= out.state == KeepClearState::kCrossing;
      if (first_conflict_s < 0.0 &&
          (std::isfinite(out.mover_conflict_m) || std::isfinite(out.conflict_distance_m))) {
        first_conflict_s = ts;
      }
      v = std::clamp(out.cmd.linear_mps, v - 2.0 * kDt, v + 2.0 * kDt);
      robot.y_m += v * kDt;
      if (v < 0.01 && !stopped) stop_line_gap = line_y - robot.y_m;
      stopped |= v < 0.01;
      min_person_gap =
          std::min(min_person_gap, std::hypot(px - robot.x_m, line_y - robot.y_m) - 0.57);
    }
  }
};

TEST(KeepClearMovers, ACrossingTheRobotClearsInTimeIsCrossed) {
  // The walker is 3.5 m from the robot's column: 4.4 s away; the robot at 0.8 m/s passes the
  // line 1.5 m ahead in under 3 s.
  MoverRun r;
  r.run(0.8, 1.5, -3.5, 4.0);
  EXPECT_TRUE(r.crossed);
  EXPECT_FALSE(r.stopped);
  EXPECT_GT(r.min_person_gap, 0.3);
}

TEST(KeepClearMovers, ACrossingTheRobotCannotClearIsStoppedShortOf) {
  // The walker is 1.8 m from the robot's column, the line 2.5 m ahead: it arrives while the
  // robot would be on the line.
  KeepClearOptions o;
  MoverRun r(o);
  r.run(0.8, 2.5, -1.8, 7.0);
  EXPECT_TRUE(r.stopped);
  EXPECT_FALSE(r.crossed);
  // Stopped short: the footprint standoff_m before the walker's disc on its line.
  EXPECT_GE(r.stop_line_gap, o.robot_radius_m + 0.25 + o.standoff_m - 0.05);
  EXPECT_GT(r.min_person_gap, o.standoff_m - 0.05);
  // ... and on its way again once the walker has passed.
  EXPECT_GT(r.robot.y_m, 2.5 + 0.5);
}

TEST(KeepClearMovers, TheTimeMarginDecidesOnBothSides) {
  // The same crossing with the walker just early enough to be stopped for and just late
  // enough to be crossed ahead of (mover_time_margin_s 0.8 s).
  for (const double start_x : {-2.6, -4.2}) {
    MoverRun r;
    r.run(0.8, 1.5, start_x, 6.0);
    if (start_x > -3.0) {
      EXPECT_TRUE(r.stopped) << start_x;
    } else {
      EXPECT_TRUE(r.crossed) << start_x;
      EXPECT_FALSE(r.stopped) << start_x;
    }
  }
}

TEST(KeepClearMovers, TooLateToStopShortItCrossesOnlyAheadOfTheWalker) {
  // The line 1.2 m ahead at 0.8 m/s: when the walker is first tracked, a stop can no longer
  // end standoff_m short of it. Arriving just after the robot has left the stretch (less than
  // mover_time_margin_s), it is crossed ahead of; arriving before, it is stopped for.
  for (const double start_x : {-2.35, -1.6}) {
    MoverRun r;
    r.run(0.8, 1.2, start_x, 6.0);
    if (start_x < -2.0) {
      EXPECT_TRUE(r.crossed) << start_x;
      EXPECT_FALSE(r.stopped) << start_x;
    } else {
      EXPECT_FALSE(r.crossed) << start_x;
      EXPECT_TRUE(r.stopped) << start_x;
    }
    EXPECT_GT(r.min_person_gap, 0.1) << start_x;
  }
}

TEST(KeepClearMovers, AWalkerBehindNearerTableLegsIsSeenEarly) {
  // Seed 96's geometry: the robot drives north at 0.86 m/s towards the walker's line 2.3 m
  // ahead; table legs stand 0.6-0.75 m to the side of the path before the line, so the
  // probes' clearance is theirs. The walker comes from 2.3 m west at 0.8 m/s.
  std::vector<Disc> legs = table_legs(1.1, 1.6);
  MoverRun with;
  with.run(0.86, 2.3, -2.3, 6.0, legs, true);
  MoverRun without;
  without.run(0.86, 2.3, -2.3, 6.0, legs, false);
  ASSERT_GE(with.first_conflict_s, 0.0);
  EXPECT_LT(with.first_conflict_s, 0.6);  // the tracker's min_age_s and a few scans
  EXPECT_TRUE(without.first_conflict_s < 0.0 || without.first_conflict_s > 1.0)
      << without.first_conflict_s;
  EXPECT_TRUE(with.stopped);
  EXPECT_GE(with.stop_line_gap, 0.32 + 0.25 + 0.5 - 0.05);
  EXPECT_GT(with.min_person_gap, 0.3);
}

// ---- the band on the movers' way (local_planner.mover_sweep_s) -----------------------------

// A standing robot with a plan straight east along y = 0; a walker 3 m ahead comes north
// towards the path at 0.8 m/s. The local planner tracks it on ray-cast scans (observe_scan) and
// steps on the clearance of where the walker is (as the costmap would). Returns how deep the
// band's footprint reaches into the walker's next second at the end (< 0: into it) and the
// movers tracked. On, the footprint ends 0.06 m outside the way; off, 0.32 m inside it.
// `arrival`: the sweep from the robot's earliest arrival on (local_planner.mover_sweep_arrival).
std::pair<double, std::size_t> band_into_walkers_way(double sweep_s, bool arrival = false) {
  LocalPlannerOptions o;
  o.band_mover_sweep_s = sweep_s;
  o.band_mover_sweep_arrival = arrival;
  LocalPlanner lp;
  EXPECT_TRUE(lp.init(o).ok());
  const Pose2D robot{0.0, 0.0, 0.0};
  std::vector<Point2D> path;
  for (int i = 0; i <= 70; ++i) path.push_back({0.1 * i, 0.0});
  std::mt19937 rng{5};
  constexpr double kDt = 0.01;
  constexpr int kCycles = 60;
  const auto person_at = [](int i) { return Disc{3.0, -1.23 + 0.8 * kDt * i, 0.25}; };
  EXPECT_EQ(lp.set_plan(path, std::nullopt, robot, DiscClearance({person_at(0)})), BandStatus::kOk);
  for (int i = 0; i <= kCycles; ++i) {
    const Disc person = person_at(i);
    if (i % 2 == 0) {  // scans at 50 Hz
      const Pose2D laser = compose(robot, {0.15, 0.0, 0.0});
      lp.observe_scan(cast(laser, {person}, 0.01, rng), laser, kDt * i);
    }
    (void)lp.step(robot, {}, DiscClearance({person}), 0.0, kDt);
  }
  const Disc end = person_at(kCycles);
  const DiscClearance open({});  // nothing in the way: 10 m free everywhere
  const std::array<TrackedObstacle, 1> walker{
      TrackedObstacle{0, {end.x, end.y}, {0.0, 0.8}, 0.25, 0.0, 0.0, true}};
  const SweptMoverClearance way(open, walker, 1.0);
  double worst = 10.0;
  for (const Bubble& b : lp.band().bubbles()) {
    worst = std::min(worst, way.clearance_m(b.center.x_m, b.center.y_m) - o.band.robot_radius_m);
  }
  return {worst, lp.mover_count()};
}

TEST(LocalPlannerMoverSweep, TheBandKeepsOutOfATrackedWalkersWayOnlyWithTheSweepOn) {
  const auto [on, movers_on] = band_into_walkers_way(1.0);
  const auto [off, movers_off] = band_into_walkers_way(0.0);
  // The walker is tracked as a mover either way (the sweep needs the tracker's velocity).
  EXPECT_EQ(movers_on, 1U);
  EXPECT_EQ(movers_off, 1U);
  EXPECT_GE(on, 0.0);
  EXPECT_LT(off, 0.0);  // bent away from where the walker is: into where they walk next
  // With the arrival the standing robot, about 3 m from the walker's way, could be there only in
  // about 3.7 s (from rest at 0.5 m/s² up to 1 m/s): the walker's next second is long past, so
  // the band bends as without the sweep (the stretch where a path behind them would cross).
  const auto [arrival, movers_arrival] = band_into_walkers_way(1.0, true);
  EXPECT_EQ(movers_arrival, 1U);
  EXPECT_NEAR(arrival, off, 1e-9);
}

}  // namespace
}  // namespace incline::core
