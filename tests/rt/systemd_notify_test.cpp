#include "rt/systemd_notify.h"

#include <cstdlib>
#include <cstring>
#include <optional>
#include <string>

#include <gtest/gtest.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <unistd.h>

namespace incline::rt {
namespace {

constexpr std::int64_t kMs = 1'000'000;

// A fake systemd: a Unix datagram socket bound at a temporary path, named by NOTIFY_SOCKET.
class FakeSystemd {
 public:
  explicit FakeSystemd(const char* watchdog_usec, const std::string& watchdog_pid) {
    char tmpl[] = "/tmp/incline-notify-XXXXXX";
    dir_ = mkdtemp(tmpl);
    path_ = dir_ + "/notify.sock";
    fd_ = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, path_.c_str(), sizeof(addr.sun_path) - 1);
    bound_ = bind(fd_, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) == 0;
    setenv("NOTIFY_SOCKET", path_.c_str(), 1);
    if (watchdog_usec != nullptr) {
      setenv("WATCHDOG_USEC", watchdog_usec, 1);
      setenv("WATCHDOG_PID", watchdog_pid.c_str(), 1);
    } else {
      unsetenv("WATCHDOG_USEC");
      unsetenv("WATCHDOG_PID");
    }
  }
  ~FakeSystemd() {
    close_socket();
    rmdir(dir_.c_str());
    unsetenv("NOTIFY_SOCKET");
    unsetenv("WATCHDOG_USEC");
    unsetenv("WATCHDOG_PID");
  }
  FakeSystemd(const FakeSystemd&) = delete;
  FakeSystemd& operator=(const FakeSystemd&) = delete;

  [[nodiscard]] bool bound() const { return bound_; }
  /// The next datagram, if one is waiting (sd_notify sends synchronously).
  std::optional<std::string> receive() {
    char buf[4096];
    const ssize_t n = recv(fd_, buf, sizeof(buf), MSG_DONTWAIT);
    if (n < 0) return std::nullopt;
    return std::string(buf, static_cast<std::size_t>(n));
  }
  void close_socket() {
    if (fd_ >= 0) {
      close(fd_);
      unlink(path_.c_str());
      fd_ = -1;
    }
  }

 private:
  std::string dir_;
  std::string path_;
  int fd_ = -1;
  bool bound_ = false;
};

std::string self_pid() {
  return std::to_string(getpid());
}

TEST(SystemdNotifier, NoOpOutsideSystemd) {
  unsetenv("NOTIFY_SOCKET");
  Heartbeat hb;
  hb.beat(0);
  SystemdNotifier n({}, &hb);
  EXPECT_FALSE(n.under_systemd());
  EXPECT_EQ(n.watchdog_interval_ns(), 0);
  EXPECT_EQ(n.ready(), NotifyStatus::kNotUnderSystemd);
  EXPECT_EQ(n.status("x"), NotifyStatus::kNotUnderSystemd);
  EXPECT_EQ(n.poll(0), NotifyStatus::kNotUnderSystemd);
  EXPECT_EQ(n.stopping(), NotifyStatus::kNotUnderSystemd);
  EXPECT_EQ(n.watchdog_pings(), 0u);
}

TEST(SystemdNotifier, SendsReadyStatusAndStopping) {
  FakeSystemd systemd(nullptr, "");
  ASSERT_TRUE(systemd.bound());
  SystemdNotifier n({}, nullptr);
  EXPECT_TRUE(n.under_systemd());
  EXPECT_EQ(n.ready(), NotifyStatus::kSent);
  EXPECT_EQ(systemd.receive(), "READY=1");
  EXPECT_EQ(n.status("loop 100 Hz\nmisses 0"), NotifyStatus::kSent);
  EXPECT_EQ(systemd.receive(), "STATUS=loop 100 Hz misses 0");  // kept on one line
  EXPECT_EQ(n.stopping(), NotifyStatus::kSent);
  EXPECT_EQ(systemd.receive(), "STOPPING=1");
  EXPECT_EQ(systemd.receive(), std::nullopt);
  // Without WATCHDOG_USEC there is no watchdog to feed.
  EXPECT_EQ(n.watchdog_interval_ns(), 0);
  EXPECT_EQ(n.poll(0), NotifyStatus::kNotDue);
  EXPECT_EQ(systemd.receive(), std::nullopt);
}

TEST(SystemdNotifier, WatchdogAtHalfTheIntervalOnlyWhileTheHeartbeatIsFresh) {
  FakeSystemd systemd("200000", self_pid());  // 200 ms: ping every 100 ms
  ASSERT_TRUE(systemd.bound());
  Heartbeat hb;
  SystemdNotifier n({.heartbeat_max_age_ms = 30}, &hb);
  ASSERT_EQ(n.watchdog_interval_ns(), 100 * kMs);

  const std::int64_t t0 = 1000 * kMs;
  // No beat yet: the loop has not started, no ping.
  EXPECT_EQ(n.poll(t0), NotifyStatus::kHeartbeatStale);
  EXPECT_EQ(systemd.receive(), std::nullopt);

  hb.beat(t0);
  EXPECT_EQ(n.poll(t0), NotifyStatus::kSent);
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");

  // Not due before half of WATCHDOG_USEC has passed (both sides of the interval).
  hb.beat(t0 + 99 * kMs);
  EXPECT_EQ(n.poll(t0 + 99 * kMs), NotifyStatus::kNotDue);
  EXPECT_EQ(systemd.receive(), std::nullopt);
  hb.beat(t0 + 100 * kMs);
  EXPECT_EQ(n.poll(t0 + 100 * kMs), NotifyStatus::kSent);
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");

  // Due, but the loop's last beat is older than 30 ms: withheld (both sides of the age).
  const std::int64_t t1 = t0 + 200 * kMs;
  hb.beat(t1 - 31 * kMs);
  EXPECT_EQ(n.poll(t1), NotifyStatus::kHeartbeatStale);
  EXPECT_EQ(systemd.receive(), std::nullopt);
  hb.beat(t1 - 30 * kMs);
  EXPECT_EQ(n.poll(t1), NotifyStatus::kSent);
  EXPECT_EQ(systemd.receive(), "WATCHDOG=1");

  EXPECT_EQ(n.watchdog_pings(), 3u);
  EXPECT_EQ(n.watchdog_withheld(), 2u);
}

TEST(SystemdNotifier, WatchdogForAnotherProcessIsIgnored) {
  FakeSystemd systemd("200000", std::to_string(getpid() + 1));
  ASSERT_TRUE(systemd.bound());
  Heartbeat hb;
  hb.beat(0);
  SystemdNotifier n({}, &hb);
  EXPECT_TRUE(n.under_systemd());
  EXPECT_EQ(n.watchdog_interval_ns(), 0);
  EXPECT_EQ(n.poll(0), NotifyStatus::kNotDue);
  EXPECT_EQ(systemd.receive(), std::nullopt);
}

TEST(SystemdNotifier, SocketGoneIsAFailureNotACrash) {
  FakeSystemd systemd(nullptr, "");
  ASSERT_TRUE(systemd.bound());
  SystemdNotifier n({}, nullptr);
  systemd.close_socket();
  EXPECT_EQ(n.ready(), NotifyStatus::kFailed);
  EXPECT_FALSE(to_string(NotifyStatus::kFailed).empty());
}

}  // namespace
}  // namespace incline::rt
