#include "core/local_planner/local_planner.h"

#include <algorithm>
#include <cmath>

namespace incline::core {

Expected<void> LocalPlanner::init(const LocalPlannerOptions& o) {
  if (auto r = band_.init(o.band); !r) return r;
  const auto& c = o.control;
  if (!(c.max_speed_mps > 0.0) || !(c.max_turn_rate_radps > 0.0) || !(c.max_accel_mps2 > 0.0) ||
      !(c.max_decel_mps2 > 0.0) || !(c.max_turn_accel_radps2 > 0.0) ||
      !(c.emergency_decel_mps2 > 0.0)) {
    return Error{"band controller: speed and acceleration limits must be > 0"};
  }
  if (!(c.xy_goal_tolerance_m > 0.0) || !(c.yaw_goal_tolerance_rad > 0.0)) {
    return Error{"band controller: goal tolerances must be > 0"};
  }
  if (!(std::isfinite(o.band_mover_sweep_s) && o.band_mover_sweep_s >= 0.0)) {
    return Error{"local planner: band_mover_sweep_s must be finite and >= 0"};
  }
  if (!(c.goal_approach_miss_fraction >= 0.0 && c.goal_approach_miss_fraction <= 1.0)) {
    return Error{"band controller: goal_approach_miss_fraction must be in [0, 1]"};
  }
  if (!std::isfinite(c.early_goal_turn_lag_s) || c.early_goal_turn_lag_s > 1.0) {
    return Error{"band controller: early_goal_turn_lag_s must be finite and <= 1 s"};
  }
  if (!(c.rotate_in_place_until_rad < c.rotate_in_place_above_rad)) {
    return Error{"band controller: rotate_in_place_until_rad must be < rotate_in_place_above_rad"};
  }
  if (!(c.heading_slow_deadband_rad >= 0.0 &&
        c.heading_slow_deadband_rad < c.rotate_in_place_above_rad)) {
    return Error{
        "band controller: heading_slow_deadband_rad must be in [0, rotate_in_place_above_rad)"};
  }
  if (!(c.lookahead_m > 0.0) || !(c.slow_clearance_m > c.stop_clearance_m) ||
      !(c.max_slope_rad > 0.0) || !(c.slope_speed_factor > 0.0 && c.slope_speed_factor <= 1.0)) {
    return Error{"band controller: lookahead, clearances or slope options out of range"};
  }
  KeepClearOptions k = o.keep_clear;
  k.robot_radius_m = o.band.robot_radius_m;
  k.accel_mps2 = c.max_accel_mps2;
  k.decel_mps2 = c.emergency_decel_mps2;
  k.brake_decel_mps2 = c.max_decel_mps2;
  // Out of the obstacle far enough for the band's first bubble.
  k.escape_gap_m = std::max(k.escape_gap_m, o.band.min_bubble_radius_m + 0.01);
  if (!std::isfinite(c.slope_free_way_lag_s) || c.slope_free_way_lag_s > 1.0) {
    return Error{"band controller: slope_free_way_lag_s must be finite and <= 1 s"};
  }
  // The free way is read as far as a stop from the top speed needs, one sample more.
  free_way_ = FreeWayOptions{};
  free_way_.robot_radius_m = o.band.robot_radius_m;
  free_way_.stop_clearance_m = c.stop_clearance_m;
  free_way_.max_m = std::max(0.0, c.slope_free_way_lag_s) * c.max_speed_mps +
                    c.max_speed_mps * c.max_speed_mps / (2.0 * c.max_decel_mps2) + free_way_.step_m;
  if (auto r = keep_clear_.init(k); !r) return r;
  if (auto r = tracker_.init(o.tracker); !r) return r;
  mover_count_ = 0;
  o_ = o;
  o_.keep_clear = k;
  control_.set_options(c);
  clear();
  return {};
}

void LocalPlanner::clear() noexcept {
  band_.clear();
  control_.reset();
  goal_yaw_.reset();
  has_plan_ = false;
  plan_invalid_ = false;
}

BandStatus LocalPlanner::set_plan(std::span<const Point2D> path, std::optional<double> goal_yaw,
                                  const Pose2D& robot, const ClearanceMap& clearance) noexcept {
  control_.reset();
  goal_yaw_ = goal_yaw;
  const BandStatus s = band_.set_path(path, robot, clearance);
  plan_invalid_ =
      s == BandStatus::kNoPath || s == BandStatus::kPathTooLong || s == BandStatus::kInvalidInput;
  has_plan_ = !plan_invalid_;
  return s;
}

bool LocalPlanner::in_goal_region(const Pose2D& robot) const noexcept {
  const ControlState s = control_.state();
  if (s == ControlState::kTurningAtGoal || s == ControlState::kGoalReached) return true;
  const auto path = band_.path();
  if (path.empty()) return false;
  // As the controller enters its goal branch; also right after a new path near the goal.
  return std::hypot(robot.x_m - path.back().x_m, robot.y_m - path.back().y_m) <=
         o_.control.xy_goal_tolerance_m;
}

LocalPlannerOutput LocalPlanner::step(const Pose2D& robot, const VelocityCommand& current,
                                      const ClearanceMap& clearance, double pitch_rad,
                                      double dt_s) noexcept {
  LocalPlannerOutput out;
  if (!has_plan_) {
    const auto c =
        control_.compute(robot, {}, false, false, std::nullopt, current, pitch_rad, dt_s);
    out.cmd = c.cmd;
    out.status = plan_invalid_ ? LocalPlannerStatus::kInvalidPlan : LocalPlannerStatus::kIdle;
    return out;
  }
  // In the goal region the controller only brakes and turns in place: no band is driven, the
  // robot's own bubble needs only the distance it still rolls (at the controller's braking)
  // — while that is within the driving margin; rolling farther, the band is updated.
  const double roll_m = current.linear_mps * current.linear_mps / (2.0 * o_.control.max_decel_mps2);
  const bool hold = in_goal_region(robot) &&
                    roll_m <= o_.band.min_bubble_radius_m - o_.band.min_turn_in_place_radius_m;
  const RobotArrival arrival{{robot.x_m, robot.y_m},
                             current.linear_mps,
                             o_.control.max_speed_mps,
                             o_.control.max_accel_mps2,
                             o_.keep_clear.mover_time_margin_s};
  const SweptMoverClearance swept(
      clearance, std::span<const TrackedObstacle>(movers_.data(), mover_count_),
      o_.band_mover_sweep_s, o_.band_mover_sweep_arrival ? &arrival : nullptr);
  // Off, the movers are only where the costmap marks them (no disc of their own added).
  const bool sweep = o_.band_mover_sweep_s > 0.0 && mover_count_ > 0;
  const ClearanceMap& band_clearance = sweep ? static_cast<const ClearanceMap&>(swept) : clearance;
  const BandStatus bs =
      hold ? band_.hold(robot, clearance, roll_m) : band_.update(robot, band_clearance);
  out.band = bs;
  out.bubbles = band_.size();
  const bool ok = bs == BandStatus::kOk;
  const auto bubbles = band_.bubbles();
  out.clearance_m = bubbles.empty() ? 0.0 : bubbles.front().radius_m;
  // On a slope the speed may rise to what the way ahead admits (band_controller.h).
  double way_m = 0.0;
  if (ok && o_.control.slope_free_way_lag_s >= 0.0 && control_.on_slope(pitch_rad) &&
      current.linear_mps >= 0.0) {
    const double k = current.linear_mps > 0.05 ? current.angular_radps / current.linear_mps : 0.0;
    way_m = free_way_m(clearance, robot, k, free_way_);
  }
  const auto c = control_.compute(robot, bubbles, ok, band_.reaches_path_end(), goal_yaw_, current,
                                  pitch_rad, dt_s, way_m);
  out.cmd = c.cmd;
  out.heading_error_rad = c.heading_error_rad;
  out.speed_limit_mps = c.speed_limit_mps;
  if (!ok) {
    out.status = LocalPlannerStatus::kBandBroken;
    out.replan_requested = true;
    return out;
  }
  switch (c.state) {
    case ControlState::kTurningAtStart:
      out.status = LocalPlannerStatus::kTurningInPlace;
      break;
    case ControlState::kTurningAtGoal:
      out.status = LocalPlannerStatus::kTurningAtGoal;
      break;
    case ControlState::kGoalReached:
      out.status = LocalPlannerStatus::kGoalReached;
      break;
    default:
      out.status = LocalPlannerStatus::kFollowing;
      break;
  }
  if (band_.path_blocked()) {
    out.status = LocalPlannerStatus::kPathBlocked;
    out.replan_requested = true;
  }
  return out;
}

}  // namespace incline::core
