#pragma once
// Differential-drive velocity control along an elastic band (as eband_local_planner's
// trajectory controller, for a base that cannot move sideways): the robot steers for a carrot
// point `lookahead_m` along the band, turns in place when the band leaves at a large angle (at
// the start of a plan in particular; it rolls off on the turn's last part where its own bubble
// leaves room), slows down near obstacles, on slopes (the smaller of the two limits) and
// towards the end of the band, turns in place to the goal heading inside the goal tolerance,
// and stops — at the emergency deceleration — when told the band is broken. Speed and
// acceleration limits default to the Segway RMP100 (1.0 m/s, 1.0 rad/s). Real-time safe.

#include <cmath>
#include <optional>
#include <span>

#include "core/common/pose2d.h"
#include "core/local_planner/elastic_band.h"

namespace incline::core {

struct VelocityCommand {
  double linear_mps = 0.0;
  double angular_radps = 0.0;
  friend bool operator==(const VelocityCommand&, const VelocityCommand&) = default;
};

struct BandControllerOptions {
  double max_speed_mps = 1.0;        ///< RMP100
  double max_turn_rate_radps = 1.0;  ///< RMP100
  double max_accel_mps2 = 0.5;
  double max_decel_mps2 = 1.0;
  double max_turn_accel_radps2 = 1.5;
  double emergency_decel_mps2 = 2.0;  ///< stopping for a broken band
  double xy_goal_tolerance_m = 0.1;
  /// Towards the goal (a band that ends there) the braking aims this far short of it: the
  /// base's lag carries it on by about v · 0.1 s, which at the goal region's edge had left it
  /// up to 0.15 m past the goal (the navigator's tolerance). Below xy_goal_tolerance_m, so
  /// the robot still reaches the goal region rolling.
  double goal_stop_short_m = 0.0;
  double yaw_goal_tolerance_rad = 0.1;
  /// On the band's last stretch to the goal (the carrot is the goal point), the steering does
  /// not turn away from the goal heading while driving straight on passes the goal within this
  /// fraction of xy_goal_tolerance_m: chasing the point exactly there turned the robot away
  /// from the heading it must turn to at the goal, and then that turn had to reverse first
  /// (task3: 0.15 rad and 0.3 rad/s the wrong way at arrival). Turns towards the goal heading
  /// and larger misses are steered as before. 0: off (also without a goal heading).
  double goal_approach_miss_fraction = 0.5;
  /// The turn to the goal heading starts while the robot still rolls, as soon as a stop from
  /// here (braking at max_decel_mps2, after no lag or after up to this command lag of the
  /// base, and turning as fast as allowed meanwhile, which bends the roll sideways by about
  /// α·v⁴/(24·a³)) ends within xy_goal_tolerance_m of the goal: the base's yaw-rate ramp then
  /// overlaps the last braking instead of starting once stopped (task3: the turn had waited for the
  /// last 0.09 m). On the final stretch only (the carrot is the goal point). Negative: off (the
  /// turn starts inside xy_goal_tolerance_m only).
  double early_goal_turn_lag_s = 0.1;
  double rotate_in_place_above_rad = 0.8;  ///< heading error that starts a turn in place
  /// Forward speed falls with the heading error beyond this: cos(e) times a factor that falls
  /// linearly from 1 here to 0.5 at rotate_in_place_above_rad. Below it the error is steering
  /// noise (an AMCL correction of 1–3 cm moves the 0.6 m carrot by 0.02–0.05 rad), not the band
  /// turning, and slowing for it only loses time (task3 at 0.1 rad: 1.4 s, the ramp driven at
  /// 0.59 m/s for a 0.62 limit): at 1 m/s, 0.1 rad corrected by the steering within 0.5 s
  /// drifts about 2.5 cm sideways. 0 (the default): the factor falls from e = 0, as before; 0.1
  /// waits for task5's start (docs/benchmarks.md "Heading dead band"). Must stay below
  /// rotate_in_place_above_rad.
  double heading_slow_deadband_rad = 0.0;
  double rotate_in_place_until_rad = 0.15;  ///< ... and the error that ends it
  // Rolling off: a turn in place ends already at roll_off_heading_rad (between the two above)
  // when the robot's own bubble is at least roll_off_clearance_m — the robot then drives off
  // on a curve while the heading error closes (at the reduced speed of a large error), which
  // the bubble has room for. roll_off_heading_rad ≤ rotate_in_place_until_rad: off.
  double roll_off_heading_rad = 0.15;
  double roll_off_clearance_m = 0.15;
  double lookahead_m = 0.6;   ///< carrot distance along the band
  double heading_gain = 2.0;  ///< angular rate per radian of heading error
  // Slower near obstacles: full speed above slow_clearance_m of free space around the robot,
  // scaled down linearly to min_speed_near_obstacles_mps at stop_clearance_m.
  double slow_clearance_m = 0.6;
  double stop_clearance_m = 0.05;
  double min_speed_near_obstacles_mps = 0.15;
  // Slower on slopes: the speed limit falls linearly with |pitch| to slope_speed_factor at
  // max_slope_rad (10°, the climbable limit). The slope's limit and the obstacles' are
  // separate limits: the smaller applies (not their product, which slowed a robot on a narrow
  // ramp below either).
  double max_slope_rad = 0.17453292519943295;
  double slope_speed_factor = 0.5;
  // On a slope (|pitch| ≥ slope_edge_min_pitch_rad) the obstacles' limit reads the free radius
  // this much larger: a slope's side edges are already marked untraversable over a band this
  // wide inside the drop (maps/traverse slope_edge_band_m, the paper's "marked as occupied for
  // safety"); the band keeps its bubbles out of that band, the speed need not keep a second
  // margin from it. 0: off.
  double slope_edge_clearance_m = 0.0;
  double slope_edge_min_pitch_rad = 0.03490658503988659;  ///< 2°
  // On a slope (the same pitch) the obstacles' limit rises to what the free way along the
  // robot's arc admits (compute()'s free_way_m, see free_way.h): a speed from which the robot,
  // after this much command lag, stops within it at max_decel_mps2. The rule above reads the
  // free radius in every direction, so a 1.2 m ramp held a robot on its centre line to
  // 0.59 m/s for edges it drove along and never approached; obstacles ahead still shorten the
  // free way. It only raises the limit (the rule above stays the floor); the slope's own limit
  // still caps it. Negative: off.
  double slope_free_way_lag_s = -1.0;
};

enum class ControlState {
  kIdle,            ///< no band
  kTurningAtStart,  ///< turning in place towards the band before driving
  kFollowing,
  kTurningAtGoal,  ///< inside the goal tolerance, turning to the goal heading
  kGoalReached,    ///< stopped at the goal
  kStopping,       ///< the band is broken: decelerating to a stop
};

struct ControlOutput {
  VelocityCommand cmd;
  ControlState state = ControlState::kIdle;
  double heading_error_rad = 0.0;
  double speed_limit_mps = 0.0;  ///< the limit applied this cycle (obstacles, slope, goal)
};

class BandController {
 public:
  BandController() = default;
  explicit BandController(const BandControllerOptions& o) noexcept : o_(o) {}
  void set_options(const BandControllerOptions& o) noexcept { o_ = o; }
  [[nodiscard]] const BandControllerOptions& options() const noexcept { return o_; }

  /// Forgets the state: the next band starts with a turn-in-place check. Real-time safe.
  void reset() noexcept { state_ = ControlState::kIdle; }

  /// One control cycle. `band` from the robot onwards; `band_ends_at_goal` when its last
  /// bubble is the goal (else it is a temporary end: the robot slows to stop there);
  /// `goal_yaw_rad` the final heading if any; `current` the velocity now (the last command or
  /// the measured one); `pitch_rad` the base pitch; `dt_s` the cycle period; `free_way_m` the
  /// free way along the robot's arc (free_way.h; 0: not known, the slope's free-way rule
  /// is off). Real-time safe.
  ControlOutput compute(const Pose2D& robot, std::span<const Bubble> band, bool band_ok,
                        bool band_ends_at_goal, std::optional<double> goal_yaw_rad,
                        const VelocityCommand& current, double pitch_rad, double dt_s,
                        double free_way_m = 0.0) noexcept;

  [[nodiscard]] ControlState state() const noexcept { return state_; }

  /// Point `distance_m` along the band polyline from its first bubble (its end if shorter).
  /// Real-time safe.
  [[nodiscard]] static Point2D point_along(std::span<const Bubble> band,
                                           double distance_m) noexcept;

  /// The speed limit of the obstacles and the slope for a robot whose own bubble has
  /// `free_radius_m` at `pitch_rad`, with `free_way_m` of free way along its arc (0: not
  /// known): the smaller of the two rules (see the options). Real-time safe.
  [[nodiscard]] double clearance_slope_limit(double free_radius_m, double pitch_rad,
                                             double free_way_m = 0.0) const noexcept;
  /// True when `pitch_rad` counts as a slope for the slope-edge credit and the free-way rule.
  /// Real-time safe.
  [[nodiscard]] bool on_slope(double pitch_rad) const noexcept {
    return std::fabs(pitch_rad) >= o_.slope_edge_min_pitch_rad;
  }

 private:
  VelocityCommand limit(const VelocityCommand& want, const VelocityCommand& current, double dt_s,
                        double decel_mps2) const noexcept;
  double turn_in_place(double error_rad) const noexcept;
  bool early_goal_turn(const Pose2D& robot, std::span<const Bubble> band,
                       std::optional<double> goal_yaw, double v_mps) const noexcept;

  BandControllerOptions o_;
  ControlState state_ = ControlState::kIdle;
};

}  // namespace incline::core
