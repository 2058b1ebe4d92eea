#include "core/app/cli_util.h"

#include <utility>

#include <unistd.h>

namespace incline::core::app {

bool stdout_is_tty() noexcept {
  return isatty(STDOUT_FILENO) == 1;
}

Progress::Progress(std::string label, double total)
    : label_(std::move(label)),
      total_(total),
      enabled_(stdout_is_tty()),
      start_(std::chrono::steady_clock::now()),
      last_(start_) {}

void Progress::update(double done) {
  if (!enabled_) return;
  const auto now = std::chrono::steady_clock::now();
  if (now - last_ < std::chrono::milliseconds(100)) return;
  last_ = now;
  const double elapsed = std::chrono::duration<double>(now - start_).count();
  const double pct = total_ > 0.0 ? 100.0 * done / total_ : 0.0;
  std::fprintf(stderr, "\r%s: %5.1f %% (%.0f/%.0f, %.1f s)", label_.c_str(), pct, done, total_,
               elapsed);
  std::fflush(stderr);
}

void Progress::finish() {
  if (enabled_) std::fprintf(stderr, "\n");
}

}  // namespace incline::core::app
