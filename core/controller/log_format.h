#pragma once
// Turns the control thread's LogEvents into human log lines, off the control thread (the
// service thread's log drain, or the lockstep driver). Not real-time safe.

#include <string>

#include "core/controller/channels.h"

namespace incline::core::controller {

/// "12.340 s  safety stop: stale_laser" etc. `t0_ns` is subtracted from the event's time.
std::string format_log(const LogEvent& e, std::int64_t t0_ns);

/// "stale_laser+driver_fault" for a set of stop causes ("none" when empty).
std::string cause_names(safety::CauseSet causes);

}  // namespace incline::core::controller
