#pragma once
// Fixed-capacity pool of preallocated objects. All objects are constructed once, at init, from
// a prototype (e.g. a scan buffer with its arrays already sized); acquire() hands out a free
// one and release() takes it back. Objects are reused, not destroyed: an acquired object holds
// whatever its last user left in it.
//
// The free list is a lock-free stack of indices with a version tag (no ABA), so any thread may
// acquire and any thread may release: the control thread can fill a buffer from the pool, pass
// the pointer through an SpscQueue and let the map thread give it back.

#include <atomic>
#include <cassert>
#include <cstddef>
#include <cstdint>
#include <limits>
#include <memory>
#include <vector>

namespace incline::rt {

template <class T>
class Pool {
 public:
  /// Constructs `capacity` copies of `proto`. Not real-time safe.
  explicit Pool(std::size_t capacity, const T& proto = T{})
      : objects_(clamp_capacity(capacity), proto),
        next_(std::make_unique<std::atomic<std::uint32_t>[]>(objects_.size())) {
    static_assert(std::atomic<std::uint64_t>::is_always_lock_free);
    capacity = objects_.size();
    for (std::size_t i = 0; i < capacity; ++i) {
      next_[i].store(i + 1 < capacity ? static_cast<std::uint32_t>(i + 1) : kNil,
                     std::memory_order_relaxed);
    }
    head_.store(pack(capacity > 0 ? 0 : kNil, 0), std::memory_order_release);
    free_.store(capacity, std::memory_order_relaxed);
  }

  Pool(const Pool&) = delete;
  Pool& operator=(const Pool&) = delete;

  /// A free object, or nullptr when all are in use (counted in exhausted()). Real-time safe,
  /// lock-free; any thread.
  [[nodiscard]] T* acquire() noexcept {
    auto head = head_.load(std::memory_order_acquire);
    for (;;) {
      const auto index = index_of(head);
      if (index == kNil) {
        exhausted_.fetch_add(1, std::memory_order_relaxed);
        return nullptr;
      }
      // If `index` was taken and given back meanwhile, the tag differs and the CAS fails.
      const auto next = next_[index].load(std::memory_order_relaxed);
      if (head_.compare_exchange_weak(head, pack(next, tag_of(head) + 1), std::memory_order_acq_rel,
                                      std::memory_order_acquire)) {
        free_.fetch_sub(1, std::memory_order_relaxed);
        return &objects_[index];
      }
    }
  }

  /// Gives back an object obtained from acquire() on this pool (any thread). Real-time safe,
  /// lock-free. Releasing a foreign pointer or the same object twice is a bug (asserted in
  /// debug builds).
  void release(T* object) noexcept {
    assert(owns(object));
    const auto index = static_cast<std::uint32_t>(object - objects_.data());
    auto head = head_.load(std::memory_order_relaxed);
    for (;;) {
      next_[index].store(index_of(head), std::memory_order_relaxed);
      if (head_.compare_exchange_weak(head, pack(index, tag_of(head) + 1),
                                      std::memory_order_acq_rel, std::memory_order_relaxed)) {
        free_.fetch_add(1, std::memory_order_relaxed);
        return;
      }
    }
  }

  /// True when `object` points at one of this pool's objects. Real-time safe.
  [[nodiscard]] bool owns(const T* object) const noexcept {
    return !objects_.empty() && object >= objects_.data() &&
           object < objects_.data() + objects_.size();
  }
  /// Index of an owned object (0..capacity-1), e.g. to pass it through a queue. Real-time safe.
  [[nodiscard]] std::size_t index_of_object(const T* object) const noexcept {
    return static_cast<std::size_t>(object - objects_.data());
  }
  [[nodiscard]] std::size_t capacity() const noexcept { return objects_.size(); }
  /// Free objects (exact when no acquire/release is running). Real-time safe.
  [[nodiscard]] std::size_t available() const noexcept {
    return free_.load(std::memory_order_relaxed);
  }
  /// acquire() calls that found the pool empty. Real-time safe.
  [[nodiscard]] std::uint64_t exhausted() const noexcept {
    return exhausted_.load(std::memory_order_relaxed);
  }

 private:
  static constexpr std::uint32_t kNil = std::numeric_limits<std::uint32_t>::max();
  static constexpr std::size_t clamp_capacity(std::size_t n) noexcept {
    return n < kNil ? n : kNil - 1;  // indices are 32-bit, kNil marks the end
  }
  static constexpr std::uint64_t pack(std::uint32_t index, std::uint32_t tag) noexcept {
    return (std::uint64_t{tag} << 32) | index;
  }
  static constexpr std::uint32_t index_of(std::uint64_t v) noexcept {
    return static_cast<std::uint32_t>(v);
  }
  static constexpr std::uint32_t tag_of(std::uint64_t v) noexcept {
    return static_cast<std::uint32_t>(v >> 32);
  }

  std::vector<T> objects_;
  std::unique_ptr<std::atomic<std::uint32_t>[]> next_;
  alignas(64) std::atomic<std::uint64_t> head_{0};
  alignas(64) std::atomic<std::size_t> free_{0};
  std::atomic<std::uint64_t> exhausted_{0};
};

}  // namespace incline::rt
