#include "core/localization/log_localizer.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <string>

namespace incline::core {

bool to_laser_scan(const maps::CarmenScan& line, float no_return_m, LaserScan& scan) noexcept {
  if (line.ranges_m.size() > static_cast<std::size_t>(LaserScan::kMaxBeams)) return false;
  const float limit = line.max_range_m > 0.0f ? line.max_range_m : no_return_m;
  scan.count = static_cast<int>(line.ranges_m.size());
  scan.angle_min_rad = line.angle_min_rad;
  scan.angle_increment_rad = line.angle_increment_rad;
  scan.range_min_m = 0.0f;
  scan.range_max_m = limit;
  scan.stamp_ns = static_cast<std::int64_t>(line.timestamp_s * 1e9);
  for (int i = 0; i < scan.count; ++i) {
    const float r = line.ranges_m[static_cast<std::size_t>(i)];
    scan.ranges_m[static_cast<std::size_t>(i)] = (r > 0.0f && r < limit) ? r : LaserScan::kInvalid;
  }
  return true;
}

std::vector<Pose2D> noisy_odometry(const maps::CarmenLog& log, const MotionModelOptions& noise,
                                   std::uint64_t seed) {
  std::vector<Pose2D> out;
  out.reserve(log.scans.size());
  if (log.scans.empty()) return out;
  const DiffDriveMotionModel model(noise);
  Rng rng(seed);
  out.push_back(log.scans.front().odom);
  for (std::size_t i = 1; i < log.scans.size(); ++i) {
    Pose2D p = out.back();
    model.sample(DiffDriveMotionModel::decompose(log.scans[i - 1].odom, log.scans[i].odom), p, rng);
    out.push_back(p);
  }
  return out;
}

Expected<LogLocalizationResult> localize_log(const maps::CarmenLog& log,
                                             const maps::OccupancyGrid& map,
                                             const LogLocalizationOptions& o) {
  if (log.scans.empty()) return Error{"the log has no scans"};
  for (const auto& s : log.scans) {
    if (s.ranges_m.size() > static_cast<std::size_t>(LaserScan::kMaxBeams)) {
      return Error{"line " + std::to_string(s.line) + ": " + std::to_string(s.ranges_m.size()) +
                   " beams, more than " + std::to_string(LaserScan::kMaxBeams)};
    }
  }
  auto amcl = std::make_unique<Amcl>();
  if (auto r = amcl->init(map, o.amcl); !r) return Error{r.error()};

  std::vector<Pose2D> odom;
  if (o.odom_noise) {
    odom = noisy_odometry(log, *o.odom_noise, o.noise_seed);
  } else {
    for (const auto& s : log.scans) odom.push_back(s.odom);
  }
  if (o.global) {
    amcl->global_localization();
  } else {
    const Eigen::Vector3d var = o.initial_sigma.cwiseProduct(o.initial_sigma);
    amcl->set_pose(o.initial_pose.value_or(log.scans.front().pose), var.asDiagonal());
  }

  LogLocalizationResult res;
  res.scans = static_cast<int>(log.scans.size());
  auto scan = std::make_unique<LaserScan>();
  std::vector<double> err(log.scans.size());
  std::vector<double> yaw_err(log.scans.size());
  double total_us = 0.0;
  double se_odom = 0.0;
  const Pose2D anchor = log.scans.front().pose;
  for (std::size_t i = 0; i < log.scans.size(); ++i) {
    const auto& line = log.scans[i];
    (void)to_laser_scan(line, o.no_return_m, *scan);
    const auto t0 = std::chrono::steady_clock::now();
    const auto r = amcl->update(odom[i], *scan);
    const auto t1 = std::chrono::steady_clock::now();
    if (r.status == AmclUpdateStatus::kUpdated || r.status == AmclUpdateStatus::kNoUsableBeams) {
      const double us = std::chrono::duration<double, std::micro>(t1 - t0).count();
      total_us += us;
      res.max_update_us = std::max(res.max_update_us, us);
      ++res.filter_updates;
    }
    if (amcl->estimate().health == LocalizationHealth::kLost) {
      ++res.lost_scans;
      if (res.first_lost_index < 0) res.first_lost_index = static_cast<int>(i);
    }
    const Pose2D est = amcl->pose_at(odom[i]);
    res.trajectory.push_back({line.timestamp_s, est});
    err[i] = std::hypot(est.x_m - line.pose.x_m, est.y_m - line.pose.y_m);
    if (res.first_localized_index < 0 && err[i] < o.converged_error_m &&
        amcl->estimate().health == LocalizationHealth::kLocalized) {
      res.first_localized_index = static_cast<int>(i);
    }
    yaw_err[i] = angle_diff(est.yaw_rad, line.pose.yaw_rad);
    const Pose2D dr = compose(anchor, between(odom.front(), odom[i]));
    if (o.global_on_lost && amcl->estimate().health == LocalizationHealth::kLost) {
      amcl->global_localization();
      ++res.global_restarts;
    }
    se_odom += std::pow(std::hypot(dr.x_m - line.pose.x_m, dr.y_m - line.pose.y_m), 2);
  }
  const auto n = log.scans.size();
  // Converged from the first scan after which the error stays below the threshold.
  std::size_t from = n;
  for (std::size_t i = n; i-- > 0;) {
    if (err[i] >= o.converged_error_m) break;
    from = i;
  }
  res.converged_index = from < n ? static_cast<int>(from) : -1;
  double se = 0.0;
  double sy = 0.0;
  double se_after = 0.0;
  double sy_after = 0.0;
  for (std::size_t i = 0; i < n; ++i) {
    se += err[i] * err[i];
    sy += yaw_err[i] * yaw_err[i];
    res.max_error_m = std::max(res.max_error_m, err[i]);
    if (i >= from) {
      se_after += err[i] * err[i];
      sy_after += yaw_err[i] * yaw_err[i];
    }
  }
  res.rms_error_m = std::sqrt(se / static_cast<double>(n));
  res.rms_error_yaw_rad = std::sqrt(sy / static_cast<double>(n));
  if (from < n) {
    res.rms_error_after_convergence_m = std::sqrt(se_after / static_cast<double>(n - from));
    res.rms_error_yaw_after_convergence_rad = std::sqrt(sy_after / static_cast<double>(n - from));
  }
  res.odometry_rms_error_m = std::sqrt(se_odom / static_cast<double>(n));
  res.mean_update_us = res.filter_updates > 0 ? total_us / res.filter_updates : 0.0;
  return res;
}

}  // namespace incline::core
