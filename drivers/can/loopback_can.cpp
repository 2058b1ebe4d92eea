#include "drivers/can/loopback_can.h"

#include <utility>

namespace incline::drivers::can {
namespace {

// splitmix64: small, fast, good enough for fault injection, and deterministic per seed.
std::uint64_t next_random(std::uint64_t& state) noexcept {
  std::uint64_t z = (state += 0x9E3779B97F4A7C15ULL);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

// Uniform in [0, 1).
double next_unit(std::uint64_t& state) noexcept {
  return static_cast<double>(next_random(state) >> 11) * 0x1.0p-53;
}

}  // namespace

LoopbackCanEndpoint::LoopbackCanEndpoint(LoopbackCanPair& pair, int side, std::string name)
    : pair_(pair), side_(side), name_(std::move(name)), rng_(0) {}

bool LoopbackCanEndpoint::bus_off_now() noexcept {
  if (pair_.bus_off_[side_].load(std::memory_order_relaxed) && !latched_bus_off_) {
    latched_bus_off_ = true;
    ++counters_.bus_off_events;
    ++counters_.error_frames;
  }
  return latched_bus_off_;
}

CanResult LoopbackCanEndpoint::send(const Frame& frame, std::int64_t now_ns) noexcept {
  if (bus_off_now()) {
    ++counters_.tx_refused;
    return CanResult::kBusOff;
  }
  auto& link = pair_.link_[side_];  // a sends on link 0 (a→b), b on link 1 (b→a)
  link.stats.sent.fetch_add(1, std::memory_order_relaxed);
  ++counters_.tx_frames;

  // The frame left our controller; what the "wire" does to it is the link's business and is
  // invisible to the sender (as on a real bus, where a lost frame is not reported back).
  const int peer = 1 - side_;
  const bool lost_to_peer = pair_.bus_off_[peer].load(std::memory_order_relaxed);
  bool drop = link.faults.silent.load(std::memory_order_relaxed) || lost_to_peer;
  if (!drop) {
    std::uint32_t n = link.faults.drop_next.load(std::memory_order_relaxed);
    while (n > 0 && !link.faults.drop_next.compare_exchange_weak(n, n - 1)) {
    }
    drop = n > 0;
  }
  if (!drop) {
    const double p = link.faults.drop_probability.load(std::memory_order_relaxed);
    drop = p > 0.0 && next_unit(rng_) < p;
  }
  if (drop) {
    link.stats.dropped.fetch_add(1, std::memory_order_relaxed);
    return CanResult::kOk;
  }

  LoopbackCanEndpoint::Slot slot{frame, now_ns};
  const double pc = link.faults.corrupt_probability.load(std::memory_order_relaxed);
  if (pc > 0.0 && next_unit(rng_) < pc) {
    const std::uint8_t len = slot.frame.len > 8 ? 8 : slot.frame.len;
    if (len == 0) {
      slot.frame.len = static_cast<std::uint8_t>(1 + next_random(rng_) % 8);
    } else {
      const auto bit = static_cast<unsigned>(next_random(rng_) % (8U * len));
      slot.frame.data[bit / 8] =
          static_cast<std::uint8_t>(slot.frame.data[bit / 8] ^ (1U << (bit % 8)));
    }
    link.stats.corrupted.fetch_add(1, std::memory_order_relaxed);
  }
  const std::int64_t delay = link.faults.delay_ns.load(std::memory_order_relaxed);
  if (delay > 0) {
    slot.release_ns = now_ns + delay;
    link.stats.delayed.fetch_add(1, std::memory_order_relaxed);
  }
  if (!link.ring.try_push(slot)) {
    --counters_.tx_frames;
    ++counters_.tx_full;
    return CanResult::kTxFull;
  }
  return CanResult::kOk;
}

CanResult LoopbackCanEndpoint::receive(Frame& out, std::int64_t now_ns) noexcept {
  auto& link = pair_.link_[1 - side_];  // a receives on link 1 (b→a)
  if (bus_off_now()) {
    // A bus-off controller hears nothing: whatever was in flight is lost.
    Slot discard;
    while (link.ring.try_pop(discard)) {
    }
    has_pending_ = false;
    return CanResult::kBusOff;
  }
  if (!has_pending_) {
    if (!link.ring.try_pop(pending_)) return CanResult::kEmpty;
    has_pending_ = true;
  }
  if (pending_.release_ns > now_ns) return CanResult::kEmpty;
  out = pending_.frame;
  has_pending_ = false;
  ++counters_.rx_frames;
  return CanResult::kOk;
}

CanState LoopbackCanEndpoint::state() const noexcept {
  return latched_bus_off_ || pair_.bus_off_[side_].load(std::memory_order_relaxed)
             ? CanState::kBusOff
             : CanState::kActive;
}

CanResult LoopbackCanEndpoint::reopen(std::int64_t /*now_ns*/) noexcept {
  ++counters_.reopen_attempts;
  if (pair_.bus_off_[side_].load(std::memory_order_relaxed)) {
    latched_bus_off_ = true;
    ++counters_.reopen_failures;
    return CanResult::kBusOff;
  }
  latched_bus_off_ = false;
  return CanResult::kOk;
}

LoopbackCanPair::LoopbackCanPair(const Options& options)
    : link_{Link(options.queue_capacity), Link(options.queue_capacity)},
      a_(*this, 0, "loopback-a"),
      b_(*this, 1, "loopback-b") {
  a_.rng_ = options.seed * 2 + 1;
  b_.rng_ = options.seed * 2 + 2;
}

}  // namespace incline::drivers::can
