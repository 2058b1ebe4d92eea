#pragma once
// Hand-off of depth clouds from the thread that reads the camera (or the control thread) to the
// map/plan thread that inserts them into the octree. A fixed pool of frames, each with room for
// max_points points, circulates through two rt::SpscQueue of slot indices: free slots go to the
// producer, filled slots to the mapper, and back. The producer writes straight into a slot, so
// nothing is copied or allocated per frame. When the mapper is behind and no slot is free, the
// producer's frame is dropped and counted, never waited for.

#include <Eigen/Geometry>

#include <atomic>
#include <cstdint>
#include <memory>
#include <span>

#include "maps/octree/octree_map.h"
#include "rt/spsc_queue.h"

namespace incline::maps {

/// One depth cloud with the pose of its sensor. Lives in a CloudQueue slot.
struct CloudFrame {
  std::uint64_t sequence = 0;        ///< producer's frame counter
  double stamp_s = 0.0;              ///< capture time
  Eigen::Isometry3f sensor_in_map = Eigen::Isometry3f::Identity();
  std::uint32_t count = 0;           ///< points used in `points`
  std::span<CloudPoint> points;      ///< the slot's buffer (capacity = max_points)

  [[nodiscard]] std::span<const CloudPoint> cloud() const noexcept {
    return points.first(count);
  }
};

struct CloudQueueOptions {
  std::uint32_t slots = 4;             ///< frames in flight (producer + queue + mapper)
  std::uint32_t max_points = 320 * 240;
};

class CloudQueue {
 public:
  /// Allocates every slot. Not real-time safe.
  explicit CloudQueue(const CloudQueueOptions& options = {});
  CloudQueue(const CloudQueue&) = delete;
  CloudQueue& operator=(const CloudQueue&) = delete;

  // --- producer side (one thread) ---
  /// A free slot to fill, or nullptr when every slot is in use (the mapper is behind): the
  /// frame is then dropped and counted. Real-time safe, wait-free.
  CloudFrame* try_acquire() noexcept;
  /// Hands a filled slot (from try_acquire) to the mapper. Real-time safe, wait-free.
  void publish(CloudFrame* frame) noexcept;

  // --- consumer side (the map/plan thread) ---
  /// The oldest published frame, or nullptr. Real-time safe, wait-free.
  CloudFrame* try_pop() noexcept;
  /// Returns a popped frame's slot to the producer. Real-time safe, wait-free.
  void release(CloudFrame* frame) noexcept;

  /// Frames the producer could not hand over because no slot was free. Any thread.
  [[nodiscard]] std::uint64_t dropped() const noexcept {
    return dropped_.load(std::memory_order_relaxed);
  }
  [[nodiscard]] std::uint32_t max_points() const noexcept { return options_.max_points; }
  [[nodiscard]] std::uint32_t slots() const noexcept { return options_.slots; }

 private:
  std::uint32_t slot_of(const CloudFrame* f) const noexcept {
    return static_cast<std::uint32_t>(f - frames_.get());
  }

  CloudQueueOptions options_;
  std::unique_ptr<CloudPoint[]> storage_;
  std::unique_ptr<CloudFrame[]> frames_;
  rt::SpscQueue<std::uint32_t> free_;    // mapper -> producer
  rt::SpscQueue<std::uint32_t> filled_;  // producer -> mapper
  std::atomic<std::uint64_t> dropped_{0};
};

}  // namespace incline::maps
