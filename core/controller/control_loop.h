#pragma once
// The control thread's work: the stages of the 100 Hz cycle on the rt::Executive, in order
// (../shared/DESIGN.md):
//
//   drivers    poll the Segway (CAN) and the Hokuyo (SCIP bytes); take a new scan; in mapping
//              mode grab a depth frame
//   odometry   the base's wheel odometry into a short history (scans are matched with the
//              odometry at their own time), the height integrated from the pitch
//   amcl       on a new scan: the particle filter against the laser map (navigate mode);
//              in mapping mode the scan goes to SLAM on the map/plan thread instead
//   costmap    the rolling local costmap around the AMCL pose (slope-aware)
//   navigator  commands from the control socket, plan results, the mission state machine,
//              plan requests to the map/plan thread (with the local obstacles for a replan)
//   band       the elastic band and its velocity controller (or the recovery rotation, or the
//              tele-operator's stick in mapping mode)
//   safety     the supervisor: limits, stale data, driver faults, operator stop
//   can_out    one 0x413 to the base; telemetry, status and log events for the other threads
//
// Every stage is real-time safe: all memory is sized in create(), the stages only touch
// preallocated buffers and the wait-free rt/ channels. Nothing here reads the simulator's
// truth: the loop sees the devices through their drivers only.

#include <array>
#include <atomic>
#include <cstdint>
#include <memory>
#include <optional>

#include "core/common/expected.h"
#include "core/common/laser_scan.h"
#include "core/controller/channels.h"
#include "core/controller/options.h"
#include "core/local_planner/clearance.h"
#include "core/local_planner/local_planner.h"
#include "core/localization/amcl.h"
#include "core/navigator/navigator.h"
#include "core/safety/safety_supervisor.h"
#include "core/service/service_status.h"
#include "core/service/signals.h"
#include "drivers/can/can_bus.h"
#include "drivers/hokuyo/byte_stream.h"
#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/rgbd/depth_cloud.h"
#include "drivers/rgbd/depth_source.h"
#include "drivers/segway/segway_driver.h"
#include "maps/costmap/ground_surface.h"
#include "maps/costmap/local_costmap.h"
#include "maps/grid/occupancy_grid.h"
#include "rt/executive.h"

namespace incline::core::controller {

/// The robot's devices as the control loop sees them (owned by the caller; real hardware or
/// the simulator's device ends).
struct ControlDevices {
  drivers::can::CanBus* can = nullptr;
  drivers::hokuyo::ByteStream* laser = nullptr;
  drivers::rgbd::DepthSource* depth = nullptr;  ///< optional
};

/// The maps of navigate mode (owned by the caller, alive while the loop runs).
struct NavigationMaps {
  const maps::OccupancyGrid* traversable = nullptr;  ///< the costmap's static layer
  const maps::OccupancyGrid* laser = nullptr;        ///< AMCL's map
  const maps::GroundSurface* ground = nullptr;       ///< slope awareness; may be null
};

/// How the robot gets its first pose (navigate mode).
struct InitialPose {
  bool global = false;  ///< particles over the whole free space
  Pose2D guess;
  double std_xy_m = 0.25;
  double std_yaw_rad = 0.2;
};

/// Hands depth frames to whoever maps them (the map/plan thread's cloud queue). Real-time
/// safe: publish() must not block or allocate.
class CloudSink {
 public:
  virtual ~CloudSink() = default;
  /// A cloud in the camera body frame (x forward) and the pose of the camera in the odometry
  /// frame at its time (3D: the base's odometry, the integrated height, pitch and roll).
  virtual void publish(const drivers::rgbd::PointCloud& cloud,
                       const Eigen::Isometry3f& odom_T_camera, std::int64_t stamp_ns) noexcept = 0;
};

/// Counters of the loop (read on the driving thread or after the run).
struct ControlCounters {
  std::uint64_t scans = 0;
  std::uint64_t amcl_updates = 0;
  std::uint64_t amcl_forced = 0;
  std::uint64_t depth_frames = 0;
  std::uint64_t plan_requests = 0;
  std::uint64_t plan_requests_dropped = 0;
  std::uint64_t plan_results = 0;
  std::uint64_t paths_set = 0;
  std::uint64_t scans_dropped = 0;
  std::uint64_t telemetry_dropped = 0;
  std::uint64_t log_dropped = 0;
  std::uint64_t commands = 0;
  std::uint64_t joystick_stale_cycles = 0;
};

class ControlLoop {
 public:
  /// Builds every module with its memory. `maps` is required in navigate mode. Not real-time
  /// safe. Errors name the module and the option.
  static Expected<std::unique_ptr<ControlLoop>> create(const ControllerOptions& options,
                                                       const ControlDevices& devices,
                                                       const NavigationMaps* maps,
                                                       Channels& channels);
  ~ControlLoop();
  ControlLoop(const ControlLoop&) = delete;
  ControlLoop& operator=(const ControlLoop&) = delete;

  /// Registers the stages, in cycle order. Not real-time safe.
  rt::AddStageStatus register_stages(rt::Executive& executive);
  /// Navigate mode: the filter's start (before the first cycle). Not real-time safe.
  void set_initial_pose(const InitialPose& pose);
  /// Mapping mode: where the clouds go (before the first cycle; may be null).
  void set_cloud_sink(CloudSink* sink) noexcept { cloud_sink_ = sink; }

  /// Asks the loop to stop the robot and report when it is at rest (SIGTERM). Any thread,
  /// real-time safe.
  void request_shutdown() noexcept { shutdown_requested_.store(true, std::memory_order_release); }
  /// True once the robot has been at rest after a shutdown request (or the sequence timed
  /// out). Any thread.
  [[nodiscard]] bool shutdown_done() const noexcept {
    return shutdown_done_.load(std::memory_order_acquire);
  }

  // The stages. Real-time safe.
  void stage_drivers(const rt::CycleInfo& c) noexcept;
  void stage_odometry(const rt::CycleInfo& c) noexcept;
  void stage_amcl(const rt::CycleInfo& c) noexcept;
  void stage_costmap(const rt::CycleInfo& c) noexcept;
  void stage_navigator(const rt::CycleInfo& c) noexcept;
  void stage_band(const rt::CycleInfo& c) noexcept;
  void stage_safety(const rt::CycleInfo& c) noexcept;
  void stage_can_out(const rt::CycleInfo& c) noexcept;

  // Read on the driving thread, or after the loop stopped.
  [[nodiscard]] const safety::SafetySupervisor& safety() const noexcept { return *safety_; }
  [[nodiscard]] const navigator::Navigator& navigator() const noexcept { return *navigator_; }
  [[nodiscard]] const drivers::segway::SegwayDriver& base() const noexcept { return *base_; }
  [[nodiscard]] const drivers::hokuyo::HokuyoDriver& laser() const noexcept { return *laser_; }
  [[nodiscard]] const Amcl* amcl() const noexcept { return amcl_.get(); }
  [[nodiscard]] const maps::LocalCostmap* costmap() const noexcept { return costmap_.get(); }
  [[nodiscard]] const LocalPlanner* local_planner() const noexcept { return local_.get(); }
  [[nodiscard]] const ControlCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const ControllerOptions& options() const noexcept { return o_; }
  /// The robot's pose in the map (navigate) or the odometry (mapping), this cycle.
  [[nodiscard]] const Pose2D& pose() const noexcept { return pose_; }

 private:
  struct OdomSample {
    std::int64_t t_ns = 0;
    Pose2D odom;
    double z_m = 0.0;
  };
  static constexpr std::size_t kOdomHistory = 64;

  ControlLoop(const ControllerOptions& options, Channels& channels);
  Expected<void> init(const ControlDevices& devices, const NavigationMaps* maps);

  [[nodiscard]] OdomSample odom_at(std::int64_t t_ns) const noexcept;
  void collect_obstacles(PlanRequestMsg& msg) const noexcept;
  /// A reroute's movers (PlanRequestMsg::movers), or none. Real-time safe.
  void collect_movers(PlanRequestMsg& msg) const noexcept;
  void log(std::int64_t t_ns, LogKind kind, double a = 0, double b = 0, double c = 0) noexcept;
  void publish_status(std::int64_t now_ns) noexcept;
  void follow(std::uint32_t path_id, const navigator::Goal& goal, double dt_s) noexcept;

  ControllerOptions o_;
  Channels& ch_;
  rt::Executive* executive_ = nullptr;

  std::unique_ptr<drivers::segway::SegwayDriver> base_;
  std::unique_ptr<drivers::hokuyo::HokuyoDriver> laser_;
  drivers::rgbd::DepthSource* depth_ = nullptr;
  std::unique_ptr<drivers::rgbd::DepthCloudConverter> cloud_converter_;
  drivers::rgbd::DepthFrame depth_frame_;
  drivers::rgbd::PointCloud cloud_;
  CloudSink* cloud_sink_ = nullptr;

  std::unique_ptr<Amcl> amcl_;
  std::unique_ptr<maps::LocalCostmap> costmap_;
  std::unique_ptr<CostmapClearance> clearance_;
  std::unique_ptr<LocalPlanner> local_;
  std::unique_ptr<navigator::Navigator> navigator_;
  std::unique_ptr<safety::SafetySupervisor> safety_;
  service::ShutdownSequence shutdown_;
  maps::GroundSurface ground_{};

  // Per-cycle state.
  std::int64_t now_ns_ = 0;
  bool have_scan_ = false;
  std::unique_ptr<LaserScan> scan_;
  std::unique_ptr<ScanMsg> scan_msg_;
  std::unique_ptr<PlanRequestMsg> request_msg_;
  std::int64_t last_scan_ns_ = 0;
  std::array<OdomSample, kOdomHistory> odom_hist_{};
  std::size_t odom_head_ = 0;  // next slot
  std::size_t odom_count_ = 0;
  Pose2D last_odom_;
  bool have_odom_ = false;
  double z_m_ = 0.0;
  Pose2D pose_;
  std::int64_t loc_stamp_ns_ = 0;
  double loc_correction_xy_m_ = 0.0;  // this cycle's filter correction (navigator input)
  double loc_correction_yaw_rad_ = 0.0;
  int standstill_left_ = 0;
  navigator::NavigatorOutput nav_out_;
  navigator::LocalReport local_report_;
  LocalPlannerStatus local_status_ = LocalPlannerStatus::kIdle;
  double local_clearance_m_ = 0.0;
  std::uint32_t local_path_id_ = 0;
  service::OperatorState operator_;
  safety::VelocityCommand requested_;
  bool emergency_brake_ = false;  ///< this cycle's request brakes for a near obstacle
  KeepClearState keep_state_ = KeepClearState::kClear;  ///< this cycle's, for the telemetry
  std::uint32_t keep_mover_id_ = 0;
  std::uint32_t keep_path_mover_id_ = 0;
  bool base_starting_ = true;  ///< the base has not yet been ready (or faulted) since start
  safety::SafetyOutput safety_out_;
  std::uint64_t last_misses_ = 0;
  bool deadline_missed_ = false;
  std::uint64_t status_seq_ = 0;
  std::uint64_t cycle_ = 0;
  JoystickMsg joystick_;

  // Change detection for log events.
  navigator::MissionState last_state_ = navigator::MissionState::kIdle;
  navigator::Reason last_reason_ = navigator::Reason::kNone;
  safety::SafetyState last_safety_ = safety::SafetyState::kStopped;
  safety::CauseSet last_causes_ = 0;
  drivers::segway::SegwayFault last_segway_ = drivers::segway::SegwayFault::kNoStatusYet;
  drivers::hokuyo::HokuyoState last_laser_ = drivers::hokuyo::HokuyoState::kStarting;
  LocalizationHealth last_health_ = LocalizationHealth::kUninitialized;

  std::atomic<bool> shutdown_requested_{false};
  std::atomic<bool> shutdown_done_{false};
  ControlCounters counters_;
};

/// Maps the local planner's status onto what the navigator understands. Real-time safe.
[[nodiscard]] navigator::LocalStatus local_status(LocalPlannerStatus s) noexcept;

/// Driver fault bits of SafetyInput::driver_fault_flags.
inline constexpr std::uint32_t kFaultSegway = 1u << 0;
inline constexpr std::uint32_t kFaultLaser = 1u << 1;

}  // namespace incline::core::controller
