// SPSC queue comparison: incline::rt::SpscQueue vs boost::lockfree::spsc_queue vs
// moodycamel::ReaderWriterQueue, same element (uint64_t), same capacity, same busy-wait
// policy, producer and consumer pinned to different CPUs.
//  - Throughput: a producer thread streams items, the benchmark thread pops them.
//  - RoundTrip: ping (benchmark thread) -> echo thread -> back; time per round trip.
// Both threads run SCHED_FIFO (priority 10) when permitted, so compilers and other ordinary
// processes sharing the machine do not preempt a spinning thread mid-measurement; set
// INCLINE_BENCH_FIFO=0 to measure under SCHED_OTHER.

#include <atomic>
#include <cstdint>
#include <cstdlib>
#include <cstring>
#include <thread>
#include <vector>

#include <benchmark/benchmark.h>
#include <boost/lockfree/spsc_queue.hpp>
#include <pthread.h>
#include <readerwriterqueue/readerwriterqueue.h>
#include <sched.h>

#include "rt/spsc_queue.h"
#include "rt/thread.h"

namespace {

constexpr std::size_t kCapacity = 1024;
constexpr std::int64_t kBatch = 4096;

inline void cpu_relax() {
#if defined(__x86_64__) || defined(__i386__)
  __builtin_ia32_pause();
#elif defined(__aarch64__)
  asm volatile("yield");
#endif
}

// While alive, pins the calling thread to `cpu` and, unless INCLINE_BENCH_FIFO=0, makes it
// SCHED_FIFO; restores SCHED_OTHER on every CPU afterwards. FIFO only with a CPU of its own:
// two spinning FIFO threads on one CPU would starve each other.
class Pinned {
 public:
  explicit Pinned(int cpu) {
    if (std::thread::hardware_concurrency() < 2) return;
    const char* fifo = std::getenv("INCLINE_BENCH_FIFO");  // NOLINT(concurrency-mt-unsafe)
    incline::rt::RtThreadOptions o;
    o.name = "";
    o.cpu = cpu;
    o.fifo_priority = (fifo != nullptr && std::strcmp(fifo, "0") == 0) ? 0 : 10;
    o.prefault_stack_bytes = 0;
    static std::atomic<bool> warned{false};
    o.warn = !warned.exchange(true);
    const auto r = incline::rt::setup_current_thread(o);
    if (!r.affinity_granted) restore();
  }
  ~Pinned() { restore(); }
  Pinned(const Pinned&) = delete;
  Pinned& operator=(const Pinned&) = delete;

 private:
  static void restore() {
    sched_param p{};
    (void)pthread_setschedparam(pthread_self(), SCHED_OTHER, &p);
    cpu_set_t all;
    CPU_ZERO(&all);
    for (unsigned c = 0; c < std::thread::hardware_concurrency(); ++c) CPU_SET(c, &all);
    (void)pthread_setaffinity_np(pthread_self(), sizeof(all), &all);
  }
};

// Starts `body` on a helper thread pinned to CPU 1 and returns once it is pinned, so the
// calling thread can pin itself to CPU 0 without starving the helper.
template <class F>
std::thread start_helper(F body) {
  std::atomic<bool> ready{false};
  std::thread t([&ready, body]() mutable {
    const Pinned pin(1);
    ready.store(true);
    body();
  });
  while (!ready.load()) std::this_thread::yield();
  return t;
}

struct Incline {
  incline::rt::SpscQueue<std::uint64_t> q{kCapacity};
  bool push(std::uint64_t v) noexcept { return q.try_push(v); }
  bool pop(std::uint64_t& v) noexcept { return q.try_pop(v); }
};

struct Boost {
  boost::lockfree::spsc_queue<std::uint64_t, boost::lockfree::capacity<kCapacity>> q;
  bool push(std::uint64_t v) noexcept { return q.push(v); }
  bool pop(std::uint64_t& v) noexcept { return q.pop(v); }
};

struct Moodycamel {
  moodycamel::ReaderWriterQueue<std::uint64_t> q{kCapacity};
  bool push(std::uint64_t v) noexcept { return q.try_enqueue(v); }  // never allocates
  bool pop(std::uint64_t& v) noexcept { return q.try_dequeue(v); }
};

template <class Q>
void Throughput(benchmark::State& state) {
  auto queue = std::make_unique<Q>();
  std::atomic<bool> stop{false};
  std::thread producer = start_helper([&] {
    std::uint64_t i = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      if (queue->push(i)) {
        ++i;
      } else {
        cpu_relax();
      }
    }
  });
  const Pinned pin(0);
  std::uint64_t expected = 0;
  for (auto _ : state) {
    for (std::int64_t n = 0; n < kBatch;) {
      std::uint64_t v = 0;
      if (queue->pop(v)) {
        if (v != expected) state.SkipWithError("out of order");
        ++expected;
        ++n;
      } else {
        cpu_relax();
      }
    }
  }
  stop.store(true);
  producer.join();
  state.SetItemsProcessed(state.iterations() * kBatch);
}

template <class Q>
void RoundTrip(benchmark::State& state) {
  auto ping = std::make_unique<Q>();
  auto pong = std::make_unique<Q>();
  std::atomic<bool> stop{false};
  std::thread echo = start_helper([&] {
    std::uint64_t v = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      if (ping->pop(v)) {
        while (!pong->push(v + 1)) cpu_relax();
      } else {
        cpu_relax();
      }
    }
  });
  const Pinned pin(0);
  std::uint64_t x = 0;
  for (auto _ : state) {
    while (!ping->push(x)) cpu_relax();
    std::uint64_t back = 0;
    while (!pong->pop(back)) cpu_relax();
    if (back != x + 1) state.SkipWithError("wrong echo");
    x = back;
  }
  stop.store(true);
  echo.join();
  state.SetItemsProcessed(static_cast<std::int64_t>(state.iterations()));
}

// Uncontended cost of one push + one pop on the same thread (the queue's own instructions).
template <class Q>
void PushPop1Thread(benchmark::State& state) {
  auto queue = std::make_unique<Q>();
  std::uint64_t v = 0;
  for (auto _ : state) {
    queue->push(v);
    queue->pop(v);
    benchmark::DoNotOptimize(v);
    ++v;
  }
  state.SetItemsProcessed(state.iterations());
}

BENCHMARK_TEMPLATE(Throughput, Incline)->Name("spsc/throughput/incline")->UseRealTime();
BENCHMARK_TEMPLATE(Throughput, Boost)->Name("spsc/throughput/boost_lockfree")->UseRealTime();
BENCHMARK_TEMPLATE(Throughput, Moodycamel)->Name("spsc/throughput/moodycamel")->UseRealTime();
BENCHMARK_TEMPLATE(RoundTrip, Incline)->Name("spsc/round_trip/incline")->UseRealTime();
BENCHMARK_TEMPLATE(RoundTrip, Boost)->Name("spsc/round_trip/boost_lockfree")->UseRealTime();
BENCHMARK_TEMPLATE(RoundTrip, Moodycamel)->Name("spsc/round_trip/moodycamel")->UseRealTime();

BENCHMARK_TEMPLATE(PushPop1Thread, Incline)
    ->Name("spsc/push_pop_1thread/incline")
    ->Iterations(2'000'000);
BENCHMARK_TEMPLATE(PushPop1Thread, Boost)
    ->Name("spsc/push_pop_1thread/boost_lockfree")
    ->Iterations(2'000'000);
BENCHMARK_TEMPLATE(PushPop1Thread, Moodycamel)
    ->Name("spsc/push_pop_1thread/moodycamel")
    ->Iterations(2'000'000);

}  // namespace

// Without arguments (as `make bench` runs it): 8 repetitions of each benchmark, interleaved
// in random order so that a noisy moment on a shared machine does not favour one queue, and
// only the aggregates (median, mean, stddev, cv) are printed.
int main(int argc, char** argv) {
  std::vector<char*> args(argv, argv + argc);
  static char repetitions[] = "--benchmark_repetitions=8";
  static char interleave[] = "--benchmark_enable_random_interleaving=true";
  static char aggregates[] = "--benchmark_report_aggregates_only=true";
  static char min_time[] = "--benchmark_min_time=0.2";
  if (argc == 1) args.insert(args.end(), {repetitions, interleave, aggregates, min_time});
  int n = static_cast<int>(args.size());
  args.push_back(nullptr);
  benchmark::Initialize(&n, args.data());
  if (benchmark::ReportUnrecognizedArguments(n, args.data())) return 1;
  benchmark::RunSpecifiedBenchmarks();
  benchmark::Shutdown();
  return 0;
}
