#pragma once
// The mission state machine: takes goals in order, asks the map/plan thread for paths, tells the
// local planner what to do, and decides when a goal is reached or has failed, and why.
//
// Pure: no threads, no I/O, no clock of its own. The wiring calls step() once per control cycle
// with a NavigatorInput (time, localization, local-planner report, at most one plan result) and
// forwards the NavigatorOutput: the command for the local planner and, when present, a plan
// request to push on the rt::SpscQueue to the map/plan thread. All memory (the goal queue) is
// sized at construction; step(), add_goal(), cancel() and status() are real-time safe.
//
//   idle ──goal──► localizing ──localized──► planning ──ok──► following ──goal_reached──► reached
//                     │ timeout                 │ unreachable      │ blocked / band_broken /
//                     ▼                         ▼ invalid_goal     │ path off the map
//                   failed ◄────────────────── failed (no_path)    ▼
//                     ▲                                         replanning ──ok──► following
//                     │ timeout / too many   lost / relocalized     │ blocked too long
//                     └──────────── recovering ◄── (any active) ────┘──► failed (blocked)
//
// Anytime improvement: the fast replan's path is followed at once (latency first); then, while
// following it, the navigator asks the map/plan thread every improve_interval_s for a better
// path to the same goal from the current pose with the current obstacles (PlanRequest::improve,
// at most improve_max_attempts per replan). The answer carries a path only when the worker
// found one clearly shorter than what is left of the current one; the navigator then switches
// to it without stopping, and asks no more until the next replan (hysteresis: one switch per
// replan, so no oscillation between the sides of an obstacle). An improvement never holds up a
// replan: it is dropped when one is needed, and the worker yields to any queued request.
// Rerouting: while the keep-clear filter holds the robot back for a tracked mover (a person
// crossing its way), the navigator sends the same kind of request marked `reroute`, at most
// one per reroute_interval_s; the map/plan thread then lays the person's way where the robot
// would meet them and answers with a path round it (behind them) when the current path crosses
// it. The robot switches to it without stopping, as to an improvement; without an answer it
// keeps yielding, as before.
// The per-goal time limit and a safety stop held too long fail any active state.

#include <cstddef>
#include <cstdint>
#include <memory>

#include "core/common/pose2d.h"

namespace incline::core::navigator {

/// A goal: a pose to reach within the tolerances. Goals are visited in the order given.
struct Goal {
  Pose2D pose;
  double tolerance_xy_m = 0.15;
  double tolerance_yaw_rad = 0.3;
  /// Time allowed from the moment the goal becomes active; 0 = NavigatorOptions default.
  double time_limit_s = 0.0;
};

enum class MissionState : std::uint8_t {
  kIdle,        ///< nothing to do (start-up, after cancel)
  kLocalizing,  ///< a goal is waiting for the localization to converge
  kPlanning,    ///< first plan for the active goal requested, waiting for the answer
  kFollowing,   ///< the local planner follows the path
  kReplanning,  ///< a new path from the current pose (with the local obstacles) requested
  kRecovering,  ///< localization lost: rotation recovery
  kReached,     ///< every goal reached
  kFailed,      ///< the active goal failed; reason() says why; the rest were dropped
};

/// Why the state machine is where it is. In kFailed: the failure; in kReplanning: what asked for
/// the new path; in kRecovering: kLocalizationLost; in kIdle: kCancelled after a cancel.
enum class Reason : std::uint8_t {
  kNone,
  kNoPath,            ///< the planner answered unreachable (e.g. a level with no ramp)
  kInvalidGoal,       ///< the goal is outside the map, in an obstacle or in unknown space
  kInvalidStart,      ///< the planner kept answering invalid_start
  kPlannerTimeout,    ///< the planner kept timing out or never answered
  kTimeout,           ///< the goal's time limit ran out
  kLocalizationLost,  ///< localization lost (and not recovered, in kFailed)
  kFault,             ///< the safety supervisor held a stop for too long
  kBlocked,           ///< the local planner reports the band blocked (too long, in kFailed)
  kBandBroken,        ///< the band broke
  kPathOffMap,        ///< the path leaves the traversable map (a new map disagrees with it)
  kGoalMissed,        ///< the local planner stopped at the goal but the pose is out of tolerance
  kCancelled,         ///< cancel()
};

/// Statuses of the global planner (core/planning, issue 7; `incline plan --json`).
enum class PlanStatus : std::uint8_t { kOk, kInvalidStart, kInvalidGoal, kUnreachable, kTimeout };

/// What the navigator asks of the map/plan thread. Plain data, for an rt::SpscQueue.
struct PlanRequest {
  std::uint32_t id = 0;  ///< nonzero, increasing; the result must echo it
  Pose2D start;
  Pose2D goal;
  double goal_tolerance_xy_m = 0.0;
  /// Replans add the obstacles the local costmap sees now; first plans use the static map only,
  /// so an unreachable answer to a first plan means the goal is really unreachable.
  bool use_local_obstacles = false;
  std::int64_t stamp_ns = 0;
  /// An anytime follow-up to path `current_path_id` (the one being followed): answered with a
  /// new path (PlanResult::path_id != 0) only when one is clearly shorter and valid, else with
  /// kOk and path_id 0 (keep the current path). Carries the local obstacles too.
  bool improve = false;
  std::uint32_t current_path_id = 0;
  /// An improve request sent because a tracked mover is in the way (LocalReport::mover_id):
  /// the map/plan thread also lays the movers' ways (core/planning/mover_way.h) and answers
  /// with a path that keeps out of them when the current one crosses them, not only when it
  /// is shorter (PlanWorkerOptions::reroute).
  bool reroute = false;
};

/// The planner's answer. The path itself travels through the path mailbox; `path_id` names it.
struct PlanResult {
  std::uint32_t request_id = 0;
  PlanStatus status = PlanStatus::kOk;
  std::uint32_t path_id = 0;  ///< valid when status == kOk (0 for an improve: keep the path)
};

/// What the local planner (core/local_planner) reports each cycle.
enum class LocalStatus : std::uint8_t {
  kIdle,         ///< stopped, no path
  kFollowing,    ///< following the band
  kBlocked,      ///< the band cannot get past an obstacle
  kGoalReached,  ///< stopped at the goal within the tolerances it was given
  kBandBroken,   ///< the band broke (lost its connection to the path)
  kRotating,     ///< executing a rotation recovery
};

struct LocalReport {
  LocalStatus status = LocalStatus::kIdle;
  /// The path the report refers to; 0 = unknown (taken as the current path). A report about an
  /// older path (e.g. the cycle after a replan) is ignored.
  std::uint32_t path_id = 0;
  /// A tracked mover (a person walking) the keep-clear filter holds the robot back for this
  /// cycle, in conflict on the path ahead or by the line it walks (0: none).
  std::uint32_t mover_id = 0;
};

enum class LocalizationHealth : std::uint8_t { kOk, kLost };

/// Localization each cycle: the pose, the diagonal of its covariance, and the filter's own
/// verdict (AMCL flags a kidnap, for instance).
struct LocalizationInput {
  Pose2D pose;
  double var_x_m2 = 0.0;
  double var_y_m2 = 0.0;
  double var_yaw_rad2 = 0.0;
  LocalizationHealth health = LocalizationHealth::kOk;
  std::int64_t stamp_ns = 0;  ///< time of the estimate
  /// How far the filter's update this cycle moved the estimate away from where the odometry
  /// carried the previous one (0 without an update). Corrections that add up to a large
  /// displacement within a few seconds mean the pose was wrong (a kidnap the filter caught):
  /// the path was planned from the wrong place.
  double correction_xy_m = 0.0;
  double correction_yaw_rad = 0.0;
};

struct NavigatorInput {
  std::int64_t now_ns = 0;
  LocalizationInput localization;
  LocalReport local;
  /// At most one plan result per cycle (the wiring pops one from the result queue).
  bool has_plan_result = false;
  PlanResult plan_result;
  /// The current path crosses cells the latest traversable map marks untraversable or unknown.
  bool path_invalidated = false;
  /// The safety supervisor is holding the robot stopped (stale data, driver fault, ...).
  bool safety_stopped = false;
};

/// What the local planner should do this cycle.
enum class LocalCommand : std::uint8_t {
  kStop,    ///< come to rest and stay there
  kFollow,  ///< follow path `path_id` towards `goal`
  kRotate,  ///< rotate in place at `rotate_yaw_rate_radps` (localization recovery)
};

struct NavigatorOutput {
  LocalCommand command = LocalCommand::kStop;
  std::uint32_t path_id = 0;
  Goal goal;  ///< the active goal (its tolerances are the local planner's)
  double rotate_yaw_rate_radps = 0.0;
  /// Push plan_request on the plan queue. If the push fails (queue full) nothing else is needed:
  /// an unanswered request is re-sent after plan_result_timeout_s.
  bool has_plan_request = false;
  PlanRequest plan_request;
  /// A goal finished this cycle (reached, or failed: then the mission stops).
  bool goal_finished = false;
  bool goal_reached = false;
  std::uint32_t finished_goal_index = 0;
};

struct NavigatorOptions {
  std::size_t goal_queue_capacity = 16;  ///< goals waiting behind the active one
  double default_goal_time_limit_s = 120.0;

  // Localization: "localized" below these standard deviations, "lost" above the lost ones for
  // lost_after_s (hysteresis between the two), or when the filter says so, or when its estimate
  // is older than localization_stale_s.
  double localized_xy_std_m = 0.15;
  double localized_yaw_std_rad = 0.15;
  double lost_xy_std_m = 0.5;
  double lost_yaw_std_rad = 0.5;
  double lost_after_s = 0.5;
  double localization_stale_s = 0.5;
  double localize_timeout_s = 30.0;  ///< a new mission waits this long for localization
  // Relocalization: the filter's corrections summed with exponential forgetting (time
  // constant correction_window_s); above either limit the localization was lost (and found
  // again): recover, then replan from the new pose. Tracking corrections stay well below.
  double correction_window_s = 2.0;
  double relocalized_xy_m = 0.35;
  double relocalized_yaw_rad = 0.25;
  bool rotate_while_localizing = true;  ///< AMCL updates only on motion: turn to converge

  // Rotation recovery (the paper's recovery mode: rotate and sweep the laser around).
  double recovery_yaw_rate_radps = 0.5;
  double recovery_timeout_s = 15.0;  ///< longer than one full turn at the recovery rate
  int max_recoveries_per_goal = 3;

  // Planning.
  double plan_result_timeout_s = 1.0;  ///< no answer this long: re-send the request
  int max_plan_attempts = 3;           ///< first plan: invalid_start / timeout / no answer
  double retry_interval_s = 0.5;       ///< wait between failed attempts

  // Replanning.
  double blocked_replan_after_s = 0.0;  ///< blocked this long before asking for a replan
  double min_replan_interval_s = 0.5;   ///< at most one replan request per interval
  double blocked_timeout_s = 20.0;      ///< replans failing this long: failed (blocked)
  int max_replans_per_goal = 100;

  // Anytime improvement after a replan (see the top of this file). 0 attempts: off.
  int improve_max_attempts = 5;     ///< improve requests per replanned path
  double improve_interval_s = 1.0;  ///< from the replan's path to the first, and between

  // Rerouting round a person (see the top of this file): while a tracked mover holds the robot
  // back, ask for a path that keeps out of the mover's way, at most one request per
  // reroute_interval_s, without stopping. Off: the robot waits for the person to pass.
  bool reroute_for_movers = true;
  double reroute_interval_s = 1.0;

  double fault_timeout_s = 10.0;  ///< a safety stop held this long fails the goal
};

/// nullptr when the options are usable, else what is wrong. Not real-time safe (start-up).
const char* check_options(const NavigatorOptions& options) noexcept;

enum class AddGoalStatus : std::uint8_t { kAccepted, kQueueFull, kInvalid };

struct NavigatorStatus {
  MissionState state = MissionState::kIdle;
  Reason reason = Reason::kNone;
  std::int64_t state_since_ns = 0;
  bool has_goal = false;
  Goal goal;                      ///< the active goal when has_goal
  std::uint32_t goal_index = 0;   ///< index of the active (or last) goal since the start
  std::size_t goals_pending = 0;  ///< queued behind the active goal
  std::uint32_t goals_reached = 0;
  std::uint32_t path_id = 0;  ///< path being followed (0: none)
  std::uint32_t plan_requests = 0;
  std::uint32_t replans = 0;           ///< replan requests for the active goal
  std::uint32_t recoveries = 0;        ///< recoveries for the active goal
  std::uint32_t stale_results = 0;     ///< plan results ignored (no longer awaited)
  std::uint32_t improve_requests = 0;  ///< improve requests for the active goal
  std::uint32_t improvements = 0;      ///< ... answered with a shorter path, which was taken
  std::uint32_t reroute_requests = 0;  ///< reroute requests (round a mover) for the active goal
  std::uint32_t reroutes = 0;          ///< ... answered with a path, which was taken
};

class Navigator {
 public:
  /// Allocates the goal queue. Not real-time safe. Options must pass check_options().
  explicit Navigator(const NavigatorOptions& options);

  /// Appends a goal. A goal added while idle, reached or failed starts a new mission (the
  /// navigator enters localizing; the next step() moves on). Real-time safe.
  AddGoalStatus add_goal(const Goal& goal) noexcept;
  /// Drops the active and queued goals, stops, and goes idle with reason kCancelled.
  /// Real-time safe.
  void cancel(std::int64_t now_ns) noexcept;
  /// One control cycle. Real-time safe.
  NavigatorOutput step(const NavigatorInput& in) noexcept;

  [[nodiscard]] const NavigatorStatus& status() const noexcept { return status_; }
  [[nodiscard]] MissionState state() const noexcept { return status_.state; }
  [[nodiscard]] Reason reason() const noexcept { return status_.reason; }
  [[nodiscard]] const NavigatorOptions& options() const noexcept { return options_; }

 private:
  enum class Loc : std::uint8_t { kGood, kUnsure, kBad };

  void enter(MissionState s, Reason r, std::int64_t now_ns) noexcept;
  bool pop_goal(std::int64_t now_ns) noexcept;
  void fail(Reason r, std::int64_t now_ns, NavigatorOutput& out) noexcept;
  void finish_goal_reached(const NavigatorInput& in, NavigatorOutput& out) noexcept;
  void reset_goal_counters() noexcept;
  /// A new request id and the request from the current pose to the active goal (counted in
  /// status_.plan_requests).
  PlanRequest next_request(bool with_obstacles, const NavigatorInput& in) noexcept;
  void request_plan(bool with_obstacles, const NavigatorInput& in, NavigatorOutput& out) noexcept;
  Loc classify(const NavigatorInput& in) const noexcept;
  bool lost_debounced(const NavigatorInput& in) noexcept;
  bool relocalized(const NavigatorInput& in) noexcept;
  bool within_tolerance(const Pose2D& pose) const noexcept;
  void step_localizing(const NavigatorInput& in, NavigatorOutput& out) noexcept;
  void step_planning(const NavigatorInput& in, NavigatorOutput& out) noexcept;
  void step_following(const NavigatorInput& in, NavigatorOutput& out) noexcept;
  void step_replanning(const NavigatorInput& in, NavigatorOutput& out) noexcept;
  void step_recovering(const NavigatorInput& in, NavigatorOutput& out) noexcept;
  void enter_replanning(Reason r, const NavigatorInput& in, NavigatorOutput& out) noexcept;
  /// Arms (after a replan's path) or disarms (anything else) the improvement requests.
  void arm_improvement(bool on, std::int64_t now_ns) noexcept;
  void request_improvement(const NavigatorInput& in, NavigatorOutput& out,
                           bool reroute = false) noexcept;

  NavigatorOptions options_;
  std::unique_ptr<Goal[]> queue_;
  std::size_t head_ = 0;  // next goal to pop
  std::size_t size_ = 0;

  NavigatorStatus status_;
  std::int64_t goal_started_ns_ = 0;
  bool mission_start_pending_ = false;  // the first goal's clock starts at the next step()
  bool any_goal_ = false;
  std::uint32_t next_request_id_ = 1;
  std::uint32_t outstanding_id_ = 0;  // 0: no request awaited
  std::int64_t outstanding_since_ns_ = 0;
  std::int64_t last_request_ns_ = 0;
  bool any_request_ = false;
  std::int64_t retry_at_ns_ = 0;  // no request before this time
  int plan_attempts_ = 0;
  bool blocked_since_set_ = false;
  std::int64_t blocked_since_ns_ = 0;
  bool lost_since_set_ = false;
  std::int64_t lost_since_ns_ = 0;
  bool stop_since_set_ = false;
  std::int64_t stop_since_ns_ = 0;
  double correction_xy_m_ = 0.0;  // summed filter corrections (exponential forgetting)
  double correction_yaw_rad_ = 0.0;
  bool correction_set_ = false;
  std::int64_t correction_ns_ = 0;
  bool improve_armed_ = false;      // following a replanned path that may still improve
  int improve_attempts_ = 0;        // improve requests since the replan
  std::int64_t improve_at_ns_ = 0;  // next improve request not before this
  std::uint32_t improve_id_ = 0;    // 0: no improve request awaited
  std::int64_t improve_since_ns_ = 0;
  bool improve_is_reroute_ = false;  // the awaited improve request is a reroute
  std::int64_t reroute_at_ns_ = 0;   // next reroute request not before this
};

/// Names for logs, the control socket and reports ("following", "no_path"). Real-time safe.
const char* to_string(MissionState s) noexcept;
const char* to_string(Reason r) noexcept;
const char* to_string(PlanStatus s) noexcept;
const char* to_string(LocalCommand c) noexcept;

}  // namespace incline::core::navigator
