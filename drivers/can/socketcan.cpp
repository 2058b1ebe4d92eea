#include "drivers/can/socketcan.h"

#include <cerrno>
#include <cstring>
#include <system_error>
#include <utility>

#include <fcntl.h>
#include <linux/can/error.h>
#include <linux/can/raw.h>
#include <net/if.h>
#include <sys/ioctl.h>
#include <sys/socket.h>
#include <unistd.h>

namespace incline::drivers::can {

ErrorFrameInfo decode_error_frame(const Frame& frame) noexcept {
  ErrorFrameInfo info;
  if ((frame.can_id & CAN_ERR_FLAG) == 0) return info;
  const canid_t cls = frame.can_id & CAN_ERR_MASK;
  info.bus_off = (cls & CAN_ERR_BUSOFF) != 0;
  info.restarted = (cls & CAN_ERR_RESTARTED) != 0;
  info.ack_error = (cls & CAN_ERR_ACK) != 0;
  info.tx_timeout = (cls & CAN_ERR_TX_TIMEOUT) != 0;
  info.bus_error = (cls & (CAN_ERR_BUSERROR | CAN_ERR_PROT)) != 0;
  if ((cls & CAN_ERR_CRTL) != 0 && frame.len >= 2) {
    const std::uint8_t c = frame.data[1];
    info.controller_passive = (c & (CAN_ERR_CRTL_RX_PASSIVE | CAN_ERR_CRTL_TX_PASSIVE)) != 0;
    info.controller_warning = (c & (CAN_ERR_CRTL_RX_WARNING | CAN_ERR_CRTL_TX_WARNING)) != 0;
    info.controller_active = (c & CAN_ERR_CRTL_ACTIVE) != 0;
    info.rx_overflow = (c & (CAN_ERR_CRTL_RX_OVERFLOW | CAN_ERR_CRTL_TX_OVERFLOW)) != 0;
  }
  return info;
}

CanState next_state(CanState current, const ErrorFrameInfo& info) noexcept {
  if (current == CanState::kClosed) return current;
  if (info.bus_off) return CanState::kBusOff;
  if (info.restarted || info.controller_active) return CanState::kActive;
  if (info.controller_passive) return CanState::kErrorPassive;
  return current;
}

std::string socketcan_error_message(const std::string& interface, const char* call, int err) {
  const char* errname = strerrorname_np(err);
  std::string msg = "SocketCAN " + interface + ": " + call +
                    " failed: " + std::generic_category().message(err) + " (errno " +
                    std::to_string(err) + " " + (errname ? errname : "?") + ")";
  if (err == EAFNOSUPPORT) {
    msg +=
        ": this kernel has no CAN support (load can and can_raw: `modprobe can_raw`), or run "
        "in loopback mode";
  } else if (err == ENODEV || err == ENXIO) {
    msg += ": no such CAN interface (is the adapter plugged in? `ip link show " + interface + "`)";
  } else if (err == ENETDOWN) {
    msg += ": interface is down (`ip link set " + interface +
           " up type can bitrate 500000 restart-ms 100`)";
  }
  return msg;
}

SocketCanBus::SocketCanBus(std::string interface, SocketCanOptions options)
    : interface_(std::move(interface)), options_(std::move(options)) {}

SocketCanBus::~SocketCanBus() {
  close_socket();
}

void SocketCanBus::close_socket() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  state_ = CanState::kClosed;
}

const char* SocketCanBus::open_socket() noexcept {
  close_socket();
  const int fd = ::socket(PF_CAN, SOCK_RAW | SOCK_NONBLOCK | SOCK_CLOEXEC, CAN_RAW);
  if (fd < 0) return "socket(PF_CAN, SOCK_RAW, CAN_RAW)";
  auto fail = [fd](const char* call) {
    const int saved = errno;
    ::close(fd);
    errno = saved;
    return call;
  };
  if (interface_.size() >= IFNAMSIZ) {
    errno = ENAMETOOLONG;
    return fail("interface name");
  }
  ifreq ifr{};
  std::memcpy(ifr.ifr_name, interface_.c_str(), interface_.size() + 1);
  if (::ioctl(fd, SIOCGIFINDEX, &ifr) < 0) return fail("ioctl(SIOCGIFINDEX)");
  if (!options_.filters.empty()) {
    if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_FILTER, options_.filters.data(),
                     static_cast<socklen_t>(options_.filters.size() * sizeof(can_filter))) < 0) {
      return fail("setsockopt(CAN_RAW_FILTER)");
    }
  }
  if (::setsockopt(fd, SOL_CAN_RAW, CAN_RAW_ERR_FILTER, &options_.error_mask,
                   sizeof(options_.error_mask)) < 0) {
    return fail("setsockopt(CAN_RAW_ERR_FILTER)");
  }
  if (options_.receive_buffer_bytes > 0 &&
      ::setsockopt(fd, SOL_SOCKET, SO_RCVBUF, &options_.receive_buffer_bytes,
                   sizeof(options_.receive_buffer_bytes)) < 0) {
    return fail("setsockopt(SO_RCVBUF)");
  }
  sockaddr_can addr{};
  addr.can_family = AF_CAN;
  addr.can_ifindex = ifr.ifr_ifindex;
  if (::bind(fd, reinterpret_cast<sockaddr*>(&addr), sizeof(addr)) < 0) return fail("bind");
  fd_ = fd;
  state_ = CanState::kActive;
  return nullptr;
}

core::Expected<std::unique_ptr<SocketCanBus>> SocketCanBus::open(const std::string& interface,
                                                                 const SocketCanOptions& options) {
  std::unique_ptr<SocketCanBus> bus(new SocketCanBus(interface, options));
  if (const char* call = bus->open_socket()) {
    return core::Error{socketcan_error_message(interface, call, errno)};
  }
  return bus;
}

void SocketCanBus::note_error(int err) noexcept {
  ++counters_.io_errors;
  counters_.last_errno = err;
}

CanResult SocketCanBus::send(const Frame& frame, std::int64_t /*now_ns*/) noexcept {
  if (fd_ < 0) {
    ++counters_.tx_refused;
    return CanResult::kClosed;
  }
  if (state_ == CanState::kBusOff) {
    ++counters_.tx_refused;
    return CanResult::kBusOff;
  }
  const ssize_t n = ::write(fd_, &frame, sizeof(frame));
  if (n == static_cast<ssize_t>(sizeof(frame))) {
    ++counters_.tx_frames;
    return CanResult::kOk;
  }
  const int err = n < 0 ? errno : EIO;
  counters_.last_errno = err;
  if (err == EAGAIN || err == ENOBUFS) {
    // The qdisc/controller queue is full: nothing acknowledges our frames (base off) or the
    // bus is saturated. Drop and count; never wait.
    ++counters_.tx_full;
    return CanResult::kTxFull;
  }
  if (err == ENETDOWN) {
    if (state_ != CanState::kBusOff) ++counters_.bus_off_events;
    state_ = CanState::kBusOff;
    ++counters_.tx_refused;
    return CanResult::kBusOff;
  }
  note_error(err);
  return CanResult::kIoError;
}

CanResult SocketCanBus::receive(Frame& out, std::int64_t /*now_ns*/) noexcept {
  if (fd_ < 0) return CanResult::kClosed;
  // Error frames are consumed here; bound the work per call so an error storm cannot stall the
  // control cycle.
  for (int budget = 64; budget > 0; --budget) {
    Frame f{};
    const ssize_t n = ::read(fd_, &f, sizeof(f));
    if (n < 0) {
      const int err = errno;
      if (err == EAGAIN)
        return state_ == CanState::kBusOff ? CanResult::kBusOff : CanResult::kEmpty;
      counters_.last_errno = err;
      if (err == ENETDOWN) {
        if (state_ != CanState::kBusOff) ++counters_.bus_off_events;
        state_ = CanState::kBusOff;
        return CanResult::kBusOff;
      }
      note_error(err);
      return CanResult::kIoError;
    }
    if (n != static_cast<ssize_t>(sizeof(f))) {
      note_error(EPROTO);
      continue;
    }
    if ((f.can_id & CAN_ERR_FLAG) != 0) {
      ++counters_.error_frames;
      const ErrorFrameInfo info = decode_error_frame(f);
      if (info.ack_error) ++counters_.ack_errors;
      if (info.controller_passive || info.controller_warning || info.rx_overflow) {
        ++counters_.controller_errors;
      }
      if (info.rx_overflow) ++counters_.rx_overflows;
      const CanState next = next_state(state_, info);
      if (next == CanState::kBusOff && state_ != CanState::kBusOff) ++counters_.bus_off_events;
      state_ = next;
      continue;
    }
    // A data frame proves the controller is receiving again (restart-ms recovered it).
    if (state_ == CanState::kBusOff) state_ = CanState::kActive;
    out = f;
    ++counters_.rx_frames;
    return CanResult::kOk;
  }
  return CanResult::kEmpty;
}

CanResult SocketCanBus::reopen(std::int64_t /*now_ns*/) noexcept {
  ++counters_.reopen_attempts;
  if (open_socket() != nullptr) {
    ++counters_.reopen_failures;
    counters_.last_errno = errno;
    return CanResult::kClosed;
  }
  return CanResult::kOk;
}

}  // namespace incline::drivers::can
