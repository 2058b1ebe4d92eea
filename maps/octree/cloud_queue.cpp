#include "maps/octree/cloud_queue.h"

#include <stdexcept>

namespace incline::maps {

CloudQueue::CloudQueue(const CloudQueueOptions& options)
    : options_(options),
      storage_(std::make_unique<CloudPoint[]>(static_cast<std::size_t>(options.slots) *
                                              options.max_points)),
      frames_(std::make_unique<CloudFrame[]>(options.slots)),
      free_(options.slots),
      filled_(options.slots) {
  if (options.slots < 2 || options.max_points == 0) {
    throw std::invalid_argument("CloudQueueOptions: slots >= 2 and max_points >= 1");
  }
  for (std::uint32_t i = 0; i < options.slots; ++i) {
    frames_[i].points = std::span<CloudPoint>(
        storage_.get() + static_cast<std::size_t>(i) * options.max_points, options.max_points);
    free_.try_push(std::uint32_t{i});
  }
}

CloudFrame* CloudQueue::try_acquire() noexcept {
  std::uint32_t slot = 0;
  if (!free_.try_pop(slot)) {
    dropped_.fetch_add(1, std::memory_order_relaxed);
    return nullptr;
  }
  CloudFrame* f = &frames_[slot];
  f->count = 0;
  return f;
}

void CloudQueue::publish(CloudFrame* frame) noexcept {
  // Cannot fail: there are as many queue places as slots.
  filled_.try_push(slot_of(frame));
}

CloudFrame* CloudQueue::try_pop() noexcept {
  std::uint32_t slot = 0;
  if (!filled_.try_pop(slot)) return nullptr;
  return &frames_[slot];
}

void CloudQueue::release(CloudFrame* frame) noexcept { free_.try_push(slot_of(frame)); }

}  // namespace incline::maps
