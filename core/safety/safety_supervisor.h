#pragma once
// The safety supervisor: the last stage of every control cycle, between the local planner's
// velocity command and the CAN command to the base.
//
// - Limits: speed (forward, reverse, yaw rate) and acceleration (speeding up, braking, yaw)
//   clamp the command. With preserve_curvature the clamps scale v and w together, so the robot
//   stays on the arc the planner chose instead of swinging wide — except braking: |v| falls
//   at the braking limit whatever the turn rate's ramp allows. A command the other way
//   (backing away while driving forwards) brakes to zero at the braking limit, as a stop
//   does, and speeds up the other way from there.
// - Stops: zero is commanded at once (the same cycle that sees the cause) on stale odometry,
//   laser or localization, on a streak of deadline misses, on any driver fault flag, on an
//   operator stop, and on a non-finite command. The base's own deceleration ramp brings it to
//   rest; the supervisor does not ramp a stop down.
// - Each cause that appears is logged (fixed-capacity ring, oldest overwritten) with the time
//   the cause appeared, the cycle it was seen and the cycle zero was commanded, so the stop
//   latency is measurable; the design goal is zero within 2 control cycles of the cause.
// - Recovery: when every cause has been clear for the hold-off time, motion is allowed again,
//   ramping up from zero under the acceleration limits. The hold-off is for recovering from a
//   fault: an input that has never been fresh (not arrived yet) is stale, and stops the robot,
//   but its arrival is no recovery — with nothing else active, motion is allowed in the cycle
//   it arrives. An input that was fresh once and went stale is a fault (a dead sensor, a
//   stalled thread) and gets the hold-off; so does every other cause, at start-up too.
// - Start-up: the supervisor starts stopped and allows motion once every input is fresh and the
//   drivers are up, after the hold-off (startup_holdoff; without it, after the hold-off only if
//   a fault was seen); what is missing before that first release is start-up, not a stop event.
//
// Pure and real-time safe: memory (the event log) is sized at construction; step() and the
// accessors never allocate, lock, block or throw.

#include <cstddef>
#include <cstdint>
#include <memory>

namespace incline::core::safety {

struct VelocityCommand {
  double v_mps = 0.0;    ///< forward speed, base_link x
  double w_radps = 0.0;  ///< yaw rate, counter-clockwise
  friend bool operator==(const VelocityCommand&, const VelocityCommand&) = default;
};

/// Why the robot is stopped. Bits of a CauseSet.
enum class StopCause : std::uint16_t {
  kStaleOdometry = 1u << 0,
  kStaleLaser = 1u << 1,
  kStaleLocalization = 1u << 2,
  kDeadlineMisses = 1u << 3,  ///< a streak of control cycles that missed their deadline
  kDriverFault = 1u << 4,     ///< any driver fault flag (bus-off, silent base, e-stop, ...)
  kOperatorStop = 1u << 5,    ///< `stop` on the control socket, SIGTERM
  kInvalidCommand = 1u << 6,  ///< the requested command was not finite
};
inline constexpr int kCauseCount = 7;
using CauseSet = std::uint16_t;

[[nodiscard]] constexpr CauseSet bit(StopCause c) noexcept {
  return static_cast<CauseSet>(c);
}
[[nodiscard]] constexpr bool has(CauseSet s, StopCause c) noexcept {
  return (s & bit(c)) != 0;
}

struct SafetyOptions {
  std::int64_t period_us = 10000;  ///< control period: the acceleration step and latency unit

  double max_speed_mps = 1.0;
  double max_reverse_speed_mps = 0.3;
  double max_yaw_rate_radps = 1.0;
  double max_accel_mps2 = 0.5;  ///< |v| increasing
  double max_decel_mps2 = 1.0;  ///< |v| decreasing (braking)
  double max_yaw_accel_radps2 = 1.5;
  bool preserve_curvature = true;

  /// Data older than this is stale (age > max age). 0 disables the check.
  std::int64_t odometry_max_age_us = 50000;
  std::int64_t laser_max_age_us = 100000;
  std::int64_t localization_max_age_us = 250000;
  /// This many consecutive missed deadlines stop the robot.
  int deadline_miss_streak = 3;
  /// Every cause must stay clear this long before motion is allowed again — except inputs
  /// that have never been fresh (see the recovery rule above): their arrival is not waited on.
  std::int64_t recovery_holdoff_us = 500000;
  /// The first release waits the hold-off too (a start is a recovery), whatever was missing.
  /// false: the rule above applies from the start, and the robot starts in the cycle its last
  /// input arrives. Default true: task5's person materialising at (2, 5) at t = 6 s touched the
  /// robot that started 0.5 s sooner in 2 of 100 seeds (docs/benchmarks.md).
  bool startup_holdoff = true;

  std::size_t event_log_capacity = 64;
  /// The latency goal, in control cycles: stops slower than this are counted.
  int stop_latency_budget_cycles = 2;
};

/// nullptr when the options are usable, else what is wrong. Not real-time safe (start-up).
const char* check_options(const SafetyOptions& options) noexcept;

struct SafetyInput {
  std::int64_t now_ns = 0;  ///< start of this control cycle
  VelocityCommand requested;
  /// Stamps of the newest odometry, laser scan and localization estimate; 0 = none yet (stale
  /// from the first cycle on). A stamp more than one period in the future is a clock fault and
  /// counts as stale.
  std::int64_t odometry_stamp_ns = 0;
  std::int64_t laser_stamp_ns = 0;
  std::int64_t localization_stamp_ns = 0;
  /// False in a mapping tour (no localization running): the localization age is not checked.
  bool localization_required = true;
  /// The previous cycle ended after its deadline.
  bool deadline_missed = false;
  /// Fault flags from the drivers (their own bit layout); any nonzero bit stops the robot.
  std::uint32_t driver_fault_flags = 0;
  /// When the driver raised its fault (0 or later than now: taken as now).
  std::int64_t driver_fault_since_ns = 0;
  /// The driver fault flags are only the drivers coming up (no status from the base yet, or
  /// the driver's own hold on its first status): a stop, but no fault recovered from, so its
  /// clearing needs no hold-off (as an input not arrived yet). The caller sets it only before
  /// the drivers have first been ready.
  bool drivers_starting = false;
  bool operator_stop = false;
  /// The local planner brakes for an obstacle inside the normal stopping distance (a person
  /// appearing close, a band broken by it): braking is not ramped at max_decel_mps2 — the
  /// command may fall at once, and the base brakes at its own limit, as in a stop. Speeding up
  /// and turning harder stay limited.
  bool emergency_brake = false;
};

enum class SafetyState : std::uint8_t {
  kRunning,  ///< commands pass, clamped by the limits
  kStopped,  ///< a cause is active: zero is commanded
  kHoldOff,  ///< causes cleared, waiting for the hold-off: zero is commanded
};

struct SafetyOutput {
  VelocityCommand command;  ///< what goes to the base this cycle
  SafetyState state = SafetyState::kStopped;
  CauseSet causes = 0;  ///< causes active this cycle
  bool speed_limited = false;
  bool accel_limited = false;
  bool emergency_braked = false;  ///< braking passed unramped (emergency_brake)
};

/// One stop cause, from its appearance to the release of the stop.
struct StopEvent {
  std::uint64_t seq = 0;  ///< 0, 1, 2, ... over the supervisor's life
  StopCause cause = StopCause::kOperatorStop;
  std::int64_t cause_ns = 0;           ///< when the cause appeared (data went stale, fault raised)
  std::int64_t detected_ns = 0;        ///< the first cycle that saw it
  std::int64_t zero_commanded_ns = 0;  ///< the first cycle that commanded zero for it
  std::int64_t cleared_ns = 0;         ///< the cause went away (0: still active)
  std::int64_t released_ns = 0;        ///< motion allowed again (0: not yet)
  std::uint32_t driver_fault_flags = 0;  ///< for kDriverFault: every flag seen during it
  [[nodiscard]] std::int64_t latency_ns() const noexcept { return zero_commanded_ns - cause_ns; }
};

struct SafetyStats {
  std::uint64_t cycles = 0;
  std::uint64_t stops = 0;   ///< episodes: running → stopped
  std::uint64_t events = 0;  ///< causes that appeared (one episode may have several)
  std::uint64_t events_overwritten = 0;
  std::uint64_t speed_limited_cycles = 0;
  std::uint64_t accel_limited_cycles = 0;
  std::uint64_t emergency_brake_cycles = 0;  ///< cycles braking unramped (emergency_brake)
  std::int64_t max_latency_ns = 0;
  std::uint64_t over_budget = 0;  ///< events whose latency exceeded the budget
};

class SafetySupervisor {
 public:
  /// Allocates the event log. Not real-time safe. Options must pass check_options().
  explicit SafetySupervisor(const SafetyOptions& options);

  /// One control cycle. Real-time safe.
  SafetyOutput step(const SafetyInput& in) noexcept;

  /// Events in the log, oldest first (at most event_log_capacity). Real-time safe.
  [[nodiscard]] std::size_t event_count() const noexcept { return count_; }
  [[nodiscard]] const StopEvent& event(std::size_t i) const noexcept;
  [[nodiscard]] const SafetyStats& stats() const noexcept { return stats_; }
  [[nodiscard]] SafetyState state() const noexcept { return state_; }
  [[nodiscard]] CauseSet active_causes() const noexcept { return active_; }
  [[nodiscard]] const SafetyOptions& options() const noexcept { return options_; }

 private:
  CauseSet evaluate(const SafetyInput& in, std::int64_t (&cause_ns)[kCauseCount]) noexcept;
  VelocityCommand limit(const VelocityCommand& req, bool emergency_brake,
                        SafetyOutput& out) const noexcept;
  StopEvent* find(std::uint64_t seq) noexcept;
  void record(StopCause c, std::int64_t cause_ns, const SafetyInput& in) noexcept;

  SafetyOptions options_;
  std::unique_ptr<StopEvent[]> log_;
  std::size_t head_ = 0;  // oldest
  std::size_t count_ = 0;
  std::uint64_t next_seq_ = 0;
  std::uint64_t active_seq_[kCauseCount] = {};  // event of each active cause
  std::uint64_t episode_first_seq_ = 0;

  SafetyState state_ = SafetyState::kStopped;
  bool armed_ = false;  // false until the first release: start-up is not a stop event
  CauseSet active_ = 0;
  CauseSet recorded_ = 0;        // active causes that have an event in the log
  CauseSet fresh_once_ = 0;      // stale-input causes whose input has been fresh at least once
  bool holdoff_needed_ = false;  // this episode had a cause other than an input not yet arrived
  bool started_ = false;
  std::int64_t first_cycle_ns_ = 0;
  std::int64_t clear_since_ns_ = 0;
  int miss_streak_ = 0;
  VelocityCommand last_;  // what was commanded last cycle
  SafetyStats stats_;
};

/// "stale_laser", "driver_fault", ... Real-time safe.
const char* to_string(StopCause c) noexcept;
const char* to_string(SafetyState s) noexcept;

}  // namespace incline::core::safety
