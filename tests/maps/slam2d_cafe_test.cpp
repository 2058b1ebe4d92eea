// 2D SLAM on the simulated café (issue 6: RMS error against the true poses ≤ 3 cm): the
// loopback simulator drives the mapping tour (config/tasks/mapping_tour.yaml) with the teleop
// stand-in; the real Segway and Hokuyo drivers deliver wheel odometry and scans, and Slam2D
// gets each scan with the odometry interpolated at the scan's time, as the map/plan thread
// would. The SLAM never sees the truth; the evaluation compares afterwards.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <deque>

#include <gtest/gtest.h>

#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/segway/segway_driver.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/task.h"
#include "drivers/sim/teleop.h"
#include "maps/slam2d/slam2d.h"

namespace incline::maps::slam2d {
namespace {

using core::Pose2D;
namespace sim = drivers::sim;

constexpr std::int64_t kMs = 1'000'000;

Pose2D interpolate(const Pose2D& a, const Pose2D& b, double f) {
  return {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m),
          core::normalize_angle(a.yaw_rad + f * core::angle_diff(b.yaw_rad, a.yaw_rad))};
}

// Pose at time t from stamped samples (sorted); false when t is outside them.
template <class Samples, class Get>
bool pose_at(const Samples& s, std::int64_t t, Get get, Pose2D& out) {
  if (s.empty() || t < s.front().first || t > s.back().first) return false;
  auto it = std::lower_bound(s.begin(), s.end(), t,
                             [](const auto& e, std::int64_t v) { return e.first < v; });
  if (it == s.begin()) {
    out = get(*it);
    return true;
  }
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double f = b.first == a.first
                       ? 0.0
                       : static_cast<double>(t - a.first) / static_cast<double>(b.first - a.first);
  out = interpolate(get(a), get(b), f);
  return true;
}

// Least-squares SE(2) alignment of `est` onto `truth` (Umeyama without scale) and the RMS of
// the remaining position errors: the absolute trajectory error (and its largest, in *max_m).
double ate_rms(const std::vector<Pose2D>& est, const std::vector<Pose2D>& truth,
               double* max_m = nullptr) {
  const auto n = static_cast<double>(est.size());
  Eigen::Vector2d me = Eigen::Vector2d::Zero();
  Eigen::Vector2d mt = Eigen::Vector2d::Zero();
  for (std::size_t i = 0; i < est.size(); ++i) {
    me += Eigen::Vector2d(est[i].x_m, est[i].y_m);
    mt += Eigen::Vector2d(truth[i].x_m, truth[i].y_m);
  }
  me /= n;
  mt /= n;
  double sxx = 0.0;
  double sxy = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const Eigen::Vector2d e = Eigen::Vector2d(est[i].x_m, est[i].y_m) - me;
    const Eigen::Vector2d t = Eigen::Vector2d(truth[i].x_m, truth[i].y_m) - mt;
    sxx += e.dot(t);
    sxy += e.x() * t.y() - e.y() * t.x();
  }
  const double th = std::atan2(sxy, sxx);
  const Eigen::Rotation2Dd r(th);
  double sum = 0.0;
  double largest = 0.0;
  for (std::size_t i = 0; i < est.size(); ++i) {
    const Eigen::Vector2d e = r * (Eigen::Vector2d(est[i].x_m, est[i].y_m) - me) + mt;
    const double d2 = (e - Eigen::Vector2d(truth[i].x_m, truth[i].y_m)).squaredNorm();
    sum += d2;
    largest = std::max(largest, d2);
  }
  if (max_m != nullptr) *max_m = std::sqrt(largest);
  return std::sqrt(sum / n);
}

struct CafeRun {
  std::vector<Pose2D> slam;   // base poses from SLAM, per scan
  std::vector<Pose2D> odom;   // base poses from the wheel odometry, per scan
  std::vector<Pose2D> truth;  // true base poses, per scan
  SlamStatistics stats;
  int nodes = 0;
  double distance_m = 0.0;
  bool finished = false;
};

CafeRun run_cafe_tour(const Slam2DOptions& options, bool with_tilt = true) {
  CafeRun out;
  auto task = sim::load_task(std::string(INCLINE_SOURCE_DIR) + "/config/tasks/mapping_tour.yaml");
  EXPECT_TRUE(task) << task.error();
  if (!task) return out;
  sim::LoopbackOptions lo = sim::LoopbackOptions::for_mapping(*task);
  lo.depth_enabled = false;  // 2D SLAM only
  auto created = sim::LoopbackSim::create(task->world, lo);
  EXPECT_TRUE(created) << created.error();
  if (!created) return out;
  sim::LoopbackSim& s = **created;
  drivers::segway::SegwayDriver base(s.robot().can(), drivers::segway::SegwayOptions{});
  drivers::hokuyo::HokuyoDriver laser(*s.robot().laser_stream(), drivers::hokuyo::HokuyoOptions{});
  sim::TeleopOptions teleop_options;
  teleop_options.speed_mps = task->mapping->speed_mps;
  sim::TeleopRouteFollower teleop(task->mapping->route, teleop_options);

  Slam2D slam(options);
  std::deque<std::pair<std::int64_t, Pose2D>> odom_history;
  struct Pending {
    core::LaserScan scan;
    BaseTilt tilt;  // the base's tilt when the scan arrived
  };
  std::vector<std::pair<std::int64_t, Pending>> pending;
  core::LaserScan scan;
  const Pose2D laser_in_base = options.laser_in_base;
  std::vector<std::int64_t> stamps;
  std::vector<Pose2D> odom_at_scan;
  const std::int64_t limit_ns = 400'000 * kMs;
  for (std::int64_t t = 0; t <= limit_ns; t += 10 * kMs) {
    s.step_to(t);
    base.poll(t);
    laser.poll(t);
    const auto& st = base.state();
    if (st.odom_valid) {
      odom_history.emplace_back(st.odom_stamp_ns, st.odom);
      while (odom_history.size() > 200) odom_history.pop_front();
    }
    if (laser.take_scan(scan)) {
      pending.emplace_back(
          scan.stamp_ns,
          Pending{scan, with_tilt ? BaseTilt{st.roll_rad, st.pitch_rad} : BaseTilt{}});
    }
    // A scan is processed once odometry newer than it has arrived (interpolation, no
    // extrapolation), as the map/plan thread would.
    while (!pending.empty()) {
      Pose2D odom;
      if (!pose_at(
              odom_history, pending.front().first, [](const auto& e) { return e.second; }, odom)) {
        if (!odom_history.empty() && pending.front().first < odom_history.front().first) {
          pending.erase(pending.begin());  // older than any odometry: drop
          continue;
        }
        break;
      }
      const ScanUpdate up =
          slam.add_scan(pending.front().second.scan, odom, pending.front().second.tilt);
      if (up.scan_index >= 0) {
        stamps.push_back(pending.front().first);
        odom_at_scan.push_back(odom);
      }
      pending.erase(pending.begin());
    }
    const auto cmd = teleop.update(s.evaluation().true_pose().planar(), 0.01);
    base.send_command(t, cmd.v_mps, cmd.w_radps);
    if (cmd.done) {
      out.finished = true;
      break;
    }
  }
  // Truth at the scans' times.
  std::vector<std::pair<std::int64_t, Pose2D>> truth;
  for (const auto& ts : s.evaluation().trajectory()) truth.emplace_back(ts.t_ns, ts.pose.planar());
  for (std::size_t i = 0; i < stamps.size(); ++i) {
    Pose2D t;
    if (!pose_at(
            truth, stamps[i], [](const auto& e) { return e.second; }, t))
      continue;
    out.truth.push_back(t);
    out.slam.push_back(
        core::compose(slam.scan_pose(static_cast<int>(i)), core::inverse(laser_in_base)));
    out.odom.push_back(odom_at_scan[i]);
  }
  out.stats = slam.statistics();
  out.nodes = slam.node_count();
  out.distance_m = s.evaluation().distance_m();
  return out;
}

double max_error(const std::vector<Pose2D>& est, const std::vector<Pose2D>& truth) {
  double m = 0.0;
  (void)ate_rms(est, truth, &m);
  return m;
}

// The options map_run uses (config/incline.yaml's mapping section and the mounts).
Slam2DOptions cafe_options() {
  Slam2DOptions o;
  o.laser_in_base = {0.15, 0.0, 0.0};  // the simulated UTM-30LX mount (config default)
  o.laser_height_m = 0.30;
  o.loop_search_radius_m = 8.0;
  o.loop_min_travel_m = 4.0;
  return o;
}

void print_run(const char* what, const CafeRun& r, double slam_rms, double odom_rms) {
  const auto& st = r.stats;
  std::printf(
      "cafe tour (%s): %.1f m, %zu scans, %d nodes, %d loop closures, %lld floor hits dropped; "
      "ATE RMS slam %.4f m (max %.4f), odometry %.4f m; SLAM CPU %.2f s (local map %.2f, match "
      "%.2f, loop map %.2f, loop match %.2f, consistency %.2f, SPA %.2f)\n",
      what, r.distance_m, r.slam.size(), r.nodes, st.loops_accepted,
      static_cast<long long>(st.floor_hits), slam_rms, max_error(r.slam, r.truth), odom_rms,
      st.local_map_s + st.local_match_s + st.loop_map_s + st.loop_match_s + st.consistency_s +
          st.optimize_s,
      st.local_map_s, st.local_match_s, st.loop_map_s, st.loop_match_s, st.consistency_s,
      st.optimize_s);
}

// The tour climbs the ramp: with the base's tilt, the scans are levelled and the backward
// beams that droop onto the floor behind the ramp's foot are dropped (issue 9: without them,
// a phantom wall moving with the robot dragged the match along the ramp by 0.3 m).
TEST(Slam2DCafe, MappingTourRmsErrorWithinThreeCentimetres) {
  const CafeRun r = run_cafe_tour(cafe_options());
  ASSERT_TRUE(r.finished) << "the tour did not finish";
  ASSERT_GT(r.slam.size(), 1000u);
  const double slam_rms = ate_rms(r.slam, r.truth);
  const double odom_rms = ate_rms(r.odom, r.truth);
  print_run("tilt-aware", r, slam_rms, odom_rms);
  RecordProperty("ate_rms_m", std::to_string(slam_rms));
  RecordProperty("odometry_ate_rms_m", std::to_string(odom_rms));
  EXPECT_LE(slam_rms, 0.03);
  EXPECT_LE(max_error(r.slam, r.truth), 0.08);
  EXPECT_LT(slam_rms, odom_rms);
  EXPECT_GT(r.stats.floor_hits, 0);  // the ramp's foot and slope make them
}

// The other side: the same tour without the tilt (a planar scan model) goes wrong on the
// ramp, so the test above measures the levelling, not an easy route.
TEST(Slam2DCafe, WithoutTheTiltTheRampDragsTheMatch) {
  const CafeRun r = run_cafe_tour(cafe_options(), /*with_tilt=*/false);
  ASSERT_TRUE(r.finished) << "the tour did not finish";
  const double slam_rms = ate_rms(r.slam, r.truth);
  print_run("planar", r, slam_rms, ate_rms(r.odom, r.truth));
  EXPECT_EQ(r.stats.floor_hits, 0);
  EXPECT_GT(max_error(r.slam, r.truth), 0.08);
}

}  // namespace
}  // namespace incline::maps::slam2d
