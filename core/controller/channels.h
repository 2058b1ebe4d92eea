#pragma once
// Everything that crosses between the controller's threads (../shared/DESIGN.md, "Threads and
// data flow"), as fixed-size plain messages in rt/ queues and mailboxes:
//
//   control → map/plan   PlanRequestMsg (SpscQueue): the navigator's request, and for a
//                        replan the obstacle points the local costmap sees
//                        plan_preempt (atomic flag): a request is queued, stop improving
//                        ScanMsg (SpscQueue, mapping mode): a scan and the odometry at its time
//   map/plan → control   PathMsg (Mailbox): the newest global path, named by path_id
//                        PlanResult (SpscQueue): the answer, echoing the request id
//   service → control    ControlCommand (SpscQueue): goal / cancel / stop from the socket
//                        JoystickMsg (Mailbox, mapping mode): the tele-operator's stick
//   control → service    ServiceStatus (Mailbox): the snapshot `status` answers with
//                        LogEvent (SpscQueue): what happened, formatted off the control thread
//                        Telemetry (SpscQueue): one sample per cycle for reports and pictures
//
// The control thread only ever calls try_push / try_pop / publish / fetch on these: wait-free,
// no allocation. Every queue drops and counts when full; nothing ever blocks the control loop.
// Capacities come from ChannelOptions (sized once, at start-up).

#include <array>
#include <atomic>
#include <cstddef>
#include <cstdint>

#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"
#include "core/navigator/navigator.h"
#include "core/planning/mover_way.h"
#include "core/safety/safety_supervisor.h"
#include "core/service/control_protocol.h"
#include "core/service/service_status.h"
#include "rt/mailbox.h"
#include "rt/spsc_queue.h"

namespace incline::core::controller {

/// Obstacle points a replan request can carry (the 3 m x 4 m window holds 4,800 cells; a
/// person or a chair marks a few dozen).
inline constexpr std::size_t kMaxObstaclePoints = 1024;
/// Tracked movers a reroute request can carry (the local planner's tracker holds 16).
inline constexpr std::size_t kMaxRequestMovers = 16;
/// Vertices of a global path (smoothed VSS-RRT paths have tens).
inline constexpr std::size_t kMaxPathPoints = 1024;

struct PlanRequestMsg {
  navigator::PlanRequest request;
  std::uint32_t obstacle_count = 0;
  std::array<Point2D, kMaxObstaclePoints> obstacles{};
  /// A reroute (PlanRequest::reroute): the tracked movers, moved on to the request's time,
  /// and the robot's forward speed then; the map/plan thread lays their ways from these.
  std::uint32_t mover_count = 0;
  std::array<planning::MovingObstacle, kMaxRequestMovers> movers{};
  double robot_speed_mps = 0.0;
};

struct PathMsg {
  std::uint32_t path_id = 0;  ///< 0: no path yet
  std::uint32_t request_id = 0;
  std::uint32_t count = 0;
  std::array<Point2D, kMaxPathPoints> points{};
};

/// A scan with the base's odometry pose interpolated at the scan's time (mapping mode: SLAM
/// and the placement of depth clouds on the map/plan thread).
struct ScanMsg {
  LaserScan scan;
  Pose2D odom;
  double odom_z_m = 0.0;  ///< height integrated from the base's pitch (ramps)
  /// The base's tilt when the scan was taken (sim/segway convention: world ← base is
  /// Rz(yaw)·Ry(pitch)·Rx(roll)): SLAM levels the scan and drops beams that droop to the floor.
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

/// The tele-operator's stick (mapping tours).
struct JoystickMsg {
  std::uint64_t seq = 0;  ///< 0: no command yet
  std::int64_t stamp_ns = 0;
  double v_mps = 0.0;
  double w_radps = 0.0;
};

/// What the control thread reports; the service thread turns it into a log line.
enum class LogKind : std::uint8_t {
  kStarted,
  kSafetyStop,     ///< a = cause bits
  kSafetyRelease,  ///< a = cause bits of the stop that ended
  kNavState,       ///< a = MissionState, b = Reason
  kGoalFinished,   ///< a = goal index, b = reached
  kPlanRequest,    ///< a = request id, b = with obstacles, c = obstacle points
  kPlanResult,     ///< a = request id, b = PlanStatus, c = path points
  kLocalization,   ///< a = AMCL health (0 uninit, 1 ok, 2 uncertain, 3 lost)
  kSegwayFault,    ///< a = SegwayFault
  kLaserState,     ///< a = HokuyoState
  kCommand,        ///< a = CommandKind, b = CommandResult, c = command id
  kQueueFull,      ///< a = which queue (1 plan requests, 2 scans, 3 clouds, 4 telemetry)
};

struct LogEvent {
  std::int64_t t_ns = 0;
  LogKind kind = LogKind::kStarted;
  double a = 0.0;
  double b = 0.0;
  double c = 0.0;
};

/// One control cycle, for the run report, the pictures and the monitors.
struct Telemetry {
  std::uint64_t cycle = 0;
  std::int64_t t_ns = 0;
  Pose2D odom;
  Pose2D estimate;  ///< map frame (nav mode), the odometry in mapping mode
  bool localized = false;
  std::uint8_t amcl_health = 0;
  double std_xy_m = 0.0;
  double std_yaw_rad = 0.0;
  double pitch_rad = 0.0;
  safety::VelocityCommand requested;
  safety::VelocityCommand command;  ///< what went to the base
  navigator::MissionState nav_state = navigator::MissionState::kIdle;
  navigator::Reason nav_reason = navigator::Reason::kNone;
  safety::SafetyState safety_state = safety::SafetyState::kStopped;
  safety::CauseSet safety_causes = 0;
  std::uint32_t path_id = 0;
  bool goal_finished = false;
  bool goal_reached = false;
  std::uint32_t goal_index = 0;
  std::uint32_t replans = 0;
  std::uint8_t segway_fault = 0;
  std::uint8_t laser_state = 0;
  bool scan = false;              ///< a new scan was taken this cycle
  std::uint8_t local_status = 0;  ///< LocalPlannerStatus of the band this cycle
  float clearance_m = 0.0F;       ///< the band's free radius around the robot
  // The keep-clear filter this cycle (keep_clear.h; kClear when it did not run).
  std::uint8_t keep_clear_state = 0;  ///< KeepClearState
  std::uint8_t movers = 0;            ///< moving tracks the filter watches (capped at 255)
  std::uint32_t mover_id = 0;         ///< the mover in conflict on the band ahead (0: none)
  std::uint32_t path_mover_id = 0;    ///< the mover whose strip it leaves or keeps out of
};

struct ChannelOptions {
  std::size_t plan_queue_capacity = 4;
  std::size_t command_queue_capacity = 16;
  std::size_t scan_queue_capacity = 16;
  std::size_t log_queue_capacity = 256;
  std::size_t telemetry_queue_capacity = 1024;
};

/// The queues and mailboxes, created once at start-up and shared by the threads (each end
/// used by one thread only). Not real-time safe to construct (allocates every slot).
struct Channels {
  explicit Channels(const ChannelOptions& o)
      : plan_requests(o.plan_queue_capacity),
        plan_results(o.plan_queue_capacity),
        commands(o.command_queue_capacity),
        scans(o.scan_queue_capacity),
        log(o.log_queue_capacity),
        telemetry(o.telemetry_queue_capacity) {}

  rt::SpscQueue<PlanRequestMsg> plan_requests;
  /// Raised by the control thread after it pushes a first plan or a replan request: the plan
  /// worker's anytime improvement (PlanRequest::improve) yields to it at once (the planner's
  /// cancel flag). Lowered by the worker when an improvement starts.
  std::atomic<bool> plan_preempt{false};
  rt::SpscQueue<navigator::PlanResult> plan_results;
  rt::Mailbox<PathMsg> path;
  rt::SpscQueue<service::ControlCommand> commands;
  rt::Mailbox<service::ServiceStatus> status;
  rt::Mailbox<JoystickMsg> joystick;
  rt::SpscQueue<ScanMsg> scans;
  rt::SpscQueue<LogEvent> log;
  rt::SpscQueue<Telemetry> telemetry;
};

}  // namespace incline::core::controller
