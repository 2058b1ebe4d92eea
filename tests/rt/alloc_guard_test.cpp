#include "rt/alloc_guard.h"

#include <atomic>
#include <memory>
#include <new>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "rt/executive.h"
#include "rt/histogram.h"
#include "rt/mailbox.h"
#include "rt/pool.h"
#include "rt/spsc_queue.h"
#include "rt/synthetic_load.h"

namespace incline::rt {
namespace {

// Escapes a pointer so the compiler cannot elide an allocation.
std::atomic<void*> g_sink{nullptr};
void escape(void* p) {
  g_sink.store(p, std::memory_order_relaxed);
}

TEST(AllocGuard, HookIsLinked) {
  EXPECT_TRUE(AllocCounter::hook_installed());
}

TEST(AllocGuard, CatchesADeliberateAllocation) {
  AllocCounter allocs;
  allocs.attach_current_thread();
  auto* p = new int(5);
  escape(p);
  delete p;
  AllocCounter::detach_current_thread();
  EXPECT_EQ(allocs.allocations(), 1u);
  EXPECT_EQ(allocs.frees(), 1u);
}

TEST(AllocGuard, CountsContainersStringsAlignedAndNothrowForms) {
  AllocCounter allocs;
  {
    AllocScope scope(allocs);
    std::vector<int> v(100);
    escape(v.data());
    std::string s(200, 'x');
    escape(s.data());
    struct alignas(128) Wide {
      char c[128];
    };
    auto w = std::make_unique<Wide>();
    escape(w.get());
    auto* n = new (std::nothrow) int[4];
    escape(n);
    delete[] n;
  }
  EXPECT_EQ(allocs.allocations(), 4u);
  EXPECT_EQ(allocs.frees(), 4u);
}

TEST(AllocGuard, OnlyTheAttachedThreadCounts) {
  AllocCounter mine;
  std::atomic<int> step{0};
  std::thread other([&] {
    while (step.load() != 1) std::this_thread::yield();
    std::vector<int> v(1000);  // while the main thread is attached
    escape(v.data());
    step.store(2);
  });
  mine.attach_current_thread();
  step.store(1);
  while (step.load() != 2) std::this_thread::yield();
  AllocCounter::detach_current_thread();
  std::vector<int> untracked(10);  // detached: not counted
  escape(untracked.data());
  other.join();
  EXPECT_EQ(mine.allocations(), 0u);
}

TEST(AllocGuard, ScopesNestAndRestore) {
  AllocCounter outer;
  AllocCounter inner;
  AllocScope a(outer);
  {
    AllocScope b(inner);
    escape(new int(1));
    delete static_cast<int*>(g_sink.load());
  }
  escape(new int(2));
  delete static_cast<int*>(g_sink.load());
  EXPECT_EQ(inner.allocations(), 1u);
  EXPECT_EQ(outer.allocations(), 1u);
  EXPECT_EQ(AllocCounter::current(), &outer);
}

// Stages doing real work: the synthetic control cycle plus queue, mailbox, pool and histogram
// traffic the real stages will do.
struct RealWork {
  SyntheticLoad load{SyntheticLoadOptions{}};
  SpscQueue<std::vector<float>> scans{8};
  Mailbox<std::vector<float>> path{std::vector<float>(500, 0.0f)};
  Pool<std::vector<float>> buffers{4, std::vector<float>(1081)};
  LatencyHistogram local;
  std::vector<float> spare = std::vector<float>(1081);

  void add_to(Executive& exec) {
    ASSERT_EQ(load.register_stages(exec), AddStageStatus::kOk);
    ASSERT_EQ(exec.add_stage({.name = "plumbing"},
                             [this](const CycleInfo& c) {
                               // Move a preallocated buffer through a queue and back (swap, no
                               // copy).
                               if (auto* b = buffers.acquire()) {
                                 (*b)[0] = static_cast<float>(c.cycle);
                                 std::vector<float> tmp;
                                 tmp.swap(spare);
                                 (void)scans.try_push(std::move(tmp));
                                 std::vector<float> got;
                                 if (scans.try_pop(got)) spare.swap(got);
                                 buffers.release(b);
                               }
                               path.write_buffer()[c.cycle % 500] = 1.0f;
                               path.publish();
                               (void)path.fetch();
                               local.record(c.wake_ns - c.release_ns);
                             }),
              AddStageStatus::kOk);
  }
};

TEST(AllocGuard, WarmExecutiveCycleWithRealWorkAllocatesNothing) {
  ASSERT_TRUE(AllocCounter::hook_installed());
  SimulatedClock clock;
  Executive exec({.period_us = 10'000, .warmup_cycles = 5, .summary_every_cycles = 7}, clock);
  RealWork work;
  work.add_to(exec);
  exec.run(60);
  EXPECT_EQ(exec.cycles(), 60u);
  EXPECT_EQ(exec.heap_allocs_after_init(), 0u);
  EXPECT_GT(work.load.frames_sent(), 0u);
  EXPECT_NE(work.load.checksum(), 0u);

  // The same seen from outside, counting the whole driving thread across run_cycle().
  Executive exec2({.period_us = 10'000, .count_allocations = false}, clock);
  RealWork work2;
  work2.add_to(exec2);
  for (int i = 0; i < 5; ++i) exec2.run_cycle();  // warm-up
  AllocCounter outside;
  {
    AllocScope scope(outside);
    for (int i = 0; i < 50; ++i) {
      clock.set_ns(exec2.next_release_ns());
      exec2.run_cycle();
    }
  }
  EXPECT_EQ(outside.allocations(), 0u);
  EXPECT_EQ(outside.frees(), 0u);
}

TEST(AllocGuard, ExecutiveCatchesAStageThatAllocates) {
  SimulatedClock clock;
  Executive exec({.period_us = 10'000, .warmup_cycles = 5}, clock);
  RealWork work;
  work.add_to(exec);
  ASSERT_EQ(exec.add_stage({.name = "leaky"},
                           [](const CycleInfo& c) {
                             if (c.cycle == 20 || c.cycle == 30) {
                               std::vector<int> v(16);  // the deliberate allocation
                               escape(v.data());
                             }
                             if (c.cycle == 2) {
                               escape(new int(1));  // during warm-up: not counted
                               delete static_cast<int*>(g_sink.load());
                             }
                           }),
            AddStageStatus::kOk);
  exec.run(40);
  EXPECT_EQ(exec.heap_allocs_after_init(), 2u);
}

}  // namespace
}  // namespace incline::rt
