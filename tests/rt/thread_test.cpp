#include "rt/thread.h"

#include <algorithm>
#include <cstdio>
#include <string>

#include <gtest/gtest.h>
#include <linux/capability.h>
#include <pthread.h>
#include <sched.h>
#include <sys/resource.h>
#include <sys/syscall.h>
#include <sys/wait.h>
#include <unistd.h>

namespace incline::rt {
namespace {

std::string read_all(std::FILE* f) {
  std::rewind(f);
  std::string out;
  char buf[512];
  std::size_t n = 0;
  while ((n = std::fread(buf, 1, sizeof(buf), f)) > 0) out.append(buf, n);
  return out;
}

int lines(const std::string& s) {
  return static_cast<int>(std::count(s.begin(), s.end(), '\n'));
}

TEST(ThreadSetup, NothingRequestedNothingPrinted) {
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  RtThreadOptions o;
  o.prefault_stack_bytes = 0;
  const auto r = setup_current_thread(o, log);
  EXPECT_TRUE(r.all_granted());
  EXPECT_EQ(r.not_granted(), "");
  EXPECT_EQ(read_all(log), "");
  std::fclose(log);
}

TEST(ThreadSetup, ImpossibleRequestsRunAnywayWithOneWarningLine) {
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  bool body_ran = false;
  RtSetupResult r;
  {
    RtThreadOptions o;
    o.name = "rt-test";
    o.fifo_priority = 150;  // outside 1..99
    o.cpu = 100'000;        // no such CPU
    std::thread t([&] {
      r = setup_current_thread(o, log);
      body_ran = true;
    });
    t.join();
  }
  EXPECT_TRUE(body_ran);
  EXPECT_FALSE(r.all_granted());
  EXPECT_FALSE(r.fifo_granted);
  EXPECT_FALSE(r.affinity_granted);
  const std::string out = read_all(log);
  EXPECT_EQ(lines(out), 1) << out;
  EXPECT_NE(out.find("SCHED_FIFO priority 150"), std::string::npos) << out;
  EXPECT_NE(out.find("CPU affinity to CPU 100000"), std::string::npos) << out;
  EXPECT_NE(out.find("rt-test"), std::string::npos) << out;
  EXPECT_NE(out.find("running without it"), std::string::npos) << out;
  std::fclose(log);
}

TEST(ThreadSetup, WarningCanBeSilenced) {
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  RtThreadOptions o;
  o.fifo_priority = 150;
  o.warn = false;
  std::thread t([&] { (void)setup_current_thread(o, log); });
  t.join();
  EXPECT_EQ(read_all(log), "");
  std::fclose(log);
}

// When granted (root or CAP_SYS_NICE), the thread really runs SCHED_FIFO on the chosen CPU;
// when not, the result says so. Either way the result matches what the kernel reports.
TEST(RtThread, ResultMatchesTheKernelsView) {
  int policy = -1;
  int priority = -1;
  int cpu = -1;
  RtThreadOptions o;
  o.name = "rt-fifo-test";
  o.fifo_priority = 10;
  o.cpu = 0;
  o.warn = false;
  RtThread t(o, [&] {
    sched_param p{};
    pthread_getschedparam(pthread_self(), &policy, &p);
    priority = p.sched_priority;
    cpu = sched_getcpu();
  });
  const RtSetupResult r = t.setup();
  t.join();
  EXPECT_EQ(r.fifo_granted, policy == SCHED_FIFO);
  if (r.fifo_granted) {
    EXPECT_EQ(priority, 10);
  }
  if (r.affinity_granted) {
    EXPECT_EQ(cpu, 0);
  }
  EXPECT_EQ(r.stack_prefaulted_bytes, o.prefault_stack_bytes);
  std::printf("granted here: SCHED_FIFO %s, affinity %s\n", r.fifo_granted ? "yes" : "no",
              r.affinity_granted ? "yes" : "no");
}

// Without the privileges: a child process drops CAP_SYS_NICE and CAP_IPC_LOCK and zeroes
// RLIMIT_RTPRIO and RLIMIT_MEMLOCK, then asks for everything. It must carry on and print
// exactly one line naming SCHED_FIFO and mlockall.
TEST(ThreadSetup, UnprivilegedProcessGetsOneLineNamingWhatWasRefused) {
  std::FILE* log = std::tmpfile();
  ASSERT_NE(log, nullptr);
  std::fflush(nullptr);
  const pid_t pid = fork();
  ASSERT_GE(pid, 0);
  if (pid == 0) {
    __user_cap_header_struct hdr{_LINUX_CAPABILITY_VERSION_3, 0};
    __user_cap_data_struct data[2]{};
    if (syscall(SYS_capget, &hdr, data) == 0) {
      for (const int cap : {CAP_SYS_NICE, CAP_IPC_LOCK}) {
        data[cap / 32].effective &= ~(1u << (cap % 32));
        data[cap / 32].permitted &= ~(1u << (cap % 32));
      }
      (void)syscall(SYS_capset, &hdr, data);
    }
    const rlimit zero{0, 0};
    setrlimit(RLIMIT_RTPRIO, &zero);
    setrlimit(RLIMIT_MEMLOCK, &zero);
    RtThreadOptions o;
    o.name = "rt-unpriv";
    o.fifo_priority = 80;
    o.lock_memory = true;
    const auto r = setup_current_thread(o, log);
    std::fflush(log);
    // Exit code: bit 0 = FIFO granted, bit 1 = memory locked, bit 2 = carried on.
    _exit((r.fifo_granted ? 1 : 0) | (r.memory_locked ? 2 : 0) | 4);
  }
  int status = 0;
  ASSERT_EQ(waitpid(pid, &status, 0), pid);
  ASSERT_TRUE(WIFEXITED(status));
  const int code = WEXITSTATUS(status);
  EXPECT_EQ(code & 4, 4);
  EXPECT_EQ(code & 1, 0) << "SCHED_FIFO granted without CAP_SYS_NICE and RLIMIT_RTPRIO";
  EXPECT_EQ(code & 2, 0);
  const std::string out = read_all(log);
  EXPECT_EQ(lines(out), 1) << out;
  EXPECT_NE(out.find("SCHED_FIFO priority 80"), std::string::npos) << out;
  if (!sanitizer_build()) {
    EXPECT_NE(out.find("mlockall"), std::string::npos) << out;
  }
  std::fclose(log);
}

TEST(ThreadSetup, PrefaultTouchesTheStack) {
  RtThreadOptions o;
  o.prefault_stack_bytes = 1 << 20;
  std::thread t([&] {
    rusage before{};
    getrusage(RUSAGE_THREAD, &before);
    prefault_stack(o.prefault_stack_bytes);
    rusage after{};
    getrusage(RUSAGE_THREAD, &after);
    // A fresh 1 MiB of stack is 256 pages; most fault in now (some may have been touched).
    EXPECT_GE(after.ru_minflt - before.ru_minflt, 128);
  });
  t.join();
}

}  // namespace
}  // namespace incline::rt
