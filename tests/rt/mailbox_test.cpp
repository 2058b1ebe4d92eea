#include "rt/mailbox.h"

#include <array>
#include <atomic>
#include <cstdint>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "rt/thread.h"

namespace incline::rt {
namespace {

TEST(Mailbox, NothingNewBeforeTheFirstPublish) {
  Mailbox<int> box(42);
  EXPECT_FALSE(box.fetch());
  EXPECT_EQ(box.read_buffer(), 42);  // the prototype
}

TEST(Mailbox, FetchReturnsEachPublishOnce) {
  Mailbox<int> box(0);
  box.write_buffer() = 1;
  box.publish();
  EXPECT_TRUE(box.fetch());
  EXPECT_EQ(box.read_buffer(), 1);
  EXPECT_FALSE(box.fetch());
  EXPECT_EQ(box.read_buffer(), 1);  // still the last value
}

TEST(Mailbox, ReaderGetsTheNewestOfSeveralPublishes) {
  Mailbox<int> box(0);
  for (int i = 1; i <= 5; ++i) {
    box.write_buffer() = i;
    box.publish();
  }
  EXPECT_TRUE(box.fetch());
  EXPECT_EQ(box.read_buffer(), 5);
  EXPECT_FALSE(box.fetch());
}

TEST(Mailbox, WriterNeverGetsTheReadersSlot) {
  Mailbox<int> box(0);
  box.write_buffer() = 1;
  box.publish();
  ASSERT_TRUE(box.fetch());
  const int* reading = &box.read_buffer();
  for (int i = 2; i < 10; ++i) {
    EXPECT_NE(&box.write_buffer(), reading);
    box.write_buffer() = i;
    box.publish();
  }
  EXPECT_EQ(*reading, 1);  // untouched while the reader holds it
}

TEST(Mailbox, PreallocatedPrototypeIsCopiedToEverySlot) {
  Mailbox<std::vector<int>> box(std::vector<int>(1000, 7));
  EXPECT_EQ(box.write_buffer().size(), 1000u);
  EXPECT_EQ(box.read_buffer().size(), 1000u);
  box.publish();
  EXPECT_TRUE(box.fetch());
  EXPECT_EQ(box.write_buffer().size(), 1000u);
}

// A large value whose every field carries the same sequence number: a torn read (part of one
// publish, part of another) shows as fields that disagree.
struct Big {
  std::array<std::uint64_t, 1024> fields{};
};

TEST(Mailbox, ConcurrentStressNeverTearsAndNeverGoesBackwards) {
  Mailbox<Big> box;
  const std::uint64_t n = sanitizer_build() ? 20'000 : 200'000;
  std::thread writer([&] {
    for (std::uint64_t seq = 1; seq <= n; ++seq) {
      Big& b = box.write_buffer();
      for (auto& f : b.fields) f = seq;
      box.publish();
    }
  });
  std::uint64_t last = 0;
  std::uint64_t fetches = 0;
  std::uint64_t torn = 0;
  std::uint64_t backwards = 0;
  while (last < n) {
    if (!box.fetch()) {
      std::this_thread::yield();
      continue;
    }
    ++fetches;
    const Big& b = box.read_buffer();
    const std::uint64_t seq = b.fields[0];
    for (const auto f : b.fields) {
      if (f != seq) {
        ++torn;
        break;
      }
    }
    if (seq <= last) ++backwards;
    last = seq;
  }
  writer.join();
  EXPECT_EQ(torn, 0u);
  EXPECT_EQ(backwards, 0u);
  EXPECT_EQ(last, n);  // the final value always arrives
  EXPECT_GT(fetches, 0u);
  EXPECT_FALSE(box.fetch());
}

}  // namespace
}  // namespace incline::rt
