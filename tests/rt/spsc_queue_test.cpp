#include "rt/spsc_queue.h"

#include <cstdint>
#include <memory>
#include <string>
#include <thread>

#include <gtest/gtest.h>

#include "rt/thread.h"

namespace incline::rt {
namespace {

TEST(SpscQueue, CapacityIsRoundedUpToAPowerOfTwo) {
  EXPECT_EQ(SpscQueue<int>(1).capacity(), 1u);
  EXPECT_EQ(SpscQueue<int>(2).capacity(), 2u);
  EXPECT_EQ(SpscQueue<int>(5).capacity(), 8u);
  EXPECT_EQ(SpscQueue<int>(8).capacity(), 8u);
  EXPECT_EQ(SpscQueue<int>(9).capacity(), 16u);
}

TEST(SpscQueue, EmptyQueuePopsNothing) {
  SpscQueue<int> q(4);
  int v = -1;
  EXPECT_FALSE(q.try_pop(v));
  EXPECT_EQ(v, -1);
  EXPECT_FALSE(q.try_pop().has_value());
  EXPECT_EQ(q.size_approx(), 0u);
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(SpscQueue, FullQueueDropsAndCountsWithoutOverwriting) {
  SpscQueue<int> q(4);
  for (int i = 0; i < 4; ++i) EXPECT_TRUE(q.try_push(i)) << i;  // exactly capacity fits
  EXPECT_EQ(q.size_approx(), 4u);
  EXPECT_EQ(q.dropped(), 0u);
  EXPECT_FALSE(q.try_push(100));
  EXPECT_FALSE(q.try_push(101));
  EXPECT_EQ(q.dropped(), 2u);
  for (int i = 0; i < 4; ++i) EXPECT_EQ(q.try_pop(), i);  // the dropped ones never got in
  EXPECT_FALSE(q.try_pop().has_value());
  // After one pop there is room for exactly one more.
  EXPECT_TRUE(q.try_push(7));
  EXPECT_EQ(q.try_pop(), 7);
}

TEST(SpscQueue, WrapsAroundKeepingFifoOrder) {
  SpscQueue<std::uint64_t> q(4);
  std::uint64_t next_in = 0;
  std::uint64_t next_out = 0;
  // Vary the fill level so head and tail cross the end of the ring at every offset.
  for (int round = 0; round < 1000; ++round) {
    const int n = 1 + round % 4;
    for (int i = 0; i < n; ++i) ASSERT_TRUE(q.try_push(next_in++));
    ASSERT_EQ(q.size_approx(), static_cast<std::size_t>(n));
    for (int i = 0; i < n; ++i) {
      std::uint64_t v = 0;
      ASSERT_TRUE(q.try_pop(v));
      ASSERT_EQ(v, next_out++);
    }
  }
  EXPECT_EQ(next_in, next_out);
  EXPECT_EQ(q.dropped(), 0u);
}

TEST(SpscQueue, CapacityOneAlternates) {
  SpscQueue<int> q(1);
  for (int i = 0; i < 10; ++i) {
    ASSERT_TRUE(q.try_push(i));
    ASSERT_FALSE(q.try_push(-1));
    ASSERT_EQ(q.try_pop(), i);
  }
  EXPECT_EQ(q.dropped(), 10u);
}

TEST(SpscQueue, MoveOnlyAndOwningElements) {
  SpscQueue<std::unique_ptr<int>> q(2);
  EXPECT_TRUE(q.try_push(std::make_unique<int>(3)));
  auto p = q.try_pop();
  ASSERT_TRUE(p.has_value());
  EXPECT_EQ(**p, 3);

  SpscQueue<std::string> s(2);
  const std::string long_text(100, 'x');
  EXPECT_TRUE(s.try_push(long_text));  // copy form
  EXPECT_EQ(s.try_pop(), long_text);
}

std::uint64_t stress_items() {
  return sanitizer_build() ? 100'000 : 500'000;
}

// The producer retries on full: every item must arrive exactly once, in order, and the drop
// counter must equal the number of refused pushes.
TEST(SpscQueue, TwoThreadStressLosesNothingWhenTheProducerRetries) {
  SpscQueue<std::uint64_t> q(64);
  const std::uint64_t n = stress_items();
  std::uint64_t refused = 0;
  std::thread producer([&] {
    for (std::uint64_t i = 0; i < n; ++i) {
      while (!q.try_push(i)) {
        ++refused;
        std::this_thread::yield();  // the machine may have fewer free cores than threads
      }
    }
  });
  std::uint64_t expected = 0;
  bool in_order = true;
  while (expected < n) {
    std::uint64_t v = 0;
    if (!q.try_pop(v)) {
      std::this_thread::yield();
      continue;
    }
    if (v != expected) in_order = false;
    ++expected;
  }
  producer.join();
  EXPECT_TRUE(in_order);
  EXPECT_EQ(q.dropped(), refused);
  EXPECT_FALSE(q.try_pop().has_value());
}

// The producer never retries: what arrives is an increasing subsequence, and received plus
// dropped accounts for every push.
TEST(SpscQueue, TwoThreadStressDropsAreCountedExactly) {
  SpscQueue<std::uint64_t> q(16);
  const std::uint64_t n = stress_items();
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (std::uint64_t i = 1; i <= n; ++i) (void)q.try_push(i);
    done.store(true, std::memory_order_release);
  });
  std::uint64_t received = 0;
  std::uint64_t last = 0;
  bool increasing = true;
  for (;;) {
    std::uint64_t v = 0;
    if (q.try_pop(v)) {
      if (v <= last) increasing = false;
      last = v;
      ++received;
    } else if (!done.load(std::memory_order_acquire)) {
      std::this_thread::yield();
    } else {
      while (q.try_pop(v)) {
        if (v <= last) increasing = false;
        last = v;
        ++received;
      }
      break;
    }
  }
  producer.join();
  EXPECT_TRUE(increasing);
  EXPECT_EQ(received + q.dropped(), n);
  EXPECT_GT(received, 0u);
}

}  // namespace
}  // namespace incline::rt
