#pragma once
// Offline AMCL on a recorded CARMEN log (`incline localize`): the scans and the odometry poses
// of the log drive the same Amcl the robot runs, optionally with seeded odometry noise added
// by the differential motion model, and the result is compared with the log's own poses (the
// reference trajectory of a corrected log). Not real-time safe (allocates the output); the
// filter inside it is the real-time one.

#include <cstdint>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/common/expected.h"
#include "core/common/pose2d.h"
#include "core/localization/amcl.h"
#include "core/localization/motion_model.h"
#include "maps/carmen/carmen_log.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core {

struct LogLocalizationOptions {
  AmclOptions amcl;
  /// Noise added to the log's odometry, step by step, by the motion model with these alphas.
  std::optional<MotionModelOptions> odom_noise;
  std::uint64_t noise_seed = 1;
  /// Start from global localization instead of the first scan's logged pose.
  bool global = false;
  /// Start here instead of at the first scan's logged pose (ignored with `global`).
  std::optional<Pose2D> initial_pose;
  Eigen::Vector3d initial_sigma{0.1, 0.1, 0.05};  ///< x, y (m), yaw (rad) of the start cloud
  /// Readings at or beyond this are "no return" (CARMEN FLASER writes the sensor maximum,
  /// e.g. 81.91 m for a SICK LMS); used when the log line does not give a maximum range.
  float no_return_m = 80.0f;
  /// Restart global localization when the health verdict turns kLost (what a navigator does
  /// after a kidnap); otherwise only the filter's own random particles recover.
  bool global_on_lost = false;
  /// Position error below which a scan counts as localized for `converged_index`.
  double converged_error_m = 0.5;
};

struct LogLocalizationResult {
  std::vector<maps::TrajectoryPoint> trajectory;  ///< one per scan: the base pose estimate
  int scans = 0;
  int filter_updates = 0;
  int lost_scans = 0;              ///< scans at which the health verdict was kLost
  int first_lost_index = -1;       ///< first scan with the verdict kLost
  int global_restarts = 0;         ///< global localizations started by global_on_lost
  int first_localized_index = -1;  ///< first scan with error < converged_error_m and kLocalized
  int converged_index = -1;        ///< first scan from which the error stays < converged_error_m
  // Errors against the log's poses, over all scans and from converged_index on.
  double rms_error_m = 0.0;
  double rms_error_yaw_rad = 0.0;
  double max_error_m = 0.0;
  double rms_error_after_convergence_m = 0.0;
  double rms_error_yaw_after_convergence_rad = 0.0;
  double odometry_rms_error_m = 0.0;  ///< the (noisy) odometry alone, anchored at scan 0
  double mean_update_us = 0.0;        ///< wall time per filter update
  double max_update_us = 0.0;
};

/// Runs AMCL over the log against `map`. Errors: an empty log, a scan wider than
/// LaserScan::kMaxBeams (naming its line), or options Amcl::init rejects.
Expected<LogLocalizationResult> localize_log(const maps::CarmenLog& log,
                                             const maps::OccupancyGrid& map,
                                             const LogLocalizationOptions& options);

/// Copies a log line into a LaserScan; readings at or beyond `no_return_m` (or the line's
/// max range when it gives one) or not positive become NaN. Returns false when the line has
/// more beams than LaserScan::kMaxBeams. Real-time safe.
bool to_laser_scan(const maps::CarmenScan& line, float no_return_m, LaserScan& scan) noexcept;

/// The log's odometry with motion-model noise: each step between consecutive odometry poses
/// is perturbed by `noise`, starting at the first pose. Not real-time safe.
std::vector<Pose2D> noisy_odometry(const maps::CarmenLog& log, const MotionModelOptions& noise,
                                   std::uint64_t seed);

}  // namespace incline::core
