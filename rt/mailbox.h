#pragma once
// Latest-value mailbox (triple buffer) for large objects (maps, paths) between one writer and
// one reader. Three preallocated slots; the writer fills its back slot and swaps it with the
// middle; the reader swaps the middle with its front slot when something new is there.
// Neither side blocks and a reader never sees a half-written value.

#include <array>
#include <atomic>
#include <cstdint>

namespace incline::rt {

template <class T>
class Mailbox {
 public:
  /// Constructs the three slots from `proto` (e.g. a sized, preallocated map). Not real-time safe.
  explicit Mailbox(const T& proto = T{}) : slots_{proto, proto, proto} {}

  Mailbox(const Mailbox&) = delete;
  Mailbox& operator=(const Mailbox&) = delete;

  /// Writer side: the slot to fill for the next publish. Real-time safe.
  T& write_buffer() noexcept { return slots_[back_]; }
  /// Writer side: makes the write buffer the newest value. Real-time safe, wait-free.
  void publish() noexcept {
    const auto prev =
        middle_.exchange(static_cast<std::uint8_t>(back_ | kDirty), std::memory_order_acq_rel);
    back_ = prev & kIndex;
  }

  /// Reader side: moves to the newest value if one was published since the last call and
  /// returns true; false means "nothing new" (read_buffer() still holds the last value).
  /// Real-time safe, wait-free.
  bool fetch() noexcept {
    if ((middle_.load(std::memory_order_relaxed) & kDirty) == 0) return false;
    const auto prev = middle_.exchange(front_, std::memory_order_acq_rel);
    front_ = prev & kIndex;
    return true;
  }
  /// Reader side: the value most recently fetched. Real-time safe.
  const T& read_buffer() const noexcept { return slots_[front_]; }
  T& read_buffer_mut() noexcept { return slots_[front_]; }

 private:
  static constexpr std::uint8_t kIndex = 0x3;
  static constexpr std::uint8_t kDirty = 0x4;

  std::array<T, 3> slots_;
  std::uint8_t back_ = 0;                // writer-owned
  std::atomic<std::uint8_t> middle_{1};  // shared: index | dirty flag
  std::uint8_t front_ = 2;               // reader-owned
};

}  // namespace incline::rt
