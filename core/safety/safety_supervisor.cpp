#include "core/safety/safety_supervisor.h"

#include <algorithm>
#include <cmath>

namespace incline::core::safety {
namespace {

constexpr int index_of(StopCause c) noexcept {
  int i = 0;
  auto v = static_cast<unsigned>(c);
  while ((v & 1u) == 0u) {
    v >>= 1u;
    ++i;
  }
  return i;
}

constexpr StopCause cause_at(int i) noexcept {
  return static_cast<StopCause>(1u << i);
}

}  // namespace

const char* check_options(const SafetyOptions& o) noexcept {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (o.period_us <= 0) return "period_us must be > 0";
  if (!pos(o.max_speed_mps) || !pos(o.max_yaw_rate_radps)) {
    return "max_speed_mps and max_yaw_rate_radps must be > 0";
  }
  if (!std::isfinite(o.max_reverse_speed_mps) || o.max_reverse_speed_mps < 0.0) {
    return "max_reverse_speed_mps must be >= 0";
  }
  if (!pos(o.max_accel_mps2) || !pos(o.max_decel_mps2) || !pos(o.max_yaw_accel_radps2)) {
    return "the acceleration limits must be > 0";
  }
  if (o.odometry_max_age_us < 0 || o.laser_max_age_us < 0 || o.localization_max_age_us < 0) {
    return "the maximum ages must be >= 0 (0 disables a check)";
  }
  if (o.deadline_miss_streak < 1) return "deadline_miss_streak must be >= 1";
  if (o.recovery_holdoff_us < 0) return "recovery_holdoff_us must be >= 0";
  if (o.event_log_capacity == 0) return "event_log_capacity must be >= 1";
  if (o.stop_latency_budget_cycles < 1) return "stop_latency_budget_cycles must be >= 1";
  return nullptr;
}

SafetySupervisor::SafetySupervisor(const SafetyOptions& options)
    : options_(options), log_(std::make_unique<StopEvent[]>(options.event_log_capacity)) {}

const StopEvent& SafetySupervisor::event(std::size_t i) const noexcept {
  return log_[(head_ + std::min(i, count_ - 1)) % options_.event_log_capacity];
}

StopEvent* SafetySupervisor::find(std::uint64_t seq) noexcept {
  if (count_ == 0) return nullptr;
  const std::uint64_t oldest = log_[head_].seq;
  if (seq < oldest || seq - oldest >= count_) return nullptr;  // overwritten
  return &log_[(head_ + static_cast<std::size_t>(seq - oldest)) % options_.event_log_capacity];
}

void SafetySupervisor::record(StopCause c, std::int64_t cause_ns, const SafetyInput& in) noexcept {
  std::size_t idx = 0;
  if (count_ < options_.event_log_capacity) {
    idx = (head_ + count_) % options_.event_log_capacity;
    ++count_;
  } else {
    idx = head_;
    head_ = (head_ + 1) % options_.event_log_capacity;
    ++stats_.events_overwritten;
  }
  StopEvent& e = log_[idx];
  e = StopEvent{};
  e.seq = next_seq_++;
  e.cause = c;
  e.cause_ns = std::min(cause_ns, in.now_ns);
  e.detected_ns = in.now_ns;
  e.zero_commanded_ns = in.now_ns;  // zero goes out in the cycle that sees the cause
  if (c == StopCause::kDriverFault) e.driver_fault_flags = in.driver_fault_flags;
  active_seq_[index_of(c)] = e.seq;
  recorded_ = static_cast<CauseSet>(recorded_ | bit(c));
  ++stats_.events;
  const std::int64_t latency = e.latency_ns();
  stats_.max_latency_ns = std::max(stats_.max_latency_ns, latency);
  if (latency > options_.stop_latency_budget_cycles * options_.period_us * 1000) {
    ++stats_.over_budget;
  }
}

CauseSet SafetySupervisor::evaluate(const SafetyInput& in,
                                    std::int64_t (&cause_ns)[kCauseCount]) noexcept {
  const std::int64_t now = in.now_ns;
  const std::int64_t period_ns = options_.period_us * 1000;
  CauseSet set = 0;
  auto stale = [&](std::int64_t stamp, std::int64_t max_age_us, StopCause c) {
    if (max_age_us == 0) return;
    const std::int64_t max_age_ns = max_age_us * 1000;
    std::int64_t when = 0;
    if (stamp == 0) {
      when = first_cycle_ns_;  // never received: stale since the supervisor started
    } else if (stamp > now + period_ns) {
      when = now;  // a stamp from the future: the clocks disagree; trust nothing
    } else if (now - stamp > max_age_ns) {
      when = stamp + max_age_ns;
    } else {
      fresh_once_ = static_cast<CauseSet>(fresh_once_ | bit(c));
      return;
    }
    set |= bit(c);
    cause_ns[index_of(c)] = when;
  };
  stale(in.odometry_stamp_ns, options_.odometry_max_age_us, StopCause::kStaleOdometry);
  stale(in.laser_stamp_ns, options_.laser_max_age_us, StopCause::kStaleLaser);
  if (in.localization_required) {
    stale(in.localization_stamp_ns, options_.localization_max_age_us,
          StopCause::kStaleLocalization);
  }

  miss_streak_ = in.deadline_missed ? miss_streak_ + 1 : 0;
  if (miss_streak_ >= options_.deadline_miss_streak) {
    set |= bit(StopCause::kDeadlineMisses);
    cause_ns[index_of(StopCause::kDeadlineMisses)] = now;
  }
  if (in.driver_fault_flags != 0) {
    set |= bit(StopCause::kDriverFault);
    const std::int64_t since = in.driver_fault_since_ns;
    cause_ns[index_of(StopCause::kDriverFault)] = since > 0 && since <= now ? since : now;
  }
  if (in.operator_stop) {
    set |= bit(StopCause::kOperatorStop);
    cause_ns[index_of(StopCause::kOperatorStop)] = now;
  }
  if (!std::isfinite(in.requested.v_mps) || !std::isfinite(in.requested.w_radps)) {
    set |= bit(StopCause::kInvalidCommand);
    cause_ns[index_of(StopCause::kInvalidCommand)] = now;
  }
  return set;
}

VelocityCommand SafetySupervisor::limit(const VelocityCommand& req, bool emergency_brake,
                                        SafetyOutput& out) const noexcept {
  const SafetyOptions& o = options_;
  double v = req.v_mps;
  double w = req.w_radps;

  // Speed.
  const double vmax = v >= 0.0 ? o.max_speed_mps : o.max_reverse_speed_mps;
  if (o.preserve_curvature) {
    double s = 1.0;
    if (std::abs(v) > vmax) s = std::min(s, vmax / std::abs(v));
    if (std::abs(w) > o.max_yaw_rate_radps) s = std::min(s, o.max_yaw_rate_radps / std::abs(w));
    if (s < 1.0) {
      v *= s;
      w *= s;
      out.speed_limited = true;
    }
  } else {
    const double vc = std::clamp(v, -o.max_reverse_speed_mps, o.max_speed_mps);
    const double wc = std::clamp(w, -o.max_yaw_rate_radps, o.max_yaw_rate_radps);
    out.speed_limited = vc != v || wc != w;
    v = vc;
    w = wc;
  }

  // Acceleration, from what was commanded last cycle. A request the other way brakes to zero
  // first — at the braking limit, as a stop would — and speeds up the other way from there
  // (the next cycles, at max_accel).
  const double dt = static_cast<double>(o.period_us) * 1e-6;
  if (v * last_.v_mps < 0.0) v = 0.0;
  const double dv = v - last_.v_mps;
  const double dw = w - last_.w_radps;
  const bool braking = std::abs(v) < std::abs(last_.v_mps);  // same sign: zeroed above if not
  const double lim_v = (braking ? o.max_decel_mps2 : o.max_accel_mps2) * dt;
  const double lim_w = o.max_yaw_accel_radps2 * dt;
  if (emergency_brake && braking && std::abs(dv) > lim_v) {
    // Braking for an obstacle: the command falls at once and the base brakes at its own
    // limit (its deceleration ramp, as in a stop) — a ramp at max_decel_mps2 would add
    // v²/(2·max_decel) of travel the obstacle may not leave. Turning harder stays limited.
    const bool w_slowing = std::abs(w) <= std::abs(last_.w_radps) && w * last_.w_radps >= 0.0;
    if (!w_slowing) {
      const double wc = last_.w_radps + std::clamp(dw, -lim_w, lim_w);
      out.accel_limited = wc != w;
      w = wc;
    }
    out.emergency_braked = true;
    return {v, w};
  }
  // A brake is never slowed by the turn rate's ramp: scaled together with a turn-rate change
  // the yaw-acceleration limit allows only in part, it would end farther on.
  if (o.preserve_curvature && !braking) {
    double s = 1.0;
    if (std::abs(dv) > lim_v) s = std::min(s, lim_v / std::abs(dv));
    if (std::abs(dw) > lim_w) s = std::min(s, lim_w / std::abs(dw));
    if (s < 1.0) {
      v = last_.v_mps + s * dv;
      w = last_.w_radps + s * dw;
      out.accel_limited = true;
    }
  } else {
    const double vc = last_.v_mps + std::clamp(dv, -lim_v, lim_v);
    const double wc = last_.w_radps + std::clamp(dw, -lim_w, lim_w);
    out.accel_limited = vc != v || wc != w;
    v = vc;
    w = wc;
  }
  return {v, w};
}

SafetyOutput SafetySupervisor::step(const SafetyInput& in) noexcept {
  SafetyOutput out;
  const std::int64_t now = in.now_ns;
  if (!started_) {
    started_ = true;
    first_cycle_ns_ = now;
  }
  ++stats_.cycles;

  std::int64_t cause_ns[kCauseCount] = {};
  const CauseSet causes = evaluate(in, cause_ns);
  const CauseSet appeared = static_cast<CauseSet>(causes & ~active_);
  const CauseSet cleared = static_cast<CauseSet>(active_ & ~causes);
  for (int i = 0; i < kCauseCount; ++i) {
    const CauseSet b = bit(cause_at(i));
    if ((cleared & recorded_ & b) != 0) {
      if (StopEvent* e = find(active_seq_[i])) e->cleared_ns = now;
      recorded_ = static_cast<CauseSet>(recorded_ & ~b);
    }
  }
  if (appeared != 0 && armed_) {
    if (state_ == SafetyState::kRunning) {
      ++stats_.stops;
      episode_first_seq_ = next_seq_;
    }
    for (int i = 0; i < kCauseCount; ++i) {
      if ((appeared & bit(cause_at(i))) != 0) record(cause_at(i), cause_ns[i], in);
    }
  }
  if (has(causes, StopCause::kDriverFault) && has(recorded_, StopCause::kDriverFault)) {
    if (StopEvent* e = find(active_seq_[index_of(StopCause::kDriverFault)])) {
      e->driver_fault_flags |= in.driver_fault_flags;
    }
  }
  active_ = causes;
  out.causes = causes;
  // Inputs that have never been fresh are still arriving (start-up, or localization that has
  // just become required), and so are drivers coming up: no fault to recover from. Every
  // other cause needs the hold-off.
  constexpr CauseSet kStaleInputs = bit(StopCause::kStaleOdometry) | bit(StopCause::kStaleLaser) |
                                    bit(StopCause::kStaleLocalization);
  CauseSet awaited = static_cast<CauseSet>(causes & kStaleInputs & ~fresh_once_);
  if (in.drivers_starting) awaited = static_cast<CauseSet>(awaited | bit(StopCause::kDriverFault));
  awaited = static_cast<CauseSet>(awaited & causes);
  if ((causes & ~awaited) != 0) holdoff_needed_ = true;

  if (causes != 0) {
    state_ = SafetyState::kStopped;
  } else if (state_ == SafetyState::kStopped) {
    state_ = SafetyState::kHoldOff;
    clear_since_ns_ = now;
  }
  if (state_ == SafetyState::kHoldOff &&
      ((!holdoff_needed_ && (armed_ || !options_.startup_holdoff)) ||
       now - clear_since_ns_ >= options_.recovery_holdoff_us * 1000)) {
    state_ = SafetyState::kRunning;
    holdoff_needed_ = false;
    armed_ = true;
    for (std::uint64_t seq = episode_first_seq_; seq < next_seq_; ++seq) {
      if (StopEvent* e = find(seq)) {
        if (e->released_ns == 0) e->released_ns = now;
      }
    }
  }

  out.state = state_;
  if (state_ == SafetyState::kRunning) {
    out.command = limit(in.requested, in.emergency_brake, out);
    if (out.speed_limited) ++stats_.speed_limited_cycles;
    if (out.accel_limited) ++stats_.accel_limited_cycles;
    if (out.emergency_braked) ++stats_.emergency_brake_cycles;
  } else {
    out.command = {};
  }
  last_ = out.command;
  return out;
}

const char* to_string(StopCause c) noexcept {
  switch (c) {
    case StopCause::kStaleOdometry:
      return "stale_odometry";
    case StopCause::kStaleLaser:
      return "stale_laser";
    case StopCause::kStaleLocalization:
      return "stale_localization";
    case StopCause::kDeadlineMisses:
      return "deadline_misses";
    case StopCause::kDriverFault:
      return "driver_fault";
    case StopCause::kOperatorStop:
      return "operator_stop";
    case StopCause::kInvalidCommand:
      return "invalid_command";
  }
  return "unknown";
}

const char* to_string(SafetyState s) noexcept {
  switch (s) {
    case SafetyState::kRunning:
      return "running";
    case SafetyState::kStopped:
      return "stopped";
    case SafetyState::kHoldOff:
      return "hold_off";
  }
  return "unknown";
}

}  // namespace incline::core::safety
