#include "rt/clock.h"

#include <cerrno>

#include <time.h>

namespace incline::rt {

namespace {
constexpr std::int64_t kNsPerSec = 1'000'000'000;
}

std::int64_t MonotonicClock::read() noexcept {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::int64_t>(ts.tv_sec) * kNsPerSec + ts.tv_nsec;
}

std::int64_t MonotonicClock::sleep_until_ns(std::int64_t deadline_ns) noexcept {
  timespec ts{};
  ts.tv_sec = static_cast<time_t>(deadline_ns / kNsPerSec);
  ts.tv_nsec = static_cast<long>(deadline_ns % kNsPerSec);
  // clock_nanosleep returns the error number; EINTR (a signal) means sleep again, with the
  // same absolute deadline, so signals cannot shorten or lengthen the period.
  while (clock_nanosleep(CLOCK_MONOTONIC, TIMER_ABSTIME, &ts, nullptr) == EINTR) {
  }
  return read();
}

std::int64_t SimulatedClock::set_ns(std::int64_t t_ns) noexcept {
  auto cur = now_.load(std::memory_order_relaxed);
  while (t_ns > cur && !now_.compare_exchange_weak(cur, t_ns, std::memory_order_acq_rel,
                                                   std::memory_order_relaxed)) {
  }
  return t_ns > cur ? t_ns : cur;
}

std::int64_t SimulatedClock::advance_ns(std::int64_t dt_ns) noexcept {
  if (dt_ns <= 0) return now_ns();
  return now_.fetch_add(dt_ns, std::memory_order_acq_rel) + dt_ns;
}

std::int64_t SimulatedClock::sleep_until_ns(std::int64_t deadline_ns) noexcept {
  return set_ns(deadline_ns + wake_latency_ns_);
}

}  // namespace incline::rt
