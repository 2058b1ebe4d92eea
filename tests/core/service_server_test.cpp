// The control socket end to end on a real Unix socket in a temporary folder, and the SIGTERM
// watcher on a real signal.
#include <atomic>
#include <chrono>
#include <csignal>
#include <cstdlib>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <string>
#include <thread>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

#include "core/service/control_server.h"
#include "core/service/signals.h"

namespace incline::core::service {
namespace {

namespace fs = std::filesystem;
using nlohmann::json;

class ServerTest : public ::testing::Test {
 protected:
  void SetUp() override {
    char tmpl[] = "/tmp/incline-sock-XXXXXX";
    ASSERT_NE(::mkdtemp(tmpl), nullptr);
    dir = tmpl;
    options.socket_path = dir + "/control.sock";
    options.max_clients = 2;
    options.max_line_bytes = 64;
    options.max_output_bytes = 4096;
  }
  void TearDown() override {
    server.reset();
    fs::remove_all(dir);
  }
  void start() {
    auto s = ControlServer::open(options, queue, mailbox);
    ASSERT_TRUE(s.ok()) << s.error();
    server = std::move(s.value());
  }
  int connect_client() const {
    const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un addr{};
    addr.sun_family = AF_UNIX;
    std::strncpy(addr.sun_path, options.socket_path.c_str(), sizeof(addr.sun_path) - 1);
    EXPECT_EQ(::connect(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
    return fd;
  }
  static void send_all(int fd, const std::string& s) {
    ASSERT_EQ(::send(fd, s.data(), s.size(), MSG_NOSIGNAL), static_cast<ssize_t>(s.size()));
  }
  /// Serves until `fd` has `lines` answer lines (or a bounded number of rounds), returns them.
  std::vector<std::string> answers(int fd, std::size_t lines) {
    std::string buf;
    std::vector<std::string> out;
    for (int round = 0; round < 200 && out.size() < lines; ++round) {
      server->poll_once(5);
      pollfd p{fd, POLLIN, 0};
      while (::poll(&p, 1, 0) > 0 && (p.revents & POLLIN) != 0) {
        char tmp[1024];
        const ssize_t n = ::recv(fd, tmp, sizeof(tmp), 0);
        if (n <= 0) break;
        buf.append(tmp, static_cast<std::size_t>(n));
      }
      std::size_t nl = 0;
      while ((nl = buf.find('\n')) != std::string::npos) {
        out.push_back(buf.substr(0, nl));
        buf.erase(0, nl + 1);
      }
    }
    return out;
  }
  json ask(int fd, const std::string& line) {
    send_all(fd, line + "\n");
    const auto a = answers(fd, 1);
    EXPECT_EQ(a.size(), 1u) << "no answer to '" << line << "'";
    return a.empty() ? json() : json::parse(a[0]);
  }

  std::string dir;
  ControlServerOptions options;
  ControlServer::CommandQueue queue{4};
  ControlServer::StatusMailbox mailbox;
  std::unique_ptr<ControlServer> server;
};

TEST_F(ServerTest, SocketHasTheConfiguredMode) {
  start();
  struct stat st {};
  ASSERT_EQ(::lstat(options.socket_path.c_str(), &st), 0);
  EXPECT_TRUE(S_ISSOCK(st.st_mode));
  EXPECT_EQ(st.st_mode & 0777, 0660u);
  server.reset();
  EXPECT_FALSE(fs::exists(options.socket_path));  // removed on shutdown
}

TEST_F(ServerTest, GoalIsQueuedForTheControlThread) {
  start();
  const int fd = connect_client();
  const json a = ask(fd, "goal 7.5 2 0");
  EXPECT_EQ(a["ok"], true);
  EXPECT_EQ(a["command"], "goal");
  EXPECT_EQ(a["id"], 1);
  EXPECT_DOUBLE_EQ(a["goal"]["x"].get<double>(), 7.5);
  ControlCommand c;
  ASSERT_TRUE(queue.try_pop(c));
  EXPECT_EQ(c.kind, CommandKind::kGoal);
  EXPECT_EQ(c.id, 1u);
  EXPECT_DOUBLE_EQ(c.x_m, 7.5);
  EXPECT_EQ(ask(fd, "cancel")["id"], 2);
  EXPECT_EQ(ask(fd, "stop")["command"], "stop");
  EXPECT_EQ(server->stats().commands, 3u);
  ::close(fd);
}

TEST_F(ServerTest, MalformedLineGetsAnErrorAndChangesNothing) {
  start();
  const int fd = connect_client();
  const json a = ask(fd, "goal 1 x 0");
  EXPECT_EQ(a["ok"], false);
  EXPECT_EQ(a["error"], "bad_number");
  EXPECT_EQ(a["argument"], 2);
  EXPECT_EQ(ask(fd, "dance")["error"], "unknown_command");
  EXPECT_EQ(ask(fd, "")["error"], "empty");
  EXPECT_EQ(queue.size_approx(), 0u);
  // The next good command gets the next id: errors consume none.
  EXPECT_EQ(ask(fd, "cancel")["id"], 1);
  EXPECT_EQ(server->stats().errors, 3u);
  ::close(fd);
}

TEST_F(ServerTest, OverlongLineIsRefusedWithBoundedMemory) {
  start();
  const int fd = connect_client();
  send_all(fd, "goal " + std::string(5000, '1') + " 0 0\nstatus\n");
  const auto a = answers(fd, 2);
  ASSERT_EQ(a.size(), 2u);
  EXPECT_EQ(json::parse(a[0])["error"], "too_long");
  EXPECT_EQ(json::parse(a[1])["ok"], true);  // the next line is fine
  EXPECT_EQ(queue.size_approx(), 0u);
  ::close(fd);
}

TEST_F(ServerTest, LinesSplitAcrossWritesAndPipelined) {
  start();
  const int fd = connect_client();
  send_all(fd, "goa");
  server->poll_once(5);
  send_all(fd, "l 1 2 3\r\ncancel\nstatus\n");
  const auto a = answers(fd, 3);
  ASSERT_EQ(a.size(), 3u);
  EXPECT_EQ(json::parse(a[0])["command"], "goal");
  EXPECT_EQ(json::parse(a[1])["command"], "cancel");
  EXPECT_EQ(json::parse(a[2])["command"], "status");
  ::close(fd);
}

TEST_F(ServerTest, FullQueueAnswersBusy) {
  start();
  const int fd = connect_client();
  for (int i = 0; i < 4; ++i) EXPECT_EQ(ask(fd, "cancel")["ok"], true);
  const json a = ask(fd, "goal 1 1 0");
  EXPECT_EQ(a["ok"], false);
  EXPECT_EQ(a["error"], "busy");
  EXPECT_EQ(server->stats().busy, 1u);
  EXPECT_EQ(queue.size_approx(), 4u);
  ::close(fd);
}

TEST_F(ServerTest, StatusReadsTheNewestSnapshot) {
  start();
  const int fd = connect_client();
  EXPECT_EQ(ask(fd, "status")["status"]["state"], "starting");
  ServiceStatus& s = mailbox.write_buffer();
  s = ServiceStatus{};
  s.seq = 1;
  s.navigator.state = navigator::MissionState::kFollowing;
  s.navigator.has_goal = true;
  s.navigator.goal.pose = {7.5, 2.0, 0.0};
  s.pose = {3.0, 1.5, 0.2};
  s.safety_state = safety::SafetyState::kStopped;
  s.safety_causes = safety::bit(safety::StopCause::kStaleLaser);
  s.last_command_id = 4;
  s.last_command_result = CommandResult::kAccepted;
  mailbox.publish();
  const json st = ask(fd, "status")["status"];
  EXPECT_EQ(st["state"], "following");
  EXPECT_DOUBLE_EQ(st["goal"]["x"].get<double>(), 7.5);
  EXPECT_DOUBLE_EQ(st["pose"]["x"].get<double>(), 3.0);
  EXPECT_EQ(st["safety"]["state"], "stopped");
  EXPECT_EQ(st["safety"]["causes"], json::array({"stale_laser"}));
  EXPECT_EQ(st["last_command"]["result"], "accepted");
  ::close(fd);
}

TEST_F(ServerTest, TooManyClientsAreRefused) {
  start();
  const int a = connect_client();
  const int b = connect_client();
  server->poll_once(5);
  const int c = connect_client();
  server->poll_once(5);
  char buf[256] = {};
  pollfd p{c, POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  const ssize_t n = ::recv(c, buf, sizeof(buf) - 1, 0);
  ASSERT_GT(n, 0);
  EXPECT_EQ(json::parse(std::string(buf, static_cast<std::size_t>(n)))["error"],
            "too_many_clients");
  EXPECT_EQ(server->client_count(), 2u);
  EXPECT_EQ(server->stats().clients_refused, 1u);
  ::close(a);
  ::close(b);
  ::close(c);
  for (int i = 0; i < 5; ++i) server->poll_once(5);
  EXPECT_EQ(server->client_count(), 0u);  // closed connections are reaped
}

TEST_F(ServerTest, ClientThatNeverReadsIsDropped) {
  start();
  const int fd = connect_client();
  // Ask for status until the unread answers exceed max_output_bytes and the socket buffer.
  std::string burst;
  for (int i = 0; i < 100; ++i) burst += "status\n";
  for (int round = 0; round < 2000 && server->stats().clients_dropped == 0; ++round) {
    if (::send(fd, burst.data(), burst.size(), MSG_NOSIGNAL | MSG_DONTWAIT) < 0) break;
    server->poll_once(0);
  }
  for (int i = 0; i < 5; ++i) server->poll_once(0);
  EXPECT_EQ(server->stats().clients_dropped, 1u);
  EXPECT_EQ(server->client_count(), 0u);
  ::close(fd);
}

TEST_F(ServerTest, LastLineWithoutNewlineIsAnswered) {
  start();
  const int fd = connect_client();
  send_all(fd, "status");
  ::shutdown(fd, SHUT_WR);
  const auto a = answers(fd, 1);
  ASSERT_EQ(a.size(), 1u);
  EXPECT_EQ(json::parse(a[0])["command"], "status");
  ::close(fd);
}

TEST_F(ServerTest, StaleSocketIsReplacedLiveOneAndFilesRefused) {
  start();
  {
    ControlServer::CommandQueue q2{4};
    ControlServer::StatusMailbox m2;
    const auto second = ControlServer::open(options, q2, m2);
    ASSERT_FALSE(second.ok());
    EXPECT_NE(second.error().find("another process is listening"), std::string::npos);
  }
  // A socket file left by a crashed process: nobody listens on it.
  const int fd = ::socket(AF_UNIX, SOCK_STREAM, 0);
  sockaddr_un addr{};
  addr.sun_family = AF_UNIX;
  const std::string stale = dir + "/stale.sock";
  std::strncpy(addr.sun_path, stale.c_str(), sizeof(addr.sun_path) - 1);
  ASSERT_EQ(::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)), 0);
  ::close(fd);
  ControlServerOptions o = options;
  o.socket_path = stale;
  ControlServer::CommandQueue q3{4};
  ControlServer::StatusMailbox m3;
  EXPECT_TRUE(ControlServer::open(o, q3, m3).ok());

  o.socket_path = dir + "/plain.txt";
  std::ofstream(o.socket_path) << "not a socket";
  const auto r = ControlServer::open(o, q3, m3);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("not a socket"), std::string::npos);
  EXPECT_TRUE(fs::exists(o.socket_path));  // never removed

  o.socket_path = dir + "/" + std::string(200, 'x');
  EXPECT_FALSE(ControlServer::open(o, q3, m3).ok());
}

// The shape of `incline run`: a control thread takes the socket's commands from the queue,
// applies them to a navigator and publishes the status; the service thread serves the socket.
TEST_F(ServerTest, CommandsReachAControlThreadAndItsStatusComesBack) {
  start();
  std::atomic<bool> stop{false};
  std::thread control([&] {
    navigator::Navigator nav{navigator::NavigatorOptions{}};
    OperatorState op;
    std::uint64_t seq = 0;
    std::int64_t now = 0;
    while (!stop.load(std::memory_order_relaxed)) {
      now += 10'000'000;
      ControlCommand c;
      while (queue.try_pop(c)) apply_command(c, nav, navigator::Goal{}, now, op);
      ServiceStatus& s = mailbox.write_buffer();
      s.seq = ++seq;
      s.stamp_ns = now;
      s.navigator = nav.status();
      s.operator_stop = op.stop_latched;
      s.last_command_id = op.last_command_id;
      s.last_command_result = op.last_result;
      mailbox.publish();
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  // Stopped and joined however the test ends (a failed ASSERT returns early).
  struct Joiner {
    std::atomic<bool>& stop;
    std::thread& thread;
    ~Joiner() {
      stop = true;
      if (thread.joinable()) thread.join();
    }
  } joiner{stop, control};
  const int fd = connect_client();
  // The status of the command with this id, polled until the control thread has applied it
  // (a deadline, not a count of asks: on a loaded machine the thread may sleep for a while).
  auto status_after = [&](const json& id) {
    json st;
    const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
    while (std::chrono::steady_clock::now() < deadline) {
      st = ask(fd, "status")["status"];
      if (st.contains("last_command") && st["last_command"]["id"] == id) break;
      std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    return st;
  };
  const json a = ask(fd, "goal 7.5 2 0");
  ASSERT_EQ(a["ok"], true);
  json st = status_after(a["id"]);
  ASSERT_TRUE(st.contains("last_command")) << st.dump();
  EXPECT_EQ(st["last_command"]["result"], "accepted");
  EXPECT_EQ(st["state"], "localizing");  // the navigator took the goal
  ASSERT_TRUE(st.contains("goal") && st["goal"].is_object()) << st.dump();
  EXPECT_DOUBLE_EQ(st["goal"]["x"].get<double>(), 7.5);
  const json b = ask(fd, "stop");
  st = status_after(b["id"]);
  EXPECT_EQ(st["state"], "idle");
  EXPECT_EQ(st["reason"], "cancelled");
  EXPECT_EQ(st["safety"]["operator_stop"], true);
  ::close(fd);
}

TEST(SignalWatcher, SigtermArrivesOnTheFd) {
  auto w = SignalWatcher::open({SIGTERM});
  ASSERT_TRUE(w.ok()) << w.error();
  EXPECT_EQ(w.value()->take(), 0);            // nothing pending
  ASSERT_EQ(::kill(::getpid(), SIGTERM), 0);  // blocked: the process is not killed
  pollfd p{w.value()->fd(), POLLIN, 0};
  ASSERT_EQ(::poll(&p, 1, 1000), 1);
  EXPECT_EQ(w.value()->take(), SIGTERM);
  EXPECT_EQ(w.value()->take(), 0);
}

TEST(SignalWatcher, ServerPollReportsTheSignalFd) {
  char tmpl[] = "/tmp/incline-sig-XXXXXX";
  ASSERT_NE(::mkdtemp(tmpl), nullptr);
  const std::string dir = tmpl;
  ControlServerOptions o;
  o.socket_path = dir + "/c.sock";
  ControlServer::CommandQueue q{4};
  ControlServer::StatusMailbox m;
  auto s = ControlServer::open(o, q, m);
  ASSERT_TRUE(s.ok()) << s.error();
  auto w = SignalWatcher::open({SIGINT});
  ASSERT_TRUE(w.ok());
  EXPECT_FALSE(s.value()->poll_once(0, w.value()->fd()).extra_ready);
  ::kill(::getpid(), SIGINT);
  bool seen = false;
  for (int i = 0; i < 100 && !seen; ++i)
    seen = s.value()->poll_once(10, w.value()->fd()).extra_ready;
  EXPECT_TRUE(seen);
  EXPECT_EQ(w.value()->take(), SIGINT);
  s.value().reset();
  fs::remove_all(dir);
}

}  // namespace
}  // namespace incline::core::service
