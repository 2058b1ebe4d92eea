#include "rt/thread.h"

#include <cerrno>
#include <condition_variable>
#include <cstring>
#include <mutex>
#include <utility>

#include <alloca.h>
#include <pthread.h>
#include <sched.h>
#include <sys/mman.h>

#include "rt/sanitizer.h"

namespace incline::rt {

bool sanitizer_build() noexcept {
#if defined(INCLINE_RT_SANITIZER)
  return true;
#else
  return false;
#endif
}

bool RtSetupResult::all_granted() const noexcept {
  return (!fifo_requested || fifo_granted) && (!affinity_requested || affinity_granted) &&
         (!lock_requested || memory_locked || lock_skipped_sanitizer);
}

std::string RtSetupResult::not_granted() const {
  std::string out;
  const auto add = [&out](const std::string& what, int err) {
    if (!out.empty()) out += ", ";
    out += what;
    if (err != 0) {
      out += " (";
      out += std::strerror(err);  // NOLINT(concurrency-mt-unsafe): start-up, one thread
      out += ")";
    }
  };
  if (fifo_requested && !fifo_granted) {
    add("SCHED_FIFO priority " + std::to_string(fifo_priority), fifo_errno);
  }
  if (affinity_requested && !affinity_granted) {
    add("CPU affinity to CPU " + std::to_string(cpu), affinity_errno);
  }
  if (lock_requested && !memory_locked && !lock_skipped_sanitizer) add("mlockall", lock_errno);
  return out;
}

void prefault_stack(std::size_t bytes) noexcept {
  if (bytes == 0) return;
  // alloca moves the stack pointer down by `bytes`; touching one byte per page maps them.
  auto* p = static_cast<volatile unsigned char*>(alloca(bytes));
  constexpr std::size_t kPage = 4096;
  for (std::size_t i = 0; i < bytes; i += kPage) p[i] = 0;
  p[bytes - 1] = 0;
}

RtSetupResult setup_current_thread(const RtThreadOptions& options, std::FILE* warn_to) {
  RtSetupResult r;
  r.fifo_priority = options.fifo_priority;
  r.cpu = options.cpu;
  const pthread_t self = pthread_self();
  if (!options.name.empty()) {
    (void)pthread_setname_np(self, options.name.substr(0, 15).c_str());
  }

  if (options.cpu >= 0) {
    r.affinity_requested = true;
    if (options.cpu >= CPU_SETSIZE) {
      r.affinity_errno = EINVAL;
    } else {
      cpu_set_t set;
      CPU_ZERO(&set);
      CPU_SET(static_cast<std::size_t>(options.cpu), &set);
      r.affinity_errno = pthread_setaffinity_np(self, sizeof(set), &set);
      r.affinity_granted = r.affinity_errno == 0;
    }
  }

  if (options.lock_memory) {
    r.lock_requested = true;
    if (sanitizer_build()) {
      r.lock_skipped_sanitizer = true;
    } else if (mlockall(MCL_CURRENT | MCL_FUTURE) == 0) {
      r.memory_locked = true;
    } else {
      r.lock_errno = errno;
    }
  }

  prefault_stack(options.prefault_stack_bytes);
  r.stack_prefaulted_bytes = options.prefault_stack_bytes;

  if (options.fifo_priority != 0) {
    r.fifo_requested = true;
    const int lo = sched_get_priority_min(SCHED_FIFO);
    const int hi = sched_get_priority_max(SCHED_FIFO);
    if (options.fifo_priority < lo || options.fifo_priority > hi) {
      r.fifo_errno = EINVAL;
    } else {
      sched_param param{};
      param.sched_priority = options.fifo_priority;
      r.fifo_errno = pthread_setschedparam(self, SCHED_FIFO, &param);
      r.fifo_granted = r.fifo_errno == 0;
    }
  }

  if (options.warn && warn_to != nullptr && !r.all_granted()) {
    const std::string what = r.not_granted();
    (void)std::fprintf(
        warn_to, "incline: real-time set-up of thread '%s' not granted: %s; running without it\n",
        options.name.c_str(), what.c_str());
  }
  return r;
}

struct RtThread::Shared {
  std::mutex mutex;
  std::condition_variable cv;
  bool ready = false;
  RtSetupResult result;
};

RtThread::RtThread(RtThreadOptions options, std::function<void()> body)
    : shared_(std::make_unique<Shared>()) {
  thread_ = std::thread([s = shared_.get(), opts = std::move(options), f = std::move(body)] {
    RtSetupResult r = setup_current_thread(opts);
    {
      const std::lock_guard<std::mutex> lock(s->mutex);
      s->result = r;
      s->ready = true;
    }
    s->cv.notify_all();
    f();
  });
}

RtThread::~RtThread() {
  join();
}

void RtThread::join() {
  if (thread_.joinable()) thread_.join();
}

const RtSetupResult& RtThread::setup() const {
  std::unique_lock<std::mutex> lock(shared_->mutex);
  shared_->cv.wait(lock, [this] { return shared_->ready; });
  return shared_->result;
}

}  // namespace incline::rt
