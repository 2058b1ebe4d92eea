#include "core/navigator/navigator.h"

#include <algorithm>
#include <cmath>

namespace incline::core::navigator {
namespace {

constexpr std::int64_t to_ns(double s) noexcept {
  return static_cast<std::int64_t>(s * 1e9);
}

bool finite_pose(const Pose2D& p) noexcept {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}

bool active(MissionState s) noexcept {
  return s != MissionState::kIdle && s != MissionState::kReached && s != MissionState::kFailed;
}

}  // namespace

const char* check_options(const NavigatorOptions& o) noexcept {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  auto nonneg = [](double v) { return std::isfinite(v) && v >= 0.0; };
  if (o.goal_queue_capacity == 0) return "goal_queue_capacity must be at least 1";
  if (!pos(o.default_goal_time_limit_s)) return "default_goal_time_limit_s must be > 0";
  if (!pos(o.localized_xy_std_m) || !pos(o.localized_yaw_std_rad)) {
    return "localized_xy_std_m and localized_yaw_std_rad must be > 0";
  }
  if (!(o.lost_xy_std_m > o.localized_xy_std_m) ||
      !(o.lost_yaw_std_rad > o.localized_yaw_std_rad)) {
    return "the lost thresholds must be above the localized ones (hysteresis)";
  }
  if (!nonneg(o.lost_after_s)) return "lost_after_s must be >= 0";
  if (!pos(o.localization_stale_s)) return "localization_stale_s must be > 0";
  if (!pos(o.localize_timeout_s)) return "localize_timeout_s must be > 0";
  if (!pos(o.correction_window_s)) return "correction_window_s must be > 0";
  if (!pos(o.relocalized_xy_m) || !pos(o.relocalized_yaw_rad)) {
    return "relocalized_xy_m and relocalized_yaw_rad must be > 0";
  }
  if (!pos(o.recovery_yaw_rate_radps)) return "recovery_yaw_rate_radps must be > 0";
  if (!pos(o.recovery_timeout_s)) return "recovery_timeout_s must be > 0";
  if (o.max_recoveries_per_goal < 0) return "max_recoveries_per_goal must be >= 0";
  if (!pos(o.plan_result_timeout_s)) return "plan_result_timeout_s must be > 0";
  if (o.max_plan_attempts < 1) return "max_plan_attempts must be >= 1";
  if (!nonneg(o.retry_interval_s)) return "retry_interval_s must be >= 0";
  if (!nonneg(o.blocked_replan_after_s)) return "blocked_replan_after_s must be >= 0";
  if (!nonneg(o.min_replan_interval_s)) return "min_replan_interval_s must be >= 0";
  if (!pos(o.blocked_timeout_s)) return "blocked_timeout_s must be > 0";
  if (o.max_replans_per_goal < 0) return "max_replans_per_goal must be >= 0";
  if (!pos(o.fault_timeout_s)) return "fault_timeout_s must be > 0";
  if (o.improve_max_attempts < 0) return "improve_max_attempts must be >= 0";
  if (!pos(o.improve_interval_s)) return "improve_interval_s must be > 0";
  if (!pos(o.reroute_interval_s)) return "reroute_interval_s must be > 0";
  return nullptr;
}

Navigator::Navigator(const NavigatorOptions& options)
    : options_(options), queue_(std::make_unique<Goal[]>(options.goal_queue_capacity)) {}

AddGoalStatus Navigator::add_goal(const Goal& goal) noexcept {
  if (!finite_pose(goal.pose) || !std::isfinite(goal.tolerance_xy_m) ||
      !(goal.tolerance_xy_m > 0.0) || !std::isfinite(goal.tolerance_yaw_rad) ||
      !(goal.tolerance_yaw_rad > 0.0) || !std::isfinite(goal.time_limit_s) ||
      goal.time_limit_s < 0.0) {
    return AddGoalStatus::kInvalid;
  }
  if (!active(status_.state)) {
    // A new mission: this goal becomes active at once; its clock starts at the next step().
    head_ = 0;
    size_ = 0;
    status_.goal = goal;
    status_.goal.pose.yaw_rad = normalize_angle(goal.pose.yaw_rad);
    status_.goal_index = any_goal_ ? status_.goal_index + 1 : 0;
    status_.has_goal = true;
    any_goal_ = true;
    status_.goals_pending = 0;
    reset_goal_counters();
    mission_start_pending_ = true;
    status_.state = MissionState::kLocalizing;
    status_.reason = Reason::kNone;
    return AddGoalStatus::kAccepted;
  }
  if (size_ == options_.goal_queue_capacity) return AddGoalStatus::kQueueFull;
  Goal& slot = queue_[(head_ + size_) % options_.goal_queue_capacity];
  slot = goal;
  slot.pose.yaw_rad = normalize_angle(goal.pose.yaw_rad);
  ++size_;
  status_.goals_pending = size_;
  return AddGoalStatus::kAccepted;
}

void Navigator::cancel(std::int64_t now_ns) noexcept {
  size_ = 0;
  head_ = 0;
  status_.goals_pending = 0;
  status_.has_goal = false;
  status_.path_id = 0;
  outstanding_id_ = 0;
  mission_start_pending_ = false;
  enter(MissionState::kIdle, Reason::kCancelled, now_ns);
}

void Navigator::enter(MissionState s, Reason r, std::int64_t now_ns) noexcept {
  // Improvements belong to the replanned path being followed; any other state ends them (a
  // result still on its way is then stale).
  if (s != MissionState::kFollowing) arm_improvement(false, now_ns);
  status_.state = s;
  status_.reason = r;
  status_.state_since_ns = now_ns;
}

void Navigator::reset_goal_counters() noexcept {
  status_.replans = 0;
  status_.recoveries = 0;
  status_.improve_requests = 0;
  status_.improvements = 0;
  status_.reroute_requests = 0;
  status_.reroutes = 0;
  reroute_at_ns_ = 0;
  status_.path_id = 0;
  outstanding_id_ = 0;
  plan_attempts_ = 0;
  retry_at_ns_ = 0;
  blocked_since_set_ = false;
  lost_since_set_ = false;
  stop_since_set_ = false;
  correction_xy_m_ = 0.0;
  correction_yaw_rad_ = 0.0;
  correction_set_ = false;
}

bool Navigator::pop_goal(std::int64_t now_ns) noexcept {
  if (size_ == 0) return false;
  status_.goal = queue_[head_];
  head_ = (head_ + 1) % options_.goal_queue_capacity;
  --size_;
  status_.goals_pending = size_;
  status_.has_goal = true;
  ++status_.goal_index;
  goal_started_ns_ = now_ns;
  reset_goal_counters();
  return true;
}

void Navigator::fail(Reason r, std::int64_t now_ns, NavigatorOutput& out) noexcept {
  out.goal_finished = true;
  out.goal_reached = false;
  out.finished_goal_index = status_.goal_index;
  out.command = LocalCommand::kStop;
  out.has_plan_request = false;
  size_ = 0;
  head_ = 0;
  status_.goals_pending = 0;
  status_.has_goal = false;
  outstanding_id_ = 0;
  enter(MissionState::kFailed, r, now_ns);
}

void Navigator::finish_goal_reached(const NavigatorInput& in, NavigatorOutput& out) noexcept {
  ++status_.goals_reached;
  out.goal_finished = true;
  out.goal_reached = true;
  out.finished_goal_index = status_.goal_index;
  out.command = LocalCommand::kStop;
  if (pop_goal(in.now_ns)) {
    enter(MissionState::kPlanning, Reason::kNone, in.now_ns);
    out.goal = status_.goal;
    request_plan(false, in, out);
  } else {
    status_.has_goal = false;
    status_.path_id = 0;
    enter(MissionState::kReached, Reason::kNone, in.now_ns);
  }
}

PlanRequest Navigator::next_request(bool with_obstacles, const NavigatorInput& in) noexcept {
  const std::uint32_t id = next_request_id_++;
  if (next_request_id_ == 0) next_request_id_ = 1;  // 0 means "none"
  ++status_.plan_requests;
  return PlanRequest{id,
                     in.localization.pose,
                     status_.goal.pose,
                     status_.goal.tolerance_xy_m,
                     with_obstacles,
                     in.now_ns};
}

void Navigator::request_plan(bool with_obstacles, const NavigatorInput& in,
                             NavigatorOutput& out) noexcept {
  out.has_plan_request = true;
  out.plan_request = next_request(with_obstacles, in);
  const std::uint32_t id = out.plan_request.id;
  outstanding_id_ = id;
  outstanding_since_ns_ = in.now_ns;
  last_request_ns_ = in.now_ns;
  any_request_ = true;
}

Navigator::Loc Navigator::classify(const NavigatorInput& in) const noexcept {
  const LocalizationInput& l = in.localization;
  if (l.health == LocalizationHealth::kLost) return Loc::kBad;
  if (in.now_ns - l.stamp_ns > to_ns(options_.localization_stale_s)) return Loc::kBad;
  if (!finite_pose(l.pose)) return Loc::kBad;
  const double var_xy = std::max(l.var_x_m2, l.var_y_m2);
  if (!std::isfinite(var_xy) || !std::isfinite(l.var_yaw_rad2) || var_xy < 0.0 ||
      l.var_yaw_rad2 < 0.0) {
    return Loc::kBad;
  }
  const double sxy = std::sqrt(var_xy);
  const double syaw = std::sqrt(l.var_yaw_rad2);
  if (sxy <= options_.localized_xy_std_m && syaw <= options_.localized_yaw_std_rad) {
    return Loc::kGood;
  }
  if (sxy > options_.lost_xy_std_m || syaw > options_.lost_yaw_std_rad) return Loc::kBad;
  return Loc::kUnsure;
}

bool Navigator::lost_debounced(const NavigatorInput& in) noexcept {
  if (classify(in) != Loc::kBad) {
    lost_since_set_ = false;
    return false;
  }
  if (!lost_since_set_) {
    lost_since_set_ = true;
    lost_since_ns_ = in.now_ns;
  }
  return in.now_ns - lost_since_ns_ >= to_ns(options_.lost_after_s);
}

bool Navigator::relocalized(const NavigatorInput& in) noexcept {
  const LocalizationInput& l = in.localization;
  if (correction_set_) {
    const double dt_s = static_cast<double>(in.now_ns - correction_ns_) * 1e-9;
    const double keep = dt_s > 0.0 ? std::exp(-dt_s / options_.correction_window_s) : 1.0;
    correction_xy_m_ *= keep;
    correction_yaw_rad_ *= keep;
  }
  correction_set_ = true;
  correction_ns_ = in.now_ns;
  if (std::isfinite(l.correction_xy_m) && l.correction_xy_m > 0.0) {
    correction_xy_m_ += l.correction_xy_m;
  }
  if (std::isfinite(l.correction_yaw_rad) && l.correction_yaw_rad != 0.0) {
    correction_yaw_rad_ += std::abs(l.correction_yaw_rad);
  }
  if (correction_xy_m_ > options_.relocalized_xy_m ||
      correction_yaw_rad_ > options_.relocalized_yaw_rad) {
    correction_xy_m_ = 0.0;
    correction_yaw_rad_ = 0.0;
    return true;
  }
  return false;
}

bool Navigator::within_tolerance(const Pose2D& pose) const noexcept {
  const Pose2D& g = status_.goal.pose;
  return std::hypot(pose.x_m - g.x_m, pose.y_m - g.y_m) <= status_.goal.tolerance_xy_m &&
         std::abs(angle_diff(pose.yaw_rad, g.yaw_rad)) <= status_.goal.tolerance_yaw_rad;
}

NavigatorOutput Navigator::step(const NavigatorInput& in) noexcept {
  NavigatorOutput out;
  const std::int64_t now = in.now_ns;

  // A result nobody waits for any more (after a timeout, a cancel, a recovery) is dropped.
  NavigatorInput input = in;
  if (input.has_plan_result &&
      (outstanding_id_ == 0 || input.plan_result.request_id != outstanding_id_) &&
      (improve_id_ == 0 || input.plan_result.request_id != improve_id_)) {
    ++status_.stale_results;
    input.has_plan_result = false;
  }

  if (!active(status_.state)) return out;  // stop
  if (mission_start_pending_) {
    mission_start_pending_ = false;
    goal_started_ns_ = now;
    status_.state_since_ns = now;
  }
  out.goal = status_.goal;

  const double limit_s = status_.goal.time_limit_s > 0.0 ? status_.goal.time_limit_s
                                                         : options_.default_goal_time_limit_s;
  if (now - goal_started_ns_ >= to_ns(limit_s)) {
    fail(Reason::kTimeout, now, out);
    return out;
  }

  if (input.safety_stopped) {
    if (!stop_since_set_) {
      stop_since_set_ = true;
      stop_since_ns_ = now;
    }
    if (now - stop_since_ns_ >= to_ns(options_.fault_timeout_s)) {
      fail(Reason::kFault, now, out);
      return out;
    }
  } else {
    stop_since_set_ = false;
  }

  const MissionState s = status_.state;
  if (s == MissionState::kPlanning || s == MissionState::kFollowing ||
      s == MissionState::kReplanning) {
    // Both run every cycle (the correction sum forgets with time, the loss is debounced).
    const bool jumped = relocalized(input);
    if (lost_debounced(input) || jumped) {
      if (status_.recoveries >= static_cast<std::uint32_t>(options_.max_recoveries_per_goal)) {
        fail(Reason::kLocalizationLost, now, out);
        return out;
      }
      ++status_.recoveries;
      outstanding_id_ = 0;
      lost_since_set_ = false;
      enter(MissionState::kRecovering, Reason::kLocalizationLost, now);
      out.command = LocalCommand::kRotate;
      out.rotate_yaw_rate_radps = options_.recovery_yaw_rate_radps;
      return out;
    }
  } else {
    lost_since_set_ = false;
    correction_set_ = false;  // corrections while localizing or recovering are expected
    correction_xy_m_ = 0.0;
    correction_yaw_rad_ = 0.0;
  }

  switch (s) {
    case MissionState::kLocalizing:
      step_localizing(input, out);
      break;
    case MissionState::kPlanning:
      step_planning(input, out);
      break;
    case MissionState::kFollowing:
      step_following(input, out);
      break;
    case MissionState::kReplanning:
      step_replanning(input, out);
      break;
    case MissionState::kRecovering:
      step_recovering(input, out);
      break;
    default:
      break;
  }
  return out;
}

void Navigator::step_localizing(const NavigatorInput& in, NavigatorOutput& out) noexcept {
  if (classify(in) == Loc::kGood) {
    enter(MissionState::kPlanning, Reason::kNone, in.now_ns);
    out.command = LocalCommand::kStop;
    request_plan(false, in, out);
    return;
  }
  if (in.now_ns - status_.state_since_ns >= to_ns(options_.localize_timeout_s)) {
    fail(Reason::kLocalizationLost, in.now_ns, out);
    return;
  }
  if (options_.rotate_while_localizing) {
    out.command = LocalCommand::kRotate;
    out.rotate_yaw_rate_radps = options_.recovery_yaw_rate_radps;
  }
}

void Navigator::step_planning(const NavigatorInput& in, NavigatorOutput& out) noexcept {
  out.command = LocalCommand::kStop;
  const std::int64_t now = in.now_ns;
  if (outstanding_id_ == 0) {
    if (now >= retry_at_ns_) request_plan(false, in, out);
    return;
  }
  if (in.has_plan_result) {
    outstanding_id_ = 0;
    switch (in.plan_result.status) {
      case PlanStatus::kOk:
        status_.path_id = in.plan_result.path_id;
        plan_attempts_ = 0;
        enter(MissionState::kFollowing, Reason::kNone, now);
        out.command = LocalCommand::kFollow;
        out.path_id = status_.path_id;
        return;
      case PlanStatus::kUnreachable:
        fail(Reason::kNoPath, now, out);
        return;
      case PlanStatus::kInvalidGoal:
        fail(Reason::kInvalidGoal, now, out);
        return;
      case PlanStatus::kInvalidStart:
      case PlanStatus::kTimeout:
        if (++plan_attempts_ >= options_.max_plan_attempts) {
          fail(in.plan_result.status == PlanStatus::kInvalidStart ? Reason::kInvalidStart
                                                                  : Reason::kPlannerTimeout,
               now, out);
          return;
        }
        retry_at_ns_ = now + to_ns(options_.retry_interval_s);
        if (now >= retry_at_ns_) request_plan(false, in, out);
        return;
    }
    return;
  }
  if (now - outstanding_since_ns_ >= to_ns(options_.plan_result_timeout_s)) {
    // No answer: the request may have been dropped by a full queue. Send it again.
    outstanding_id_ = 0;
    if (++plan_attempts_ >= options_.max_plan_attempts) {
      fail(Reason::kPlannerTimeout, now, out);
      return;
    }
    request_plan(false, in, out);
  }
}

void Navigator::enter_replanning(Reason r, const NavigatorInput& in,
                                 NavigatorOutput& out) noexcept {
  out.command = LocalCommand::kStop;
  out.path_id = 0;
  blocked_since_set_ = false;
  if (status_.replans >= static_cast<std::uint32_t>(options_.max_replans_per_goal)) {
    fail(r, in.now_ns, out);
    return;
  }
  ++status_.replans;
  outstanding_id_ = 0;
  enter(MissionState::kReplanning, r, in.now_ns);
  retry_at_ns_ = any_request_ ? last_request_ns_ + to_ns(options_.min_replan_interval_s) : 0;
  if (in.now_ns >= retry_at_ns_) request_plan(true, in, out);
}

void Navigator::arm_improvement(bool on, std::int64_t now_ns) noexcept {
  improve_armed_ = on && options_.improve_max_attempts > 0;
  improve_attempts_ = 0;
  improve_id_ = 0;
  improve_at_ns_ = now_ns + to_ns(options_.improve_interval_s);
}

void Navigator::request_improvement(const NavigatorInput& in, NavigatorOutput& out,
                                    bool reroute) noexcept {
  // Not an outstanding request: it does not count towards the replan interval, and a replan
  // needed meanwhile is sent at once (the improvement's answer is then stale).
  out.has_plan_request = true;
  out.plan_request = next_request(true, in);
  out.plan_request.improve = true;
  out.plan_request.reroute = reroute;
  out.plan_request.current_path_id = status_.path_id;
  improve_id_ = out.plan_request.id;
  improve_since_ns_ = in.now_ns;
  improve_is_reroute_ = reroute;
  if (reroute) {
    reroute_at_ns_ = in.now_ns + to_ns(options_.reroute_interval_s);
    ++status_.reroute_requests;
    return;
  }
  ++improve_attempts_;
  improve_at_ns_ = in.now_ns + to_ns(options_.improve_interval_s);
  ++status_.improve_requests;
}

void Navigator::step_following(const NavigatorInput& in, NavigatorOutput& out) noexcept {
  out.command = LocalCommand::kFollow;
  out.path_id = status_.path_id;
  const bool current = in.local.path_id == 0 || in.local.path_id == status_.path_id;
  const LocalStatus ls = current ? in.local.status : LocalStatus::kFollowing;

  // While following, the only result awaited is an improvement's (step() dropped the rest).
  if (in.has_plan_result) {
    improve_id_ = 0;
    if (in.plan_result.status == PlanStatus::kOk && in.plan_result.path_id != 0 &&
        ls == LocalStatus::kFollowing) {
      // Switch without stopping: the band takes the new path from the robot's pose. No more
      // improvements for this replan (one switch: the sides cannot alternate).
      status_.path_id = in.plan_result.path_id;
      out.path_id = status_.path_id;
      if (improve_is_reroute_) {
        ++status_.reroutes;
      } else {
        ++status_.improvements;
      }
      improve_armed_ = false;
      return;
    }
  } else if (improve_id_ != 0 &&
             in.now_ns - improve_since_ns_ >= to_ns(options_.plan_result_timeout_s)) {
    improve_id_ = 0;  // unanswered (a full queue): the next attempt may go
  }

  if (ls == LocalStatus::kGoalReached) {
    if (within_tolerance(in.localization.pose)) {
      finish_goal_reached(in, out);
    } else {
      enter_replanning(Reason::kGoalMissed, in, out);
    }
    return;
  }
  if (ls == LocalStatus::kBlocked) {
    if (!blocked_since_set_) {
      blocked_since_set_ = true;
      blocked_since_ns_ = in.now_ns;
    }
    if (in.now_ns - blocked_since_ns_ >= to_ns(options_.blocked_replan_after_s)) {
      enter_replanning(Reason::kBlocked, in, out);
    }
    return;
  }
  blocked_since_set_ = false;
  if (ls == LocalStatus::kBandBroken) {
    enter_replanning(Reason::kBandBroken, in, out);
    return;
  }
  if (in.path_invalidated) {
    enter_replanning(Reason::kPathOffMap, in, out);
    return;
  }
  // A person holds the robot back: a way round them first (it takes the improvement's slot).
  if (options_.reroute_for_movers && improve_id_ == 0 && ls == LocalStatus::kFollowing && current &&
      in.local.mover_id != 0 && in.now_ns >= reroute_at_ns_) {
    request_improvement(in, out, true);
    return;
  }
  if (improve_armed_ && improve_id_ == 0 && ls == LocalStatus::kFollowing &&
      improve_attempts_ < options_.improve_max_attempts && in.now_ns >= improve_at_ns_) {
    request_improvement(in, out);
  }
}

void Navigator::step_replanning(const NavigatorInput& in, NavigatorOutput& out) noexcept {
  out.command = LocalCommand::kStop;
  const std::int64_t now = in.now_ns;
  if (in.has_plan_result) {
    outstanding_id_ = 0;
    if (in.plan_result.status == PlanStatus::kOk) {
      status_.path_id = in.plan_result.path_id;
      enter(MissionState::kFollowing, Reason::kNone, now);
      arm_improvement(true, now);  // the fast path may be improved once it is under way
      out.command = LocalCommand::kFollow;
      out.path_id = status_.path_id;
      return;
    }
    // With the local obstacles in, any failure can be a person in the way: retry until the
    // blocked timeout rather than giving up at once.
    retry_at_ns_ = std::max(now + to_ns(options_.retry_interval_s),
                            last_request_ns_ + to_ns(options_.min_replan_interval_s));
  }
  if (now - status_.state_since_ns >= to_ns(options_.blocked_timeout_s)) {
    fail(Reason::kBlocked, now, out);
    return;
  }
  if (outstanding_id_ == 0) {
    if (now >= retry_at_ns_) request_plan(true, in, out);
    return;
  }
  if (now - outstanding_since_ns_ >= to_ns(options_.plan_result_timeout_s)) {
    outstanding_id_ = 0;
    request_plan(true, in, out);
  }
}

void Navigator::step_recovering(const NavigatorInput& in, NavigatorOutput& out) noexcept {
  if (classify(in) == Loc::kGood) {
    // The pose may have jumped while lost: plan again from where we are now.
    enter_replanning(Reason::kLocalizationLost, in, out);
    return;
  }
  if (in.now_ns - status_.state_since_ns >= to_ns(options_.recovery_timeout_s)) {
    fail(Reason::kLocalizationLost, in.now_ns, out);
    return;
  }
  out.command = LocalCommand::kRotate;
  out.rotate_yaw_rate_radps = options_.recovery_yaw_rate_radps;
}

const char* to_string(MissionState s) noexcept {
  switch (s) {
    case MissionState::kIdle:
      return "idle";
    case MissionState::kLocalizing:
      return "localizing";
    case MissionState::kPlanning:
      return "planning";
    case MissionState::kFollowing:
      return "following";
    case MissionState::kReplanning:
      return "replanning";
    case MissionState::kRecovering:
      return "recovering";
    case MissionState::kReached:
      return "reached";
    case MissionState::kFailed:
      return "failed";
  }
  return "unknown";
}

const char* to_string(Reason r) noexcept {
  switch (r) {
    case Reason::kNone:
      return "none";
    case Reason::kNoPath:
      return "no_path";
    case Reason::kInvalidGoal:
      return "invalid_goal";
    case Reason::kInvalidStart:
      return "invalid_start";
    case Reason::kPlannerTimeout:
      return "planner_timeout";
    case Reason::kTimeout:
      return "timeout";
    case Reason::kLocalizationLost:
      return "localization_lost";
    case Reason::kFault:
      return "fault";
    case Reason::kBlocked:
      return "blocked";
    case Reason::kBandBroken:
      return "band_broken";
    case Reason::kPathOffMap:
      return "path_off_map";
    case Reason::kGoalMissed:
      return "goal_missed";
    case Reason::kCancelled:
      return "cancelled";
  }
  return "unknown";
}

const char* to_string(PlanStatus s) noexcept {
  switch (s) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
    case PlanStatus::kInvalidGoal:
      return "invalid_goal";
    case PlanStatus::kUnreachable:
      return "unreachable";
    case PlanStatus::kTimeout:
      return "timeout";
  }
  return "unknown";
}

const char* to_string(LocalCommand c) noexcept {
  switch (c) {
    case LocalCommand::kStop:
      return "stop";
    case LocalCommand::kFollow:
      return "follow";
    case LocalCommand::kRotate:
      return "rotate";
  }
  return "unknown";
}

}  // namespace incline::core::navigator
