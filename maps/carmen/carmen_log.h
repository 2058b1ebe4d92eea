#pragma once
// Reader for CARMEN text logs (FLASER lines; ODOM and ROBOTLASER1 tolerated) and a writer for
// trajectory files (`timestamp x y theta`). Not real-time safe (file I/O, allocation).

#include <string>
#include <vector>

#include "core/common/expected.h"
#include "core/common/pose2d.h"

namespace incline::maps {

/// One laser reading of a log with the poses recorded with it.
struct CarmenScan {
  double timestamp_s = 0.0;
  float angle_min_rad = 0.0f;
  float angle_increment_rad = 0.0f;
  float max_range_m = 0.0f;  ///< 0 when the line does not say (FLASER)
  std::vector<float> ranges_m;
  core::Pose2D pose;  ///< the laser pose written in the line (x y theta)
  core::Pose2D odom;  ///< the odometry pose (odom_x odom_y odom_theta)
  int line = 0;       ///< 1-based line number in the file
};

struct CarmenLog {
  std::vector<CarmenScan> scans;
  int odom_lines = 0;     ///< ODOM lines seen (not used for scans; FLASER carries odometry)
  int skipped_lines = 0;  ///< malformed lines skipped
  std::vector<std::string> warnings;  ///< one per skipped line: "FILE:LINE: reason"
};

/// Reads every FLASER and ROBOTLASER1 line. A malformed line is skipped with a warning naming
/// its line number; an unreadable file, an empty log or a log without laser lines is an error.
/// FLASER angles follow CARMEN: start at -90°, resolution 180°/n for n in {180, 360, 540} (±1),
/// otherwise the n beams span 180° inclusive.
core::Expected<CarmenLog> read_carmen_log(const std::string& path);

/// One line of a trajectory file.
struct TrajectoryPoint {
  double timestamp_s = 0.0;
  core::Pose2D pose;
};

/// Writes `timestamp x y theta` lines (../shared/spec/cli.md).
core::Expected<void> write_trajectory(const std::string& path,
                                      const std::vector<TrajectoryPoint>& points);
/// Reads a trajectory file; '#' comments and blank lines are ignored; a malformed line is an
/// error naming the line.
core::Expected<std::vector<TrajectoryPoint>> read_trajectory(const std::string& path);

}  // namespace incline::maps
