#pragma once
// A laser scan turned into points (and line normals) in the sensor frame: the input of the scan
// matcher and the content of the local maps. Not real-time safe (the vectors may grow; they
// are reused across calls, so after warm-up no allocation happens for scans of the same size).

#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/common/laser_scan.h"

namespace incline::maps::slam2d {

struct ScanPointsOptions {
  double min_range_m = 0.05;  ///< readings closer than this are dropped (sensor housing, dust)
  /// Readings farther than this are dropped. CARMEN logs mark "no return" with 81.83 m and far
  /// returns carry large angular errors (1° at 30 m is 0.5 m), so SLAM uses a shorter limit
  /// than the sensor's own range_max_m (the smaller of the two applies).
  double max_range_m = 30.0;
  /// Neighbours on each side of a beam used to fit the local line that gives its normal.
  int normal_half_window = 2;
  /// A neighbour counts for the normal fit when it is this close to the point, plus
  /// `normal_neighbour_range_factor` × range (beams spread with range).
  double normal_neighbour_distance_m = 0.10;
  double normal_neighbour_range_factor = 0.06;
  /// The fit is a line when the smaller eigenvalue of the neighbour scatter is below this
  /// fraction of the larger one; otherwise the point has no normal (corners, clutter).
  double normal_max_eigen_ratio = 0.1;
  /// Dense scans are thinned after the normals are fitted (on every reading): points closer
  /// than min_point_spacing_m to the last point kept are dropped, so the UTM-30LX's 1081
  /// beams cost the matcher little more than a sparse scan and near walls stop outweighing
  /// far ones. Only scans with more usable points than thin_above_points are thinned (the
  /// 180- and 361-beam CARMEN logs match best at full density); 0 thins every scan.
  double min_point_spacing_m = 0.03;
  int thin_above_points = 500;
  /// With a tilt (LaserTilt::origin_height_m > 0), a return lower than this above the floor
  /// the robot stands on is a drooping beam hitting the floor or a ramp, not a wall: on a
  /// ramp's foot or slope the pitched laser plane cuts the floor a few metres away, and that
  /// line moves with the robot, a phantom wall that drags the match along.
  double min_hit_height_m = 0.10;
};

/// How the laser was tilted when the scan was taken: the rotation from the laser frame to the
/// levelled frame with the laser's heading (gravity along -z), and the height of the laser
/// above the floor under the robot. Levelling also projects each beam onto the floor plane
/// (a beam pitched by p spans r·cos p horizontally). Default: level, height unknown.
struct LaserTilt {
  Eigen::Matrix3d level_R_laser = Eigen::Matrix3d::Identity();
  double origin_height_m = 0.0;  ///< 0: unknown, no floor-hit rejection
};

enum class ScanPointsStatus {
  kOk,
  kTooManyBeams,  ///< count outside 0..LaserScan::kMaxBeams
  kBadGeometry,   ///< non-finite angle_min or angle_increment
};

/// Points of one scan in the sensor frame with, when the neighbourhood is a line, the unit
/// normal of that line pointing towards the sensor.
struct ScanPoints {
  std::vector<Eigen::Vector2d> points;
  std::vector<Eigen::Vector2d> normals;  ///< (0,0) where has_normal is false
  std::vector<unsigned char> has_normal;
  double max_point_range_m = 0.0;  ///< range of the farthest point kept
  int floor_hits = 0;              ///< returns dropped as floor or ramp hits (see LaserTilt)

  [[nodiscard]] int size() const noexcept { return static_cast<int>(points.size()); }
  void clear() noexcept {
    points.clear();
    normals.clear();
    has_normal.clear();
    max_point_range_m = 0.0;
    floor_hits = 0;
  }
};

/// Makes `scan` planar in place for a 2D occupancy grid (the laser map): each return's range
/// becomes the length of its projection on the floor plane under `tilt`, and the floor hits
/// (see ScanPointsOptions::min_hit_height_m) become invalid, so a pitched laser leaves no
/// phantom walls in the map. Returns the number of floor hits. Real-time safe.
int level_scan(core::LaserScan& scan, const ScanPointsOptions& options,
               const LaserTilt& tilt) noexcept;

/// Extracts the usable readings of `scan` into `out` (cleared first), levelled by `tilt`, and
/// fits their normals. Not real-time safe (see the file comment).
ScanPointsStatus extract_scan_points(const core::LaserScan& scan, const ScanPointsOptions& options,
                                     ScanPoints& out, const LaserTilt& tilt = {});

}  // namespace incline::maps::slam2d
