#pragma once
// The recovery the paper's robot uses when localization fails: turn in place so the laser
// sweeps the whole surroundings and AMCL can find itself again. Bounded: it ends after
// `max_rotation_rad` of turning or `timeout_s`, whichever comes first, and says how it ended.
// A circular footprint turns in place without sweeping new ground, so the turn needs no
// collision check beyond the one the caller already made for the robot's current position.
// Real-time safe.

#include "core/local_planner/band_controller.h"

namespace incline::core {

struct RotationRecoveryOptions {
  double turn_rate_radps = 0.5;  ///< slow enough for the laser and AMCL to keep up
  double turn_accel_radps2 = 1.0;
  double linear_decel_mps2 = 1.0;  ///< a robot still rolling when recovery starts stops
  double max_rotation_rad = 6.283185307179586;  ///< one full turn
  double timeout_s = 30.0;
  int localized_updates_needed = 1;  ///< consecutive "localized" reports that end it early
};

enum class RecoveryStatus {
  kIdle,  ///< not started
  kRotating,
  kSucceeded,  ///< localization came back before the bound
  kExhausted,  ///< turned max_rotation_rad without localization coming back
  kTimedOut,   ///< timeout_s passed first (the base did not turn as commanded?)
};

struct RecoveryOutput {
  VelocityCommand cmd;
  RecoveryStatus status = RecoveryStatus::kIdle;
  double rotated_rad = 0.0;  ///< |turned| so far, from the odometry yaw
  double elapsed_s = 0.0;
};

class RotationRecovery {
 public:
  RotationRecovery() = default;
  explicit RotationRecovery(const RotationRecoveryOptions& o) noexcept : o_(o) {}

  /// Starts turning (counterclockwise, or clockwise when `clockwise`). `odom_yaw_rad` is the
  /// current odometry heading (odometry keeps counting when localization is lost). Real-time
  /// safe.
  void start(double odom_yaw_rad, bool clockwise = false) noexcept;
  /// One control cycle. `localized` is the localization verdict this cycle; `current` the
  /// velocity now. After a terminal status the command decelerates to zero. Real-time safe.
  RecoveryOutput step(double odom_yaw_rad, bool localized, const VelocityCommand& current,
                      double dt_s) noexcept;
  [[nodiscard]] RecoveryStatus status() const noexcept { return status_; }
  [[nodiscard]] const RotationRecoveryOptions& options() const noexcept { return o_; }

 private:
  RotationRecoveryOptions o_;
  RecoveryStatus status_ = RecoveryStatus::kIdle;
  double last_yaw_ = 0.0;
  double rotated_ = 0.0;
  double elapsed_ = 0.0;
  double sign_ = 1.0;
  int localized_count_ = 0;
};

}  // namespace incline::core
