#include "drivers/hokuyo/byte_stream.h"

#include <cerrno>
#include <cstdlib>
#include <cstring>
#include <system_error>

#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/stat.h>
#include <termios.h>
#include <unistd.h>

namespace incline::drivers::hokuyo {
namespace {

std::string errno_text(int err) {
  const char* name = strerrorname_np(err);
  return std::generic_category().message(err) + " (errno " + std::to_string(err) + " " +
         (name ? name : "?") + ")";
}

speed_t to_speed(int baud) noexcept {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 500000:
      return B500000;
    default:
      return B115200;
  }
}

bool set_nonblocking(int fd) noexcept {
  const int flags = ::fcntl(fd, F_GETFL, 0);
  return flags >= 0 && ::fcntl(fd, F_SETFL, flags | O_NONBLOCK) == 0;
}

// Raw 8N1, no flow control, no echo, reads return immediately.
bool make_raw(int fd, speed_t speed) noexcept {
  termios tio{};
  if (::tcgetattr(fd, &tio) != 0) return false;
  ::cfmakeraw(&tio);
  tio.c_cflag |= CLOCAL | CREAD;
  tio.c_cflag &= ~static_cast<tcflag_t>(CRTSCTS | CSTOPB | PARENB);
  tio.c_cc[VMIN] = 0;
  tio.c_cc[VTIME] = 0;
  ::cfsetispeed(&tio, speed);
  ::cfsetospeed(&tio, speed);
  return ::tcsetattr(fd, TCSANOW, &tio) == 0;
}

}  // namespace

std::string_view to_string(IoResult r) noexcept {
  switch (r) {
    case IoResult::kOk:
      return "ok";
    case IoResult::kWouldBlock:
      return "would_block";
    case IoResult::kEof:
      return "eof";
    case IoResult::kClosed:
      return "closed";
    case IoResult::kError:
      return "error";
  }
  return "?";
}

FdStream::~FdStream() {
  close();
}

void FdStream::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  connecting_ = false;
}

std::unique_ptr<FdStream> FdStream::adopt(int fd, std::string name) {
  std::unique_ptr<FdStream> s(new FdStream(Kind::kAdopted, std::move(name)));
  set_nonblocking(fd);
  struct stat st {};
  s->is_socket_ = ::fstat(fd, &st) == 0 && S_ISSOCK(st.st_mode);
  s->fd_ = fd;
  return s;
}

const char* FdStream::open_fd() noexcept {
  close();
  if (kind_ == Kind::kSerial) {
    const int fd = ::open(name_.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
    if (fd < 0) return "open";
    if (!make_raw(fd, to_speed(serial_.baud))) {
      const int saved = errno;
      ::close(fd);
      errno = saved;
      return "tcsetattr (is it a serial port?)";
    }
    ::tcflush(fd, TCIOFLUSH);  // bytes from a previous session are not ours
    fd_ = fd;
    return nullptr;
  }
  if (kind_ == Kind::kTcp) {
    const int fd = ::socket(addr_.ss_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
    if (fd < 0) return "socket";
    is_socket_ = true;
    const int one = 1;
    ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof(one));
    if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr_), addr_len_) != 0) {
      if (errno != EINPROGRESS) {
        const int saved = errno;
        ::close(fd);
        errno = saved;
        return "connect";
      }
      connecting_ = true;
    }
    fd_ = fd;
    return nullptr;
  }
  errno = EBADF;
  return "reopen of an adopted descriptor";
}

bool FdStream::connect_pending() noexcept {
  if (!connecting_) return false;
  pollfd p{fd_, POLLOUT, 0};
  if (::poll(&p, 1, 0) <= 0) return true;
  int err = 0;
  socklen_t len = sizeof(err);
  ::getsockopt(fd_, SOL_SOCKET, SO_ERROR, &err, &len);
  connecting_ = false;
  if (err != 0) {
    counters_.last_errno = err;
    close();
  }
  return false;
}

IoResult FdStream::read_some(std::span<char> buf, std::size_t& n) noexcept {
  n = 0;
  if (fd_ < 0) return IoResult::kClosed;
  if (connect_pending()) return IoResult::kWouldBlock;
  if (fd_ < 0) {
    ++counters_.errors;
    return IoResult::kError;
  }
  const ssize_t r = ::read(fd_, buf.data(), buf.size());
  if (r > 0) {
    n = static_cast<std::size_t>(r);
    counters_.bytes_read += n;
    return IoResult::kOk;
  }
  if (r == 0) {
    if (buf.empty()) return IoResult::kWouldBlock;
    // A serial port in raw mode with VMIN=0 returns 0 when idle; a socket returns 0 on EOF.
    if (kind_ == Kind::kSerial) return IoResult::kWouldBlock;
    ++counters_.errors;
    return IoResult::kEof;
  }
  const int err = errno;
  if (err == EAGAIN || err == EINTR) return IoResult::kWouldBlock;
  counters_.last_errno = err;
  ++counters_.errors;
  // EIO: a USB serial device was unplugged, or the pty's other side closed.
  return err == EIO || err == ECONNRESET || err == ENODEV ? IoResult::kEof : IoResult::kError;
}

IoResult FdStream::write_some(std::span<const char> buf, std::size_t& n) noexcept {
  n = 0;
  if (fd_ < 0) return IoResult::kClosed;
  if (connect_pending()) return IoResult::kWouldBlock;
  if (fd_ < 0) {
    ++counters_.errors;
    return IoResult::kError;
  }
  if (buf.empty()) return IoResult::kOk;
  // send() with MSG_NOSIGNAL on sockets so a vanished peer is an error, not a SIGPIPE.
  const ssize_t w = is_socket_ ? ::send(fd_, buf.data(), buf.size(), MSG_NOSIGNAL)
                               : ::write(fd_, buf.data(), buf.size());
  if (w > 0) {
    n = static_cast<std::size_t>(w);
    counters_.bytes_written += n;
    return IoResult::kOk;
  }
  const int err = w < 0 ? errno : EAGAIN;
  if (err == EAGAIN || err == EINTR) return IoResult::kWouldBlock;
  counters_.last_errno = err;
  ++counters_.errors;
  return err == EIO || err == EPIPE || err == ECONNRESET || err == ENODEV ? IoResult::kEof
                                                                          : IoResult::kError;
}

IoResult FdStream::reopen() noexcept {
  ++counters_.reopen_attempts;
  if (open_fd() != nullptr) {
    counters_.last_errno = errno;
    ++counters_.reopen_failures;
    return IoResult::kClosed;
  }
  return IoResult::kOk;
}

core::Expected<std::unique_ptr<FdStream>> open_serial(const std::string& path,
                                                      const SerialOptions& options) {
  std::unique_ptr<FdStream> s(new FdStream(FdStream::Kind::kSerial, path));
  s->serial_ = options;
  if (const char* call = s->open_fd()) {
    return core::Error{"serial " + path + ": " + call + " failed: " + errno_text(errno)};
  }
  return s;
}

core::Expected<std::unique_ptr<FdStream>> open_tcp(const std::string& host, int port) {
  const std::string where = host + ":" + std::to_string(port);
  if (port <= 0 || port > 65535) return core::Error{"tcp " + where + ": port out of range"};
  addrinfo hints{};
  hints.ai_family = AF_UNSPEC;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const int rc = ::getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res);
  if (rc != 0 || res == nullptr) {
    return core::Error{"tcp " + where + ": cannot resolve: " + ::gai_strerror(rc)};
  }
  std::unique_ptr<FdStream> s(new FdStream(FdStream::Kind::kTcp, where));
  std::memcpy(&s->addr_, res->ai_addr, res->ai_addrlen);
  s->addr_len_ = res->ai_addrlen;
  ::freeaddrinfo(res);
  if (const char* call = s->open_fd()) {
    return core::Error{"tcp " + where + ": " + call + " failed: " + errno_text(errno)};
  }
  return s;
}

core::Expected<std::pair<std::unique_ptr<FdStream>, std::unique_ptr<FdStream>>> make_stream_pair() {
  int fds[2] = {-1, -1};
  if (::socketpair(AF_UNIX, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0, fds) != 0) {
    return core::Error{"socketpair failed: " + errno_text(errno)};
  }
  return std::pair{FdStream::adopt(fds[0], "socketpair-driver"),
                   FdStream::adopt(fds[1], "socketpair-device")};
}

PtyPair::~PtyPair() {
  if (keep_slave_fd >= 0) ::close(keep_slave_fd);
}

core::Expected<PtyPair> open_pty() {
  const int master = ::posix_openpt(O_RDWR | O_NOCTTY | O_CLOEXEC);
  if (master < 0) return core::Error{"posix_openpt failed: " + errno_text(errno)};
  char name[128];
  if (::grantpt(master) != 0 || ::unlockpt(master) != 0 ||
      ::ptsname_r(master, name, sizeof(name)) != 0) {
    const int err = errno;
    ::close(master);
    return core::Error{"pty set-up failed: " + errno_text(err)};
  }
  const int slave = ::open(name, O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (slave < 0 || !make_raw(slave, B115200)) {
    const int err = errno;
    if (slave >= 0) ::close(slave);
    ::close(master);
    return core::Error{std::string("pty ") + name + ": raw mode failed: " + errno_text(err)};
  }
  PtyPair p;
  p.master = FdStream::adopt(master, std::string("pty-master:") + name);
  p.slave_path = name;
  p.keep_slave_fd = slave;
  return p;
}

}  // namespace incline::drivers::hokuyo
