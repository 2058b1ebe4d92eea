#include "rt/systemd_notify.h"

#include <cstdlib>
#include <string>

#include <systemd/sd-daemon.h>

namespace incline::rt {

std::string_view to_string(NotifyStatus s) noexcept {
  switch (s) {
    case NotifyStatus::kSent:
      return "sent";
    case NotifyStatus::kNotUnderSystemd:
      return "not under systemd";
    case NotifyStatus::kNotDue:
      return "not due";
    case NotifyStatus::kHeartbeatStale:
      return "heartbeat stale";
    case NotifyStatus::kFailed:
      return "failed";
  }
  return "unknown";
}

SystemdNotifier::SystemdNotifier(const SystemdNotifierOptions& options, const Heartbeat* heartbeat)
    : options_(options), heartbeat_(heartbeat) {
  const char* sock = std::getenv("NOTIFY_SOCKET");  // NOLINT(concurrency-mt-unsafe): start-up
  under_systemd_ = sock != nullptr && sock[0] != '\0';
  std::uint64_t usec = 0;
  // > 0: the watchdog is on for this process (WATCHDOG_PID, when set, names us).
  if (under_systemd_ && sd_watchdog_enabled(0, &usec) > 0 && usec > 0) {
    interval_ns_ = static_cast<std::int64_t>(usec) * 1000 / 2;
  }
}

NotifyStatus SystemdNotifier::send(const char* message) {
  if (!under_systemd_) return NotifyStatus::kNotUnderSystemd;
  const int r = sd_notify(0, message);
  if (r > 0) return NotifyStatus::kSent;
  return r == 0 ? NotifyStatus::kNotUnderSystemd : NotifyStatus::kFailed;
}

NotifyStatus SystemdNotifier::ready() {
  return send("READY=1");
}
NotifyStatus SystemdNotifier::stopping() {
  return send("STOPPING=1");
}

NotifyStatus SystemdNotifier::status(std::string_view text) {
  if (!under_systemd_) return NotifyStatus::kNotUnderSystemd;
  std::string msg = "STATUS=";
  // One line: a newline would end the assignment early and start a bogus one.
  for (const char c : text) msg += (c == '\n' || c == '\r') ? ' ' : c;
  return send(msg.c_str());
}

NotifyStatus SystemdNotifier::poll(std::int64_t now_ns) {
  if (!under_systemd_) return NotifyStatus::kNotUnderSystemd;
  if (interval_ns_ == 0) return NotifyStatus::kNotDue;
  if (pinged_ && now_ns - last_ping_ns_ < interval_ns_) return NotifyStatus::kNotDue;
  if (heartbeat_ != nullptr &&
      !heartbeat_->fresh(now_ns, options_.heartbeat_max_age_ms * 1'000'000)) {
    ++withheld_;
    return NotifyStatus::kHeartbeatStale;
  }
  const NotifyStatus s = send("WATCHDOG=1");
  if (s == NotifyStatus::kSent) {
    ++pings_;
    pinged_ = true;
    last_ping_ns_ = now_ns;
  }
  return s;
}

}  // namespace incline::rt
