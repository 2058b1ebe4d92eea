#include "rt/pool.h"

#include <atomic>
#include <set>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "rt/spsc_queue.h"
#include "rt/thread.h"

namespace incline::rt {
namespace {

struct Buffer {
  std::vector<float> data;
  int owner = -1;
};

TEST(Pool, HandsOutEachObjectOnceThenReportsExhaustion) {
  Pool<int> pool(3, 9);
  EXPECT_EQ(pool.capacity(), 3u);
  EXPECT_EQ(pool.available(), 3u);
  std::set<int*> seen;
  for (int i = 0; i < 3; ++i) {
    int* p = pool.acquire();
    ASSERT_NE(p, nullptr);
    EXPECT_TRUE(pool.owns(p));
    EXPECT_EQ(*p, 9);  // copied from the prototype
    seen.insert(p);
  }
  EXPECT_EQ(seen.size(), 3u);
  EXPECT_EQ(pool.available(), 0u);
  EXPECT_EQ(pool.acquire(), nullptr);
  EXPECT_EQ(pool.exhausted(), 1u);
  pool.release(*seen.begin());
  EXPECT_EQ(pool.available(), 1u);
  EXPECT_EQ(pool.acquire(), *seen.begin());  // the one given back
  EXPECT_EQ(pool.exhausted(), 1u);
}

TEST(Pool, EmptyPoolIsAlwaysExhausted) {
  Pool<int> pool(0);
  EXPECT_EQ(pool.acquire(), nullptr);
  EXPECT_EQ(pool.exhausted(), 1u);
  int outside = 0;
  EXPECT_FALSE(pool.owns(&outside));
}

TEST(Pool, ObjectsArePreallocatedAndReusedNotRebuilt) {
  Buffer proto;
  proto.data.resize(1081);
  Pool<Buffer> pool(2, proto);
  Buffer* b = pool.acquire();
  ASSERT_NE(b, nullptr);
  EXPECT_EQ(b->data.size(), 1081u);
  b->owner = 5;
  const float* storage = b->data.data();
  pool.release(b);
  Buffer* again = pool.acquire();
  ASSERT_EQ(again, b);
  EXPECT_EQ(again->owner, 5);              // state is kept: the user resets what it needs
  EXPECT_EQ(again->data.data(), storage);  // same storage, no reallocation
  EXPECT_EQ(pool.index_of_object(again), pool.index_of_object(b));
  int outside = 0;
  Pool<int> other(1);
  EXPECT_FALSE(other.owns(&outside));
}

// Two threads hammer the pool; an object is never handed to two holders at once.
TEST(Pool, ConcurrentAcquireReleaseKeepsOwnershipExclusive) {
  Pool<Buffer> pool(4);
  const int rounds = sanitizer_build() ? 20'000 : 200'000;
  std::atomic<int> conflicts{0};
  auto worker = [&](int id) {
    for (int i = 0; i < rounds; ++i) {
      Buffer* b = pool.acquire();
      if (b == nullptr) continue;
      if (b->owner != -1) conflicts.fetch_add(1);
      b->owner = id;
      if (b->owner != id) conflicts.fetch_add(1);
      b->owner = -1;
      pool.release(b);
    }
  };
  std::thread t1(worker, 1);
  std::thread t2(worker, 2);
  worker(3);
  t1.join();
  t2.join();
  EXPECT_EQ(conflicts.load(), 0);
  EXPECT_EQ(pool.available(), 4u);
}

// The intended pattern: the producer fills pool objects and passes pointers through a queue;
// the consumer gives them back from its own thread.
TEST(Pool, CrossThreadHandOffThroughAQueue) {
  Pool<Buffer> pool(8, Buffer{std::vector<float>(16), -1});
  SpscQueue<Buffer*> queue(8);
  const int n = sanitizer_build() ? 20'000 : 100'000;
  std::atomic<int> bad{0};
  std::thread consumer([&] {
    int got = 0;
    while (got < n) {
      Buffer* b = nullptr;
      if (!queue.try_pop(b)) {
        std::this_thread::yield();
        continue;
      }
      if (b->owner != got || b->data[0] != static_cast<float>(got)) bad.fetch_add(1);
      ++got;
      pool.release(b);
    }
  });
  for (int i = 0; i < n;) {
    Buffer* b = pool.acquire();
    if (b == nullptr) {
      std::this_thread::yield();
      continue;
    }
    b->owner = i;
    b->data[0] = static_cast<float>(i);
    while (!queue.try_push(b)) std::this_thread::yield();
    ++i;
  }
  consumer.join();
  EXPECT_EQ(bad.load(), 0);
  EXPECT_EQ(pool.available(), 8u);
}

}  // namespace
}  // namespace incline::rt
