// `incline run` end to end, as systemd would run it: the binary in loopback mode with a test
// NOTIFY_SOCKET; READY=1, a goal through the control socket, reached, SIGTERM, a clean exit.
// And hardware mode on a machine without CAN: a clear error and a non-zero exit, no motion.

#include <chrono>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>
#include <thread>
#include <vector>

#include <fcntl.h>
#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <poll.h>
#include <signal.h>
#include <sys/socket.h>
#include <sys/un.h>
#include <sys/wait.h>
#include <unistd.h>

#include "core/controller/map_bundle.h"
#include "drivers/sim/world.h"

namespace {

namespace fs = std::filesystem;
using Clock = std::chrono::steady_clock;
const std::string kSource = INCLINE_SOURCE_DIR;

fs::path fresh_dir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / (name + "_" + std::to_string(getpid()));
  fs::remove_all(d);
  fs::create_directories(d);
  return d;
}

/// A unix datagram socket standing in for systemd's notification socket.
struct NotifySocket {
  int fd = -1;
  std::string path;
  explicit NotifySocket(const fs::path& p) : path(p.string()) {
    fd = socket(AF_UNIX, SOCK_DGRAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    EXPECT_EQ(bind(fd, reinterpret_cast<sockaddr*>(&a), sizeof a), 0) << std::strerror(errno);
  }
  ~NotifySocket() {
    if (fd >= 0) close(fd);
  }
  /// Every message that arrived within `ms`.
  std::vector<std::string> read(int ms) {
    std::vector<std::string> out;
    pollfd p{fd, POLLIN, 0};
    if (poll(&p, 1, ms) <= 0) return out;
    char buf[4096];
    for (;;) {
      const ssize_t n = recv(fd, buf, sizeof buf, 0);
      if (n <= 0) break;
      out.emplace_back(buf, static_cast<std::size_t>(n));
    }
    return out;
  }
};

/// A line-protocol client of the control socket.
struct Client {
  int fd = -1;
  std::string pending;
  bool connect_to(const std::string& path) {
    fd = socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
    sockaddr_un a{};
    a.sun_family = AF_UNIX;
    std::strncpy(a.sun_path, path.c_str(), sizeof a.sun_path - 1);
    return ::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) == 0;
  }
  ~Client() {
    if (fd >= 0) close(fd);
  }
  nlohmann::json ask(const std::string& line) {
    const std::string l = line + "\n";
    EXPECT_EQ(write(fd, l.data(), l.size()), static_cast<ssize_t>(l.size()));
    for (;;) {
      const auto nl = pending.find('\n');
      if (nl != std::string::npos) {
        const std::string ans = pending.substr(0, nl);
        pending.erase(0, nl + 1);
        return nlohmann::json::parse(ans);
      }
      pollfd p{fd, POLLIN, 0};
      if (poll(&p, 1, 5000) <= 0) return {{"error", "no answer"}};
      char buf[8192];
      const ssize_t n = read(fd, buf, sizeof buf);
      if (n <= 0) return {{"error", "closed"}};
      pending.append(buf, static_cast<std::size_t>(n));
    }
  }
};

pid_t spawn(const std::vector<std::string>& args, const std::vector<std::string>& env,
            const fs::path& log) {
  const pid_t pid = fork();
  if (pid == 0) {
    const int out = open(log.c_str(), O_WRONLY | O_CREAT | O_TRUNC, 0644);
    dup2(out, STDERR_FILENO);
    dup2(out, STDOUT_FILENO);
    for (const auto& e : env) putenv(const_cast<char*>(e.c_str()));
    std::vector<char*> argv;
    for (const auto& a : args) argv.push_back(const_cast<char*>(a.c_str()));
    argv.push_back(nullptr);
    execv(argv[0], argv.data());
    _exit(127);
  }
  return pid;
}

/// Waits up to `seconds` for the child; returns its wait status or -1.
int wait_for(pid_t pid, double seconds) {
  const auto until = Clock::now() + std::chrono::duration<double>(seconds);
  while (Clock::now() < until) {
    int status = 0;
    if (waitpid(pid, &status, WNOHANG) == pid) return status;
    std::this_thread::sleep_for(std::chrono::milliseconds(20));
  }
  return -1;
}

std::string slurp(const fs::path& p) {
  std::ifstream in(p);
  std::stringstream s;
  s << in.rdbuf();
  return s.str();
}

TEST(Service, LoopbackStartsReadyTakesAGoalReachesItAndStopsOnSigterm) {
  const fs::path dir = fresh_dir("incline_service_test");
  auto world = incline::drivers::sim::load_world(kSource + "/config/worlds/cafe.yaml");
  ASSERT_TRUE(world) << world.error();
  ASSERT_TRUE(incline::core::controller::write_truth_map_dir(*world, (dir / "maps").string()));
  const fs::path sock = dir / "control.sock";
  {
    std::ofstream cfg(dir / "incline.yaml");
    cfg << "mode: loopback\n"
        << "threads: {lock_memory: false}\n"
        << "maps: {directory: " << (dir / "maps").string() << "}\n"
        << "service: {socket_path: " << sock.string() << "}\n"
        << "loopback: {world: " << kSource
        << "/config/worlds/cafe.yaml, seed: 2, start: [1.0, 1.0, 0.0]}\n";
  }
  NotifySocket notify(dir / "notify.sock");
  const fs::path log = dir / "service.log";
  const pid_t pid = spawn({INCLINE_BINARY, "run", "--config", (dir / "incline.yaml").string()},
                          {"NOTIFY_SOCKET=" + notify.path, "WATCHDOG_USEC=2000000"}, log);
  ASSERT_GT(pid, 0);

  // READY=1 once the control loop beats.
  bool ready = false;
  std::vector<std::string> messages;
  for (auto until = Clock::now() + std::chrono::seconds(30); Clock::now() < until && !ready;) {
    for (const auto& m : notify.read(200)) {
      messages.push_back(m);
      if (m.find("READY=1") != std::string::npos) ready = true;
    }
  }
  ASSERT_TRUE(ready) << slurp(log);

  Client c;
  ASSERT_TRUE(c.connect_to(sock.string())) << slurp(log);
  EXPECT_EQ(fs::status(sock).permissions() & fs::perms::all,
            fs::perms::owner_read | fs::perms::owner_write | fs::perms::group_read |
                fs::perms::group_write);
  const auto bad = c.ask("goal 1.0 nope 0");
  EXPECT_EQ(bad["ok"], false);
  EXPECT_EQ(bad["error"], "bad_number");
  const auto g = c.ask("goal 9.5 2.5 0.0");
  ASSERT_EQ(g["ok"], true) << g.dump();

  std::string state;
  nlohmann::json last;
  for (auto until = Clock::now() + std::chrono::seconds(90); Clock::now() < until;) {
    last = c.ask("status");
    state = last["status"].value("state", "");
    if (state == "reached" || state == "failed") break;
    for (const auto& m : notify.read(200)) messages.push_back(m);
  }
  EXPECT_EQ(state, "reached") << last.dump(2) << "\n" << slurp(log);
  EXPECT_NEAR(last["status"]["pose"]["x"].get<double>(), 9.5, 0.2);
  EXPECT_NEAR(last["status"]["pose"]["y"].get<double>(), 2.5, 0.2);

  // The watchdog was fed while the loop ran.
  bool watchdog = false;
  for (const auto& m : messages) watchdog = watchdog || m.find("WATCHDOG=1") != std::string::npos;
  EXPECT_TRUE(watchdog);

  ASSERT_EQ(kill(pid, SIGTERM), 0);
  const int status = wait_for(pid, 15.0);
  ASSERT_NE(status, -1) << "no exit after SIGTERM\n" << slurp(log);
  EXPECT_TRUE(WIFEXITED(status)) << slurp(log);
  EXPECT_EQ(WEXITSTATUS(status), 0) << slurp(log);
  bool stopping = false;
  for (const auto& m : notify.read(100)) messages.push_back(m);
  for (const auto& m : messages) stopping = stopping || m.find("STOPPING=1") != std::string::npos;
  EXPECT_TRUE(stopping);
  EXPECT_FALSE(fs::exists(sock));  // the server removed its socket
  fs::remove_all(dir);
}

TEST(Service, HardwareModeWithoutCanExitsWithAClearMessage) {
  const fs::path dir = fresh_dir("incline_service_hw_test");
  auto world = incline::drivers::sim::load_world(kSource + "/config/worlds/cafe.yaml");
  ASSERT_TRUE(world);
  ASSERT_TRUE(incline::core::controller::write_truth_map_dir(*world, (dir / "maps").string()));
  {
    std::ofstream cfg(dir / "incline.yaml");
    cfg << "mode: hardware\n"
        << "threads: {lock_memory: false}\n"
        << "devices: {can: {interface: incline_test_can0}}\n"
        << "maps: {directory: " << (dir / "maps").string() << "}\n"
        << "service: {socket_path: " << (dir / "control.sock").string() << "}\n";
  }
  const fs::path log = dir / "service.log";
  const pid_t pid =
      spawn({INCLINE_BINARY, "run", "--config", (dir / "incline.yaml").string()}, {}, log);
  const int status = wait_for(pid, 20.0);
  ASSERT_NE(status, -1) << slurp(log);
  ASSERT_TRUE(WIFEXITED(status));
  EXPECT_NE(WEXITSTATUS(status), 0);
  const std::string text = slurp(log);
  EXPECT_NE(text.find("incline_test_can0"), std::string::npos) << text;
  EXPECT_NE(text.find("not commanded"), std::string::npos) << text;
  EXPECT_FALSE(fs::exists(dir / "control.sock"));
  fs::remove_all(dir);
}

}  // namespace
