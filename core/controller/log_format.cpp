#include "core/controller/log_format.h"

#include <cstdio>

#include "drivers/hokuyo/hokuyo_driver.h"
#include "drivers/segway/segway_driver.h"

namespace incline::core::controller {
namespace {

template <class E>
E as(double v) {
  return static_cast<E>(static_cast<int>(v));
}

/// A count or an id carried in a LogEvent's double field.
std::string num(double a) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.0f", a);
  return buf;
}

}  // namespace

std::string cause_names(safety::CauseSet causes) {
  std::string out;
  for (int i = 0; i < safety::kCauseCount; ++i) {
    const auto c = static_cast<safety::StopCause>(1u << i);
    if (!safety::has(causes, c)) continue;
    if (!out.empty()) out += '+';
    out += safety::to_string(c);
  }
  return out.empty() ? "none" : out;
}

std::string format_log(const LogEvent& e, std::int64_t t0_ns) {
  std::string text;
  switch (e.kind) {
    case LogKind::kStarted:
      text = "control loop started";
      break;
    case LogKind::kSafetyStop:
      text = "safety stop: " + cause_names(static_cast<safety::CauseSet>(e.a));
      break;
    case LogKind::kSafetyRelease:
      text = "safety: motion allowed again (after " +
             cause_names(static_cast<safety::CauseSet>(e.a)) + ")";
      break;
    case LogKind::kNavState:
      text = std::string("navigator: ") + navigator::to_string(as<navigator::MissionState>(e.a));
      if (as<navigator::Reason>(e.b) != navigator::Reason::kNone) {
        text += std::string(" (") + navigator::to_string(as<navigator::Reason>(e.b)) + ")";
      }
      break;
    case LogKind::kGoalFinished:
      text = "goal " + num(e.a) + " " + (e.b != 0.0 ? "reached" : "failed");
      break;
    case LogKind::kPlanRequest:
      text = "plan request " + num(e.a) +
             (e.b != 0.0 ? " (replan with " + num(e.c) + " obstacle points)" : "");
      break;
    case LogKind::kPlanResult:
      text = "plan result " + num(e.a);
      break;
    case LogKind::kLocalization: {
      static const char* names[] = {"uninitialized", "localized", "uncertain", "lost"};
      const int h = static_cast<int>(e.a);
      text = std::string("localization: ") + (h >= 0 && h < 4 ? names[h] : "?");
      break;
    }
    case LogKind::kSegwayFault:
      text = std::string("segway: ") +
             std::string(drivers::segway::to_string(as<drivers::segway::SegwayFault>(e.a)));
      break;
    case LogKind::kLaserState:
      text = std::string("hokuyo: ") +
             std::string(drivers::hokuyo::to_string(as<drivers::hokuyo::HokuyoState>(e.a)));
      break;
    case LogKind::kCommand:
      text = "command " + num(e.c) + ": " + service::to_string(as<service::CommandKind>(e.a)) +
             " " + service::to_string(as<service::CommandResult>(e.b));
      break;
    case LogKind::kQueueFull: {
      static const char* names[] = {"?", "plan request", "scan", "cloud", "telemetry"};
      const int q = static_cast<int>(e.a);
      text = std::string(q >= 0 && q < 5 ? names[q] : "?") + " queue full: dropped";
      break;
    }
  }
  char head[32];
  std::snprintf(head, sizeof head, "%9.3f s  ", static_cast<double>(e.t_ns - t0_ns) * 1e-9);
  return head + text;
}

}  // namespace incline::core::controller
