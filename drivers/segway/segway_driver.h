#pragma once
// SegwayDriver: the RMP100 base (tractor mode) on a CanBus, driven from the 100 Hz control
// thread. Every cycle, in this order:
//
//   driver.poll(now_ns);                   // drain status frames, odometry, health, faults
//   ... localisation, planning, safety use driver.state() ...
//   driver.send_command(now_ns, v, w);     // exactly one 0x413 per cycle (the keep-alive)
//
// Both calls are real-time safe: no allocation, lock, exception, log or blocking call (the CAN
// backend is non-blocking; re-opening the bus after a fault is rate-limited by a back-off).
// Everything the control loop needs to know comes back through state() and counters().
//
// What the control loop sees (state().fault), and what the driver does:
//   kNone            driving allowed; commands are ramped and sent.
//   kNoStatusYet     start-up, no status frame yet (at most status_timeout_ns): zero sent.
//   kSilent          no status for > status_timeout_ns (100 ms): zero sent every cycle,
//                    bus re-opened with exponential back-off until status returns.
//   kBusOff          the CAN controller is bus-off / interface down or closed: zero sent (if the
//                    bus takes it), re-open with back-off.
//   kRecovering      status flows again; held for recovery_hold_ns before driving resumes, and
//                    the configuration (tractor mode, ...) is sent again.
//   kEStop           CU status: e-stop switch open. Zero sent; clears when the switch closes.
//   kSafetyShutdown  CU status: safety shutdown / integrity fault / pitch, roll, position or
//                    temperature limit. Zero sent.
//   kBatteryEmpty    CU status: empty battery. Zero sent.
//   kMotorFault      CU status: motor feedback fault. Zero sent.
//   kMotorsDisabled  CU status says motors not enabled (or, with require_cu_status, no 0x680 has
//                    been seen yet). Zero sent.
// On every fault the ramp state is reset to zero, so driving resumes from standstill.
// Low battery, wheel slip and speed limiting are warnings (flags in state()), not faults.
// Odometry keeps integrating through faults (wheels pushed by hand still count).

#include <cstdint>
#include <optional>
#include <string_view>

#include "core/common/pose2d.h"
#include "drivers/can/can_bus.h"
#include "drivers/can/socketcan.h"
#include "drivers/segway/rmp_codec.h"

namespace incline::drivers::segway {

struct SegwayOptions {
  RmpScale scale;                   ///< unit conversions, incl. the calibrated turn scale
  double track_width_m = 0.54;      ///< wheel separation for odometry yaw (calibrate)
  double max_speed_mps = 1.0;       ///< |v| limit of the command (base max is 2.93)
  double max_yaw_rate_radps = 1.5;  ///< |w| limit of the command
  double max_accel_mps2 = 0.8;      ///< speeding up
  double max_decel_mps2 = 1.5;      ///< slowing down / reversing
  double max_yaw_accel_radps2 = 3.0;
  std::int64_t max_ramp_dt_ns = 50'000'000;      ///< a late cycle ramps at most this much
  std::int64_t status_timeout_ns = 100'000'000;  ///< silent base after this
  std::int64_t recovery_hold_ns = 200'000'000;   ///< status must flow this long to recover
  std::int64_t reopen_backoff_min_ns = 100'000'000;
  std::int64_t reopen_backoff_max_ns = 3'200'000'000;
  double max_odometry_speed_mps = 5.0;  ///< faster 0x403 jumps are discontinuities, not motion
  int max_frames_per_poll = 64;         ///< bounds the work of one poll()
  /// Allow motion only after a 0x680 CU status says the motors are enabled. Turn off only for a
  /// firmware that never sends 0x680 on the user bus.
  bool require_cu_status = true;
  /// Configuration sent at start and after every recovery (one per cycle, in the 0x413
  /// configuration slot). Unset entries are left at the base's own settings.
  std::optional<OperationalMode> operational_mode = OperationalMode::kTractor;
  std::optional<std::uint16_t> balance_lockout = 1;  ///< 1: never balance
  std::optional<std::uint16_t> velocity_scale;       ///< 0..16
  std::optional<std::uint16_t> acceleration_scale;   ///< 0..16
  std::optional<std::uint16_t> turn_scale;           ///< 0..16
  std::optional<GainSchedule> gain_schedule;
  std::optional<std::uint16_t> current_limit;  ///< 0..256
  bool reset_integrators_on_start = true;
};

enum class SegwayFault : std::uint8_t {
  kNone,
  kNoStatusYet,
  kSilent,
  kBusOff,
  kRecovering,
  kEStop,
  kSafetyShutdown,
  kBatteryEmpty,
  kMotorFault,
  kMotorsDisabled,
};

[[nodiscard]] std::string_view to_string(SegwayFault f) noexcept;

/// Everything known about the base, in SI units (REP-103: x forward, yaw CCW).
struct SegwayState {
  SegwayFault fault = SegwayFault::kNoStatusYet;
  std::int64_t fault_since_ns = 0;
  CuHealth health;  ///< from the last 0x680
  bool cu_status_seen = false;
  bool low_battery = false;    ///< warning
  bool wheel_slip = false;     ///< warning: odometry less trustworthy
  bool speed_limited = false;  ///< warning: the base limits speed

  core::Pose2D odom;               ///< integrated from the 0x403 wheel distances
  std::int64_t odom_stamp_ns = 0;  ///< poll time of the last 0x403 used
  bool odom_valid = false;         ///< a baseline 0x403 has been received
  double left_distance_m = 0.0;    ///< unwrapped wheel travel since start
  double right_distance_m = 0.0;

  double v_mps = 0.0;                ///< measured (0x402 wheel velocities)
  double w_radps = 0.0;              ///< from the wheel velocity difference
  double gyro_yaw_rate_radps = 0.0;  ///< the base's own 0x402 yaw rate (CCW-positive)
  double pitch_rad = 0.0;            ///< 0x401
  double pitch_rate_radps = 0.0;
  double roll_rad = 0.0;
  double roll_rate_radps = 0.0;
  double integrated_yaw_rad = 0.0;  ///< 0x404, as reported
  double fore_aft_m = 0.0;          ///< 0x404
  double left_torque_nm = 0.0;      ///< 0x405
  double right_torque_nm = 0.0;
  std::uint16_t operational_mode = 0;  ///< 0x406
  std::uint16_t gain_schedule = 0;
  double ui_battery_v = 0.0;
  double base_battery_v = 0.0;
  CommandEcho echo;            ///< 0x407 (counts)
  std::uint16_t build_id = 0;  ///< 0x400
  std::uint16_t servo_frames = 0;

  double commanded_v_mps = 0.0;  ///< the ramped command last sent
  double commanded_w_radps = 0.0;
  MotionCommand last_command;  ///< exactly what went on the bus last
  std::int64_t last_status_ns = 0;
};

struct SegwayCounters {
  std::uint64_t status_frames = 0;     ///< valid RMP status frames decoded
  std::uint64_t foreign_frames = 0;    ///< other ids (not ours), ignored
  std::uint64_t decode_errors = 0;     ///< RMP ids with a bad length/kind
  std::uint64_t commands_sent = 0;     ///< 0x413 accepted by the bus
  std::uint64_t commands_failed = 0;   ///< 0x413 refused (tx full, bus-off, closed)
  std::uint64_t config_sent = 0;       ///< configuration commands carried
  std::uint64_t nonfinite_inputs = 0;  ///< NaN/inf v or w given to send_command (treated as 0)
  std::uint64_t clamped_inputs = 0;    ///< v or w beyond the limits given to send_command
  std::uint64_t odometry_discontinuities = 0;
  std::uint64_t faults_entered = 0;
  std::uint64_t reopen_attempts = 0;
  std::uint64_t reopen_failures = 0;
  std::uint64_t bus_io_errors = 0;
};

class SegwayDriver {
 public:
  /// Keeps a reference to `bus` (owned by the caller, used from the same thread).
  /// Not real-time safe only in the sense that it runs once at start-up; it does not allocate.
  SegwayDriver(can::CanBus& bus, const SegwayOptions& options);

  /// Drains received frames (at most max_frames_per_poll), updates odometry and health, runs
  /// the fault logic and, when faulted, the re-open back-off. Real-time safe.
  void poll(std::int64_t now_ns) noexcept;

  /// Sends one 0x413: the ramped, clamped command (zero when faulted), carrying the next
  /// pending configuration command. NaN/inf inputs count as 0. Real-time safe.
  void send_command(std::int64_t now_ns, double v_mps, double w_radps) noexcept;

  /// Sends 0x412 (power the base down). Real-time safe.
  can::CanResult shutdown(std::int64_t now_ns) noexcept;

  /// Re-queues the configuration (e.g. after the operator power-cycled the base).
  void reconfigure() noexcept;

  [[nodiscard]] const SegwayState& state() const noexcept { return state_; }
  [[nodiscard]] const SegwayCounters& counters() const noexcept { return counters_; }
  [[nodiscard]] const SegwayOptions& options() const noexcept { return options_; }
  /// True when commands other than zero can go out.
  [[nodiscard]] bool can_drive() const noexcept { return state_.fault == SegwayFault::kNone; }

 private:
  void on_frame(const can::Frame& f, std::int64_t now_ns) noexcept;
  void on_distances(const WheelDistances& d, std::int64_t now_ns) noexcept;
  void evaluate(std::int64_t now_ns) noexcept;
  void set_fault(SegwayFault f, std::int64_t now_ns) noexcept;
  void queue_configuration() noexcept;

  can::CanBus& bus_;
  SegwayOptions options_;
  SegwayState state_;
  SegwayCounters counters_;

  std::int64_t start_ns_ = 0;
  std::int64_t status_run_since_ns_ = 0;  // first status after the last gap
  std::int64_t backoff_ns_ = 0;
  std::int64_t next_reopen_ns_ = 0;
  std::int64_t prev_distances_ns_ = 0;
  std::int64_t last_command_ns_ = 0;
  WheelDistances prev_distances_{};
  bool started_ = false;
  bool have_status_ = false;
  bool link_fault_ = false;  // kSilent/kBusOff since the last recovery
  bool have_prev_distances_ = false;
  bool have_last_command_ = false;

  static constexpr int kMaxConfig = 12;
  MotionCommand config_queue_[kMaxConfig]{};
  int config_head_ = 0;
  int config_count_ = 0;
};

/// SocketCAN options for the RMP: receive filters for 0x400..0x407 and 0x680 only (the kernel
/// drops everything else before it reaches the control thread), default error classes.
/// Not real-time safe.
[[nodiscard]] can::SocketCanOptions rmp_socketcan_options();

/// Fits the turn command scale (0x413 turn counts per rad/s) from steady turning samples:
/// the 0x407 echoed turn command against the 0x402 yaw rate. Least squares through the origin.
/// Real-time safe (fixed-size sums).
class TurnScaleCalibrator {
 public:
  /// Samples with |turn| below `min_turn_counts` or |yaw rate| below `min_rate_radps` are
  /// ignored (noise dominates there).
  explicit TurnScaleCalibrator(double min_turn_counts = 50.0, double min_rate_radps = 0.05)
      : min_counts_(min_turn_counts), min_rate_(min_rate_radps) {}
  /// Adds one sample: the turn command the base executed and the yaw rate it measured
  /// (CCW-positive rad/s, i.e. SegwayState::gyro_yaw_rate_radps).
  void add(double turn_counts, double yaw_rate_radps) noexcept;
  [[nodiscard]] int samples() const noexcept { return n_; }
  /// counts per rad/s, or nothing before 10 samples. A negative value means the turn sign
  /// (RmpScale::turn_sign) is wrong.
  [[nodiscard]] std::optional<double> estimate() const noexcept;
  /// RMS residual of the fit in counts.
  [[nodiscard]] double rms_residual_counts() const noexcept;

 private:
  double min_counts_;
  double min_rate_;
  int n_ = 0;
  double sum_cw_ = 0.0;
  double sum_ww_ = 0.0;
  double sum_cc_ = 0.0;
};

}  // namespace incline::drivers::segway
