#include "core/service/control_server.h"

#include <cerrno>
#include <cstring>
#include <utility>

#include <fcntl.h>
#include <poll.h>
#include <sys/socket.h>
#include <sys/stat.h>
#include <sys/un.h>
#include <unistd.h>

namespace incline::core::service {
namespace {

std::string errno_text(int e) {
  return std::strerror(e);
}

bool fill_address(const std::string& path, sockaddr_un& addr) {
  std::memset(&addr, 0, sizeof(addr));
  addr.sun_family = AF_UNIX;
  if (path.empty() || path.size() >= sizeof(addr.sun_path)) return false;
  std::memcpy(addr.sun_path, path.c_str(), path.size() + 1);
  return true;
}

// Is someone listening on the socket file at `addr`?
bool socket_alive(const sockaddr_un& addr) {
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) return false;
  const bool alive = ::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) == 0;
  ::close(fd);
  return alive;
}

nlohmann::ordered_json goal_json(const navigator::Goal& g) {
  return {{"x", g.pose.x_m},
          {"y", g.pose.y_m},
          {"yaw", g.pose.yaw_rad},
          {"tolerance_xy", g.tolerance_xy_m},
          {"tolerance_yaw", g.tolerance_yaw_rad}};
}

}  // namespace

nlohmann::ordered_json status_json(const ServiceStatus& s) {
  if (s.seq == 0) return {{"state", "starting"}};
  const auto& n = s.navigator;
  nlohmann::ordered_json causes = nlohmann::ordered_json::array();
  for (int i = 0; i < safety::kCauseCount; ++i) {
    const auto c = static_cast<safety::StopCause>(1u << i);
    if (safety::has(s.safety_causes, c)) causes.push_back(safety::to_string(c));
  }
  return {
      {"state", navigator::to_string(n.state)},
      {"reason", navigator::to_string(n.reason)},
      {"mode", to_string(s.mode)},
      {"stamp_s", static_cast<double>(s.stamp_ns) * 1e-9},
      {"goal", n.has_goal ? goal_json(n.goal) : nlohmann::ordered_json(nullptr)},
      {"goal_index", n.goal_index},
      {"goals_pending", n.goals_pending},
      {"goals_reached", n.goals_reached},
      {"path_id", n.path_id},
      {"replans", n.replans},
      {"pose",
       {{"x", s.pose.x_m},
        {"y", s.pose.y_m},
        {"yaw", s.pose.yaw_rad},
        {"std_xy", s.pose_std_xy_m},
        {"std_yaw", s.pose_std_yaw_rad}}},
      {"safety",
       {{"state", safety::to_string(s.safety_state)},
        {"causes", causes},
        {"stops", s.safety_stops},
        {"operator_stop", s.operator_stop}}},
      {"command", {{"v", s.command.v_mps}, {"w", s.command.w_radps}}},
      {"cycles", s.cycles},
      {"deadline_misses", s.deadline_misses},
      {"last_command", {{"id", s.last_command_id}, {"result", to_string(s.last_command_result)}}},
      {"shutting_down", s.shutting_down},
  };
}

Expected<std::unique_ptr<ControlServer>> ControlServer::open(const ControlServerOptions& options,
                                                             CommandQueue& commands,
                                                             StatusMailbox& status) {
  const std::string& path = options.socket_path;
  sockaddr_un addr{};
  if (!fill_address(path, addr)) {
    return Error{"control socket '" + path + "': path empty or longer than " +
                 std::to_string(sizeof(addr.sun_path) - 1) + " bytes"};
  }
  struct stat st {};
  if (::lstat(path.c_str(), &st) == 0) {
    if (!S_ISSOCK(st.st_mode)) {
      return Error{"control socket '" + path + "': the path exists and is not a socket"};
    }
    if (socket_alive(addr)) {
      return Error{"control socket '" + path + "': another process is listening on it"};
    }
    if (::unlink(path.c_str()) != 0) {
      return Error{"control socket '" + path +
                   "': cannot remove the stale socket: " + errno_text(errno)};
    }
  }
  const int fd = ::socket(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) return Error{"control socket '" + path + "': socket(): " + errno_text(errno)};
  if (::bind(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof(addr)) != 0) {
    const int e = errno;
    ::close(fd);
    return Error{"control socket '" + path + "': bind(): " + errno_text(e)};
  }
  // The directory (systemd RuntimeDirectoryMode=0750) keeps others out in the moment between
  // bind() and chmod().
  if (::chmod(path.c_str(), static_cast<mode_t>(options.socket_mode)) != 0 ||
      ::listen(fd, 16) != 0) {
    const int e = errno;
    ::close(fd);
    ::unlink(path.c_str());
    return Error{"control socket '" + path + "': chmod()/listen(): " + errno_text(e)};
  }
  return std::unique_ptr<ControlServer>(new ControlServer(options, fd, commands, status));
}

ControlServer::ControlServer(const ControlServerOptions& options, int listen_fd,
                             CommandQueue& commands, StatusMailbox& status)
    : options_(options), listen_fd_(listen_fd), commands_(commands), status_(status) {}

ControlServer::~ControlServer() {
  for (auto& c : clients_) ::close(c->fd);
  if (listen_fd_ >= 0) {
    ::close(listen_fd_);
    ::unlink(options_.socket_path.c_str());
  }
}

ControlServer::PollResult ControlServer::poll_once(int timeout_ms, int extra_fd) {
  std::vector<pollfd> fds;
  fds.reserve(clients_.size() + 2);
  fds.push_back({listen_fd_, POLLIN, 0});
  fds.push_back({extra_fd, POLLIN, 0});  // a negative fd is ignored by poll()
  for (const auto& c : clients_) {
    // A client that closed its side only waits for its answers to drain.
    short ev = c->closing ? short{0} : short{POLLIN};
    if (!c->out.empty()) ev = static_cast<short>(ev | POLLOUT);
    fds.push_back({c->fd, ev, 0});
  }
  PollResult result;
  const int n = ::poll(fds.data(), fds.size(), timeout_ms);
  if (n <= 0) return result;  // timeout, or EINTR: nothing to do
  result.events = n;
  result.extra_ready = extra_fd >= 0 && (fds[1].revents & (POLLIN | POLLHUP | POLLERR)) != 0;

  std::vector<std::unique_ptr<Client>> keep;
  keep.reserve(clients_.size());
  for (std::size_t i = 0; i < clients_.size(); ++i) {
    Client& c = *clients_[i];
    const short re = fds[i + 2].revents;
    bool alive = true;
    if (!c.closing && (re & (POLLIN | POLLHUP | POLLERR)) != 0) alive = read_client(c);
    if (c.closing && (re & (POLLHUP | POLLERR)) != 0) alive = false;
    if (alive && !c.out.empty()) alive = flush_client(c);
    if (alive && c.closing && c.out.empty()) alive = false;
    if (alive) {
      keep.push_back(std::move(clients_[i]));
    } else {
      ::close(c.fd);
    }
  }
  clients_ = std::move(keep);
  if ((fds[0].revents & POLLIN) != 0) accept_clients();
  return result;
}

void ControlServer::accept_clients() {
  for (;;) {
    const int fd = ::accept4(listen_fd_, nullptr, nullptr, SOCK_NONBLOCK | SOCK_CLOEXEC);
    if (fd < 0) return;  // EAGAIN: no more
    if (clients_.size() >= options_.max_clients) {
      static constexpr char kMsg[] =
          "{\"ok\":false,\"error\":\"too_many_clients\",\"message\":\"too many clients\"}\n";
      [[maybe_unused]] const auto w = ::send(fd, kMsg, sizeof(kMsg) - 1, MSG_NOSIGNAL);
      ::close(fd);
      ++stats_.clients_refused;
      continue;
    }
    auto c = std::make_unique<Client>();
    c->fd = fd;
    c->in.reserve(options_.max_line_bytes);
    clients_.push_back(std::move(c));
    ++stats_.clients_accepted;
  }
}

bool ControlServer::read_client(Client& c) {
  char buf[4096];
  for (;;) {
    const ssize_t n = ::recv(c.fd, buf, sizeof(buf), 0);
    if (n == 0) {
      // Peer finished sending: a last line without "\n" still counts.
      if (!c.in.empty() || c.overlong) handle_line(c, c.in, c.overlong);
      c.in.clear();
      c.overlong = false;
      c.closing = true;
      return true;
    }
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
      if (errno == EINTR) continue;
      ++stats_.clients_dropped;
      return false;
    }
    for (ssize_t i = 0; i < n; ++i) {
      const char ch = buf[i];
      if (ch == '\n') {
        handle_line(c, c.in, c.overlong);
        c.in.clear();
        c.overlong = false;
      } else if (c.in.size() < options_.max_line_bytes) {
        c.in.push_back(ch);
      } else {
        c.overlong = true;  // bounded memory: drop the rest of this line
      }
    }
    if (c.out.size() > options_.max_output_bytes) {
      ++stats_.clients_dropped;  // not reading its answers; never wait for it
      return false;
    }
  }
}

bool ControlServer::flush_client(Client& c) {
  while (!c.out.empty()) {
    const ssize_t n = ::send(c.fd, c.out.data(), c.out.size(), MSG_NOSIGNAL);
    if (n < 0) {
      if (errno == EAGAIN || errno == EWOULDBLOCK) return true;
      if (errno == EINTR) continue;
      if (!c.closing) ++stats_.clients_dropped;
      return false;
    }
    c.out.erase(0, static_cast<std::size_t>(n));
  }
  return true;
}

void ControlServer::answer(Client& c, const nlohmann::ordered_json& j) {
  c.out += j.dump(-1, ' ', false, nlohmann::ordered_json::error_handler_t::replace);
  c.out += '\n';
}

void ControlServer::handle_line(Client& c, std::string_view line, bool overlong) {
  ++stats_.lines;
  ParseResult p;
  if (overlong) {
    p.error = ParseError::kTooLong;
  } else {
    p = parse_line(line);
  }
  if (!p.ok()) {
    ++stats_.errors;
    nlohmann::ordered_json j = {
        {"ok", false}, {"error", to_string(p.error)}, {"message", describe(p.error)}};
    if (p.argument > 0) j["argument"] = p.argument;
    answer(c, j);
    return;
  }
  ControlCommand cmd = p.command;
  if (cmd.kind == CommandKind::kStatus) {
    ++stats_.status_requests;
    status_.fetch();
    answer(c,
           {{"ok", true}, {"command", "status"}, {"status", status_json(status_.read_buffer())}});
    return;
  }
  cmd.id = next_id_;
  if (!commands_.try_push(static_cast<const ControlCommand&>(cmd))) {
    ++stats_.busy;
    answer(c, {{"ok", false},
               {"error", "busy"},
               {"message", "the control loop has not taken the previous commands yet; retry"}});
    return;
  }
  ++next_id_;
  ++stats_.commands;
  nlohmann::ordered_json j = {{"ok", true}, {"command", to_string(p.command.kind)}, {"id", cmd.id}};
  if (p.command.kind == CommandKind::kGoal) {
    j["goal"] = {{"x", p.command.x_m}, {"y", p.command.y_m}, {"yaw", p.command.yaw_rad}};
    if (p.command.tolerance_xy_m > 0.0) {
      j["goal"]["tolerance_xy"] = p.command.tolerance_xy_m;
      j["goal"]["tolerance_yaw"] = p.command.tolerance_yaw_rad;
    }
  }
  answer(c, j);
}

}  // namespace incline::core::service
