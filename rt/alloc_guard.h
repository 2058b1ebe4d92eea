#pragma once
// Allocation guard: counts heap allocations (and frees) made on the threads attached to a
// counter, so a test or a run report can prove the control thread allocates nothing after
// start-up.
//
// The counting hook lives in a separate object library, `incline_rt_alloc_hook`, which an
// executable must link for counts to move (the `incline` binary and the rt tests do):
//  - normal builds replace the global operator new/delete family (every C++ allocation:
//    new, containers, std::function, std::string; plain malloc() from C code is not seen);
//  - sanitizer builds (ASan, TSan), whose runtimes own operator new, install the
//    sanitizer allocator's malloc/free hooks instead (every allocation, malloc included).
// AllocCounter::hook_installed() tells whether the hook is linked, so a check cannot pass
// vacuously in a binary that lacks it.
//
//   rt::AllocCounter allocs;
//   allocs.attach_current_thread();     // from now on this thread's allocations count
//   ... warm cycle ...
//   rt::AllocCounter::detach_current_thread();
//   EXPECT_EQ(allocs.allocations(), 0u);

#include <atomic>
#include <cstdint>
#include <utility>

namespace incline::rt {

class AllocCounter {
 public:
  AllocCounter() = default;
  AllocCounter(const AllocCounter&) = delete;
  AllocCounter& operator=(const AllocCounter&) = delete;
  /// The counter must outlive the attachment: detach threads before destroying it.
  ~AllocCounter() = default;

  /// From now on, allocations on the calling thread count into this counter (a thread counts
  /// into at most one counter; attaching replaces the previous one). Real-time safe.
  void attach_current_thread() noexcept;
  /// The calling thread stops counting. Real-time safe.
  static void detach_current_thread() noexcept;
  /// The counter the calling thread counts into, or nullptr. Real-time safe.
  [[nodiscard]] static AllocCounter* current() noexcept;

  /// Readable from any thread. Real-time safe.
  [[nodiscard]] std::uint64_t allocations() const noexcept {
    return allocations_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint64_t frees() const noexcept {
    return frees_.load(std::memory_order_relaxed);
  }
  void reset() noexcept {
    allocations_.store(0, std::memory_order_relaxed);
    frees_.store(0, std::memory_order_relaxed);
  }

  /// True when this binary links incline_rt_alloc_hook, i.e. counts can move.
  [[nodiscard]] static bool hook_installed() noexcept;

  /// Called by the hook on every allocation/free of the current thread. Real-time safe.
  static void note_allocation() noexcept;
  static void note_free() noexcept;

 private:
  // Only the attached thread writes; relaxed add keeps readers on other threads race-free.
  std::atomic<std::uint64_t> allocations_{0};
  std::atomic<std::uint64_t> frees_{0};
};

/// Counts the calling thread's allocations for the lifetime of the scope (restoring the
/// previous attachment afterwards). Real-time safe.
class AllocScope {
 public:
  explicit AllocScope(AllocCounter& counter) noexcept : previous_(AllocCounter::current()) {
    counter.attach_current_thread();
  }
  ~AllocScope();
  AllocScope(const AllocScope&) = delete;
  AllocScope& operator=(const AllocScope&) = delete;

 private:
  AllocCounter* previous_;
};

/// Runs `f` on the calling thread and returns how many heap allocations it made (counted only
/// when the hook is linked: AllocCounter::hook_installed()). Real-time safe if `f` is.
template <class F>
std::uint64_t allocations_in(F&& f) {
  AllocCounter counter;
  {
    AllocScope scope(counter);
    std::forward<F>(f)();
  }
  return counter.allocations();
}

}  // namespace incline::rt
