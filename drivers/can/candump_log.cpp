#include "drivers/can/candump_log.h"

#include <cerrno>
#include <charconv>
#include <cstring>
#include <fstream>
#include <system_error>
#include <utility>

#include <linux/can/error.h>

namespace incline::drivers::can {
namespace {

constexpr char kHex[] = "0123456789ABCDEF";

int hex_value(char c) noexcept {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

// Writes `value` as exactly `digits` hex digits.
void put_hex(char* out, std::uint32_t value, int digits) noexcept {
  for (int i = digits - 1; i >= 0; --i) {
    out[i] = kHex[value & 0xF];
    value >>= 4;
  }
}

}  // namespace

std::size_t format_candump_line(const Frame& frame, std::int64_t stamp_ns,
                                std::string_view interface, std::span<char> out) noexcept {
  if (frame.len > 8 || interface.size() > 15 || stamp_ns < 0) return 0;
  char buf[kCandumpLineMax + 16];
  std::size_t n = 0;
  buf[n++] = '(';
  const auto sec = static_cast<std::uint64_t>(stamp_ns / 1'000'000'000);
  const auto usec = static_cast<std::uint64_t>((stamp_ns % 1'000'000'000) / 1000);
  // candump -l prints 10-digit zero-padded seconds and 6-digit microseconds.
  char digits[24];
  auto [end, ec] = std::to_chars(digits, digits + sizeof(digits), sec);
  if (ec != std::errc{}) return 0;
  const auto len = static_cast<std::size_t>(end - digits);
  for (std::size_t i = len; i < 10; ++i) buf[n++] = '0';
  std::memcpy(buf + n, digits, len);
  n += len;
  buf[n++] = '.';
  std::uint64_t u = usec;
  for (int i = 5; i >= 0; --i) {
    buf[n + static_cast<std::size_t>(i)] = static_cast<char>('0' + u % 10);
    u /= 10;
  }
  n += 6;
  buf[n++] = ')';
  buf[n++] = ' ';
  if (!interface.empty()) std::memcpy(buf + n, interface.data(), interface.size());
  n += interface.size();
  buf[n++] = ' ';
  if ((frame.can_id & CAN_ERR_FLAG) != 0) {
    put_hex(buf + n, frame.can_id & (CAN_ERR_MASK | CAN_ERR_FLAG), 8);
    n += 8;
  } else if ((frame.can_id & CAN_EFF_FLAG) != 0) {
    put_hex(buf + n, frame.can_id & CAN_EFF_MASK, 8);
    n += 8;
  } else {
    put_hex(buf + n, frame.can_id & CAN_SFF_MASK, 3);
    n += 3;
  }
  buf[n++] = '#';
  if ((frame.can_id & CAN_RTR_FLAG) != 0) {
    buf[n++] = 'R';
    if (frame.len > 0) buf[n++] = kHex[frame.len];
  } else {
    for (std::size_t i = 0; i < frame.len; ++i) {
      buf[n++] = kHex[frame.data[i] >> 4];
      buf[n++] = kHex[frame.data[i] & 0xF];
    }
  }
  buf[n++] = '\n';
  if (n > out.size()) return 0;
  std::memcpy(out.data(), buf, n);
  return n;
}

core::Expected<LoggedFrame> parse_candump_line(std::string_view line) {
  while (!line.empty() && (line.back() == '\n' || line.back() == '\r')) line.remove_suffix(1);
  LoggedFrame lf;
  // "(seconds.micro)"
  if (line.empty() || line.front() != '(') {
    return core::Error{"expected '(' and a timestamp at the start of the line"};
  }
  const auto close = line.find(')');
  if (close == std::string_view::npos) return core::Error{"timestamp has no closing ')'"};
  const std::string_view stamp = line.substr(1, close - 1);
  const auto dot = stamp.find('.');
  if (dot == std::string_view::npos || dot == 0 || stamp.size() - dot - 1 != 6) {
    return core::Error{"timestamp '" + std::string(stamp) +
                       "' is not seconds.microseconds (6 digits after the dot)"};
  }
  std::uint64_t sec = 0;
  std::uint64_t usec = 0;
  const char* s0 = stamp.data();
  auto r1 = std::from_chars(s0, s0 + dot, sec);
  auto r2 = std::from_chars(s0 + dot + 1, s0 + stamp.size(), usec);
  if (r1.ec != std::errc{} || r1.ptr != s0 + dot || r2.ec != std::errc{} ||
      r2.ptr != s0 + stamp.size() || sec > 9'000'000'000ULL) {
    return core::Error{"timestamp '" + std::string(stamp) + "' is not a number"};
  }
  lf.stamp_ns = static_cast<std::int64_t>(sec * 1'000'000'000ULL + usec * 1000ULL);

  std::string_view rest = line.substr(close + 1);
  if (rest.empty() || rest.front() != ' ') return core::Error{"expected ' ' after the timestamp"};
  rest.remove_prefix(1);
  const auto sp = rest.find(' ');
  if (sp == std::string_view::npos || sp == 0) {
    return core::Error{"expected an interface name and a frame after the timestamp"};
  }
  lf.interface = std::string(rest.substr(0, sp));
  if (lf.interface.size() > 15) return core::Error{"interface name longer than 15 characters"};
  std::string_view fr = rest.substr(sp + 1);
  // candump may append extra fields after a space (e.g. " T" / " R" direction markers).
  if (const auto sp2 = fr.find(' '); sp2 != std::string_view::npos) fr = fr.substr(0, sp2);

  const auto hash = fr.find('#');
  if (hash == std::string_view::npos)
    return core::Error{"frame '" + std::string(fr) + "' has no '#'"};
  if (hash + 1 < fr.size() && fr[hash + 1] == '#') {
    return core::Error{"CAN FD frame '" + std::string(fr) +
                       "' is not supported (classic CAN only)"};
  }
  if (hash != 3 && hash != 8) {
    return core::Error{"frame id '" + std::string(fr.substr(0, hash)) +
                       "' must have 3 (standard) or 8 (extended/error) hex digits"};
  }
  std::uint32_t id = 0;
  for (std::size_t i = 0; i < hash; ++i) {
    const int v = hex_value(fr[i]);
    if (v < 0) return core::Error{"frame id '" + std::string(fr.substr(0, hash)) + "' is not hex"};
    id = (id << 4) | static_cast<std::uint32_t>(v);
  }
  Frame& f = lf.frame;
  if (hash == 3) {
    if (id > CAN_SFF_MASK) return core::Error{"standard id above 0x7FF"};
    f.can_id = id;
  } else {
    f.can_id = id;
    if ((id & CAN_ERR_FLAG) == 0) f.can_id = (id & CAN_EFF_MASK) | CAN_EFF_FLAG;
  }
  std::string_view data = fr.substr(hash + 1);
  if (!data.empty() && (data.front() == 'R' || data.front() == 'r')) {
    f.can_id |= CAN_RTR_FLAG;
    data.remove_prefix(1);
    if (data.size() == 1 && hex_value(data.front()) >= 0 && hex_value(data.front()) <= 8) {
      f.len = static_cast<std::uint8_t>(hex_value(data.front()));
    } else if (!data.empty()) {
      return core::Error{"remote frame length '" + std::string(data) + "' is not 0..8"};
    }
    return lf;
  }
  // Optional "_X" raw DLC 9..15 suffix (len8_dlc); payload stays 8 bytes.
  if (const auto us = data.find('_'); us != std::string_view::npos) {
    const std::string_view dlc = data.substr(us + 1);
    data = data.substr(0, us);
    if (dlc.size() != 1 || hex_value(dlc.front()) < 9) {
      return core::Error{"raw DLC suffix '_" + std::string(dlc) + "' is not 9..F"};
    }
    f.len8_dlc = static_cast<std::uint8_t>(hex_value(dlc.front()));
  }
  std::size_t n = 0;
  for (std::size_t i = 0; i < data.size();) {
    if (data[i] == '.') {  // can-utils accepts '.' between bytes
      ++i;
      continue;
    }
    if (n == 8) return core::Error{"more than 8 data bytes in '" + std::string(fr) + "'"};
    if (i + 1 >= data.size())
      return core::Error{"odd number of hex digits in '" + std::string(fr) + "'"};
    const int hi = hex_value(data[i]);
    const int lo = hex_value(data[i + 1]);
    if (hi < 0 || lo < 0) return core::Error{"data '" + std::string(data) + "' is not hex"};
    f.data[n++] = static_cast<std::uint8_t>(hi * 16 + lo);
    i += 2;
  }
  f.len = static_cast<std::uint8_t>(n);
  if (f.len8_dlc != 0 && n != 8) return core::Error{"raw DLC suffix needs 8 data bytes"};
  return lf;
}

core::Expected<std::vector<LoggedFrame>> read_candump_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) return core::Error{path + ": cannot open: " + std::generic_category().message(errno)};
  std::vector<LoggedFrame> frames;
  std::string line;
  std::size_t lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.find_first_not_of(" \t\r") == std::string::npos) continue;
    auto parsed = parse_candump_line(line);
    if (!parsed) return core::Error{path + ":" + std::to_string(lineno) + ": " + parsed.error()};
    frames.push_back(std::move(parsed.value()));
  }
  if (in.bad()) return core::Error{path + ": read error"};
  return frames;
}

core::Expected<CandumpWriter> CandumpWriter::open(const std::string& path) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr)
    return core::Error{path + ": cannot create: " + std::generic_category().message(errno)};
  return CandumpWriter(f);
}

CandumpWriter::CandumpWriter(CandumpWriter&& other) noexcept
    : file_(std::exchange(other.file_, nullptr)), failed_(other.failed_) {}

CandumpWriter& CandumpWriter::operator=(CandumpWriter&& other) noexcept {
  if (this != &other) {
    close();
    file_ = std::exchange(other.file_, nullptr);
    failed_ = other.failed_;
  }
  return *this;
}

CandumpWriter::~CandumpWriter() {
  close();
}

bool CandumpWriter::write(const Frame& frame, std::int64_t stamp_ns, std::string_view interface) {
  if (file_ == nullptr) return false;
  char buf[kCandumpLineMax];
  const std::size_t n = format_candump_line(frame, stamp_ns, interface, buf);
  if (n == 0 || std::fwrite(buf, 1, n, file_) != n) {
    failed_ = true;
    return false;
  }
  return true;
}

bool CandumpWriter::close() {
  if (file_ == nullptr) return !failed_;
  if (std::fclose(file_) != 0) failed_ = true;
  file_ = nullptr;
  return !failed_;
}

CanLogReplay::CanLogReplay(std::vector<LoggedFrame> frames, const Options& options,
                           std::string name)
    : frames_(std::move(frames)), options_(options), name_(std::move(name)) {
  if (!(options_.speed > 0.0)) options_.speed = 1.0;
}

CanResult CanLogReplay::send(const Frame& frame, std::int64_t /*now_ns*/) noexcept {
  last_sent_ = frame;
  ++counters_.tx_frames;
  return CanResult::kOk;
}

CanResult CanLogReplay::receive(Frame& out, std::int64_t now_ns) noexcept {
  while (next_ < frames_.size()) {
    const LoggedFrame& lf = frames_[next_];
    if (!options_.interface_filter.empty() && lf.interface != options_.interface_filter) {
      ++next_;
      continue;
    }
    if (!started_) {
      started_ = true;
      log_t0_ns_ = lf.stamp_ns;
      now_t0_ns_ = now_ns;
    }
    const double due = static_cast<double>(now_t0_ns_) +
                       static_cast<double>(lf.stamp_ns - log_t0_ns_) / options_.speed;
    if (due > static_cast<double>(now_ns)) return CanResult::kEmpty;
    ++next_;
    if ((lf.frame.can_id & CAN_ERR_FLAG) != 0) {
      ++counters_.error_frames;
      // Same interpretation as the live backend (linux/can/error.h layout).
      const canid_t cls = lf.frame.can_id & CAN_ERR_MASK;
      if ((cls & CAN_ERR_BUSOFF) != 0) {
        if (state_ != CanState::kBusOff) ++counters_.bus_off_events;
        state_ = CanState::kBusOff;
      } else if ((cls & CAN_ERR_RESTARTED) != 0) {
        state_ = CanState::kActive;
      }
      if ((cls & CAN_ERR_ACK) != 0) ++counters_.ack_errors;
      continue;
    }
    if (state_ == CanState::kBusOff) state_ = CanState::kActive;
    out = lf.frame;
    ++counters_.rx_frames;
    return CanResult::kOk;
  }
  return CanResult::kEmpty;
}

CanResult CanLogReplay::reopen(std::int64_t /*now_ns*/) noexcept {
  ++counters_.reopen_attempts;
  state_ = CanState::kActive;
  return CanResult::kOk;
}

}  // namespace incline::drivers::can
