#pragma once
// The controller's options: one struct per module it wires, gathered here, and their mapping
// from the robot's configuration (config/incline.yaml, core/service/config.h). Not real-time
// safe (start-up only).

#include <chrono>
#include <cstdint>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "core/common/pose2d.h"
#include "core/controller/channels.h"
#include "core/local_planner/local_planner.h"
#include "core/localization/amcl.h"
#include "core/navigator/navigator.h"
#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "core/safety/safety_supervisor.h"
#include "core/service/config.h"
#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/rgbd/depth_cloud.h"
#include "drivers/segway/segway_driver.h"
#include "maps/costmap/local_costmap.h"
#include "rt/executive.h"

namespace incline::core::controller {

/// What the control loop does with the robot.
enum class Mode : std::uint8_t {
  kNavigate,  ///< AMCL on a known map, the navigator drives to goals
  kMapping,   ///< a tele-operated tour: scans and clouds go to SLAM and the octree
};
[[nodiscard]] const char* to_string(Mode m) noexcept;

/// Where the sensors sit on the base (base_link: on the ground below the axle centre).
struct SensorMounts {
  double laser_x_m = 0.15;
  double laser_y_m = 0.0;
  double laser_z_m = 0.30;
  double laser_yaw_rad = 0.0;
  double camera_x_m = 0.0;
  double camera_y_m = 0.0;
  double camera_z_m = 0.55;
  double camera_pitch_down_rad = 0.2617993877991494;  ///< 15°
};

struct ControllerOptions {
  Mode mode = Mode::kNavigate;
  rt::ExecutiveOptions executive;
  ChannelOptions channels;
  SensorMounts mounts;

  drivers::segway::SegwayOptions segway;
  drivers::hokuyo::HokuyoOptions hokuyo;
  drivers::rgbd::CloudOptions cloud;

  AmclOptions amcl;
  double initial_std_xy_m = 0.25;  ///< spread of the particles around the initial guess
  double initial_std_yaw_rad = 0.2;
  /// While the navigator waits for localization and the robot stands still, this many scans
  /// are forced through the filter (AMCL otherwise updates only after motion), as ROS amcl's
  /// request_nomotion_update does. 0 disables.
  int standstill_updates = 8;
  /// The odometry a scan is matched with is interpolated at the scan's stamp plus this: the
  /// stamp is the sweep's first beam, the sweep takes 25 ms, the centre beam is halfway.
  std::int64_t scan_time_offset_ns = 12'500'000;

  maps::LocalCostmapOptions costmap;
  bool slope_aware = true;
  LocalPlannerOptions local_planner;
  navigator::NavigatorOptions navigator;
  navigator::Goal default_goal;
  safety::SafetyOptions safety;

  planning::PlannerOptions planner;
  planning::FootprintMapOptions footprint;
  /// The global path keeps this much more clearance than the footprint radius: the elastic
  /// band needs min_bubble_radius_m of free radius on top of the footprint, measured on the
  /// costmap's own cells, so a path drawn at exactly the footprint's limit (smoothing pulls
  /// paths onto it) would be in collision for the band. Ramps 1.2 m wide still fit.
  double planning_margin_m = 0.06;
  planning::Termination termination;
  /// A start the planner finds too close to an obstacle (the robot brushed a wall) is moved to
  /// the nearest free cell within this radius and the path starts with the real start.
  double start_snap_radius_m = 0.5;
  /// A goal in free space but too close to a blocked cell for the planning footprint (which
  /// keeps planning_margin_m more than the robot) is moved to the nearest free cell within this
  /// fraction of its xy tolerance, as move_base's planner tolerance does. The navigator still
  /// judges arrival at the real goal; the rest of the tolerance is left to the local planner
  /// (its own xy tolerance is at most 0.6 of the goal's). A goal in an obstacle, in unknown
  /// space or off the map is never moved.
  double goal_snap_fraction = 0.35;
  std::uint64_t seed = 1;  ///< planner samples and AMCL particles follow it
  service::ServiceConfig service;
  service::RunMode run_mode = service::RunMode::kLoopback;  ///< reported in the status
};

/// Every module's options from the configuration. Config fields without a counterpart in the
/// modules (local_planner.k_prop, k_damp, tiny_bubble_*) are not used.
/// Not real-time safe.
ControllerOptions controller_options(const service::Config& config, Mode mode);

/// The laser's planar pose in base_link.
[[nodiscard]] Pose2D laser_in_base(const SensorMounts& m) noexcept;

}  // namespace incline::core::controller
