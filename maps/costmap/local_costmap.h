#pragma once
// The local costmap of the control loop: a rolling window around the robot (3 m × 4 m by
// default, the size the paper found to work on ramps), in the map frame and axis-aligned as
// ROS's local_costmap. Layers, bottom to top:
//   - static: the traversable map (occupied, and optionally unknown, cells are lethal);
//   - obstacles: laser marking, with ray-traced clearing of the cells a beam crossed and
//     optional expiry of marks not seen again;
//   - inflation by the footprint: the exact distance to the nearest lethal cell gives
//     "inscribed" cost within the footprint radius and an exponential decay beyond it.
// Slope awareness (the problem the paper reports: a laser sweeping up a ramp sees the ramp as
// an obstacle): with a GroundSurface, every beam is traced in 3D from the laser using the
// robot's pitch and roll; a hit whose height matches the expected ground height of a floor or
// ramp cell is ground — it clears the beam's cells and marks nothing — while a hit standing
// above the surface (an obstacle on the ramp) is still marked, and a hit above the robot's
// height is ignored.
// Memory is sized by init(); update() and the accessors are real-time safe.

#include <cstdint>
#include <vector>

#include "core/common/expected.h"
#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"
#include "maps/costmap/ground_surface.h"
#include "maps/distance/distance_field.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::maps {

/// Costs per cell, as ROS costmap_2d.
namespace cost {
inline constexpr std::uint8_t kFree = 0;
inline constexpr std::uint8_t kMaxInflated = 252;  ///< just outside the inscribed radius
inline constexpr std::uint8_t kInscribed = 253;    ///< the robot's centre here touches an obstacle
inline constexpr std::uint8_t kLethal = 254;       ///< an obstacle
}  // namespace cost

/// Where the laser sits on the base (base frame: x forward, z up, at the ground contact).
struct LaserMount {
  double x_m = 0.15;  ///< world.md robot defaults: 0.15 m ahead of the axle, 0.30 m high
  double y_m = 0.0;
  double z_m = 0.30;
  double yaw_rad = 0.0;
  double pitch_rad = 0.0;  ///< REP-103: positive tilts the beam plane's front down
};

struct SlopeFilterOptions {
  bool enabled = true;                 ///< only acts when a GroundSurface is set
  double ground_tolerance_m = 0.05;    ///< |hit height − ground height| below this: ground
  double tolerance_per_m_rad = 0.01;   ///< + this × range: attitude and beam-angle errors
  double max_obstacle_height_m = 1.5;  ///< hits this far above the ground are not obstacles
};

struct LocalCostmapOptions {
  double width_m = 3.0;   ///< along the map x axis (ROS width)
  double height_m = 4.0;  ///< along the map y axis (ROS height)
  double resolution_m = 0.05;
  double footprint_radius_m = 0.32;      ///< circular footprint (world.md robot defaults)
  double inflation_radius_m = 0.7;       ///< inflated cost reaches 0 here
  double cost_scaling_per_m = 8.0;       ///< exponential decay rate of the inflated cost
  double mark_range_max_m = 2.5;         ///< hits farther than this (in the plane) are not marked
  double raytrace_range_max_m = 3.0;     ///< beams clear cells up to this far
  double obstacle_timeout_s = 0.0;       ///< > 0: marks not seen again for this long are cleared
  bool static_unknown_is_lethal = true;  ///< unknown cells of the static map block the robot
  LaserMount laser;
  SlopeFilterOptions slope;
};

/// The robot's state for one update: planar pose in the map, and its attitude.
struct RobotAttitude {
  core::Pose2D pose;
  double pitch_rad = 0.0;  ///< REP-103: positive nose down (climbing a ramp gives < 0)
  double roll_rad = 0.0;   ///< REP-103: positive left side up
  /// Height of the base frame in the map; NaN: the ground surface's height under the robot
  /// (0 without a surface).
  double z_m = std::numeric_limits<double>::quiet_NaN();
};

enum class CostmapStatus {
  kOk,
  kNotInitialized,
  kInvalidPose,  ///< pose or attitude not finite
  kInvalidScan,  ///< beam count or angles out of range
};

struct CostmapUpdateResult {
  CostmapStatus status = CostmapStatus::kNotInitialized;
  int beams_used = 0;
  int marked = 0;         ///< obstacle hits marked this update
  int ground_hits = 0;    ///< hits recognised as the floor or a ramp surface
  int overhead_hits = 0;  ///< hits above max_obstacle_height_m
  int expired = 0;        ///< marks cleared by obstacle_timeout_s
  int lethal_cells = 0;   ///< lethal cells in the window after the update
};

class LocalCostmap {
 public:
  /// Sizes every layer. Not real-time safe. Errors name the bad option.
  core::Expected<void> init(const LocalCostmapOptions& options);

  /// The static traversable map underneath (not owned; nullptr: none). Real-time safe.
  void set_static_map(const OccupancyGrid* map) noexcept { static_map_ = map; }
  /// The ground surface for slope awareness (not owned; nullptr or invalid: off). Real-time
  /// safe.
  void set_ground_surface(const GroundSurface* ground) noexcept {
    ground_ = (ground != nullptr && ground->valid()) ? ground : nullptr;
  }

  /// Re-centres the window on the robot, inserts the scan, expires old marks, and recomputes
  /// the combined layer and the inflation. `stamp_s` is the time of the scan (any monotonic
  /// clock). Real-time safe.
  CostmapUpdateResult update(const RobotAttitude& robot, const core::LaserScan& scan,
                             double stamp_s) noexcept;
  /// Only re-centres the window and recomputes the costs (no scan this cycle). Real-time safe.
  CostmapUpdateResult update_without_scan(const RobotAttitude& robot, double stamp_s) noexcept;
  /// Forgets every laser mark. Real-time safe.
  void clear_obstacles() noexcept;

  /// The window's geometry in the map frame (origin moves with the robot). Real-time safe.
  [[nodiscard]] const GridGeometry& geometry() const noexcept { return geometry_; }
  /// Cost of a window cell (kLethal outside the window). Real-time safe.
  [[nodiscard]] std::uint8_t cost(CellIndex c) const noexcept;
  [[nodiscard]] std::uint8_t cost_at_world(double x_m, double y_m) const noexcept;
  /// Distance from a world point's cell to the nearest lethal cell (0 outside the window or
  /// on a lethal cell; +inf when the window holds none). Real-time safe.
  [[nodiscard]] double distance_at_world(double x_m, double y_m) const noexcept;
  /// True when the laser layer holds a mark in the cell. Real-time safe.
  [[nodiscard]] bool obstacle_marked(CellIndex c) const noexcept;
  [[nodiscard]] bool obstacle_marked_at_world(double x_m, double y_m) const noexcept;
  [[nodiscard]] const LocalCostmapOptions& options() const noexcept { return o_; }
  [[nodiscard]] bool initialized() const noexcept { return !cost_.empty(); }

 private:
  void move_window(const core::Pose2D& pose) noexcept;
  void insert_scan(const RobotAttitude& robot, const core::LaserScan& scan, double stamp_s,
                   CostmapUpdateResult& r) noexcept;
  void clear_ray(int x0, int y0, int x1, int y1, bool include_end) noexcept;
  void expire(double stamp_s, CostmapUpdateResult& r) noexcept;
  void compute_costs(CostmapUpdateResult& r) noexcept;

  LocalCostmapOptions o_;
  GridGeometry geometry_;
  long origin_ix_ = 0;  // window origin in whole cells of the map frame
  long origin_iy_ = 0;
  bool placed_ = false;
  const OccupancyGrid* static_map_ = nullptr;
  const GroundSurface* ground_ = nullptr;

  std::vector<std::uint8_t> obstacle_;  // laser marks
  std::vector<std::uint8_t> obstacle_tmp_;
  std::vector<float> seen_s_;  // time of the last mark
  std::vector<float> seen_tmp_;
  std::vector<std::uint8_t> lethal_;  // combined lethal mask
  std::vector<std::uint8_t> cost_;
  DistanceField distance_;
  double stamp_base_s_ = 0.0;  // seen_s_ is relative to this (float precision)
  bool have_stamp_base_ = false;
  // Per beam of the current scan: the end cell to mark (−1: none).
  std::vector<std::int32_t> mark_x_;
  std::vector<std::int32_t> mark_y_;
};

}  // namespace incline::maps
