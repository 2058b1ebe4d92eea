#include "drivers/hokuyo/hokuyo_driver.h"

#include <algorithm>
#include <cmath>
#include <cstring>
#include <numbers>

namespace incline::drivers::hokuyo {

std::string_view to_string(HokuyoState s) noexcept {
  switch (s) {
    case HokuyoState::kStarting:
      return "starting";
    case HokuyoState::kStreaming:
      return "streaming";
    case HokuyoState::kStale:
      return "stale";
    case HokuyoState::kSensorError:
      return "sensor_error";
    case HokuyoState::kDisconnected:
      return "disconnected";
  }
  return "?";
}

HokuyoDriver::HokuyoDriver(ByteStream& stream, const HokuyoOptions& options)
    : stream_(stream),
      options_(options),
      params_(options.params),
      parser_(std::make_unique<ScipParser>()),
      latest_(std::make_unique<core::LaserScan>()),
      intensities_(std::make_unique<std::array<std::uint32_t, core::LaserScan::kMaxBeams>>()) {
  options_.cluster = std::clamp(options_.cluster, 1, 99);
  options_.reopen_backoff_min_ns = std::max<std::int64_t>(1, options_.reopen_backoff_min_ns);
  options_.reopen_backoff_max_ns =
      std::max(options_.reopen_backoff_min_ns, options_.reopen_backoff_max_ns);
  options_.max_bytes_per_poll = std::max<std::size_t>(rx_.size(), options_.max_bytes_per_poll);
  backoff_ns_ = options_.reopen_backoff_min_ns;
}

void HokuyoDriver::queue(const ScipCommand& c) noexcept {
  char line[kMaxCommandLine];
  const std::size_t n = encode_command(c, line);
  if (n == 0 || tx_len_ + n > tx_.size()) {
    ++counters_.tx_overflows;
    return;
  }
  std::memcpy(tx_.data() + tx_len_, line, n);
  tx_len_ += n;
}

bool HokuyoDriver::flush() noexcept {
  if (tx_len_ == 0) return true;
  std::size_t n = 0;
  const IoResult r = stream_.write_some({tx_.data(), tx_len_}, n);
  if (r == IoResult::kOk) {
    std::memmove(tx_.data(), tx_.data() + n, tx_len_ - n);
    tx_len_ -= n;
    return true;
  }
  return r == IoResult::kWouldBlock;
}

void HokuyoDriver::start_sequence(std::int64_t now_ns) noexcept {
  tx_len_ = 0;
  parser_->reset();
  queue(make_simple(CommandType::kQT));
  if (options_.query_parameters) queue(make_simple(CommandType::kPP));
  queue(make_scan(options_.intensities ? CommandType::kME : CommandType::kMD, options_.start_step,
                  options_.end_step, options_.cluster, 0, 0));
  state_ = HokuyoState::kStarting;
  starting_deadline_ns_ = now_ns + options_.startup_timeout_ns;
}

void HokuyoDriver::restart(std::int64_t now_ns) noexcept {
  ++counters_.restarts;
  // Pending bytes stay queued: cutting a half-written command would garble the next one.
  queue(make_simple(CommandType::kQT));
  queue(make_scan(options_.intensities ? CommandType::kME : CommandType::kMD, options_.start_step,
                  options_.end_step, options_.cluster, 0, 0));
  next_restart_ns_ = now_ns + options_.restart_interval_ns;
}

void HokuyoDriver::disconnect(std::int64_t now_ns) noexcept {
  if (state_ != HokuyoState::kDisconnected) {
    ++counters_.disconnects;
    backoff_ns_ = options_.reopen_backoff_min_ns;
    next_reopen_ns_ = now_ns + backoff_ns_;
  }
  state_ = HokuyoState::kDisconnected;
  tx_len_ = 0;
  parser_->reset();
}

void HokuyoDriver::poll(std::int64_t now_ns) noexcept {
  if (!started_) {
    started_ = true;
    start_sequence(now_ns);
  }
  if (state_ == HokuyoState::kDisconnected) {
    if (now_ns < next_reopen_ns_) return;
    ++counters_.reopen_attempts;
    if (stream_.reopen() != IoResult::kOk) {
      ++counters_.reopen_failures;
      backoff_ns_ = std::min(backoff_ns_ * 2, options_.reopen_backoff_max_ns);
      next_reopen_ns_ = now_ns + backoff_ns_;
      return;
    }
    start_sequence(now_ns);
  }
  if (!flush()) {
    disconnect(now_ns);
    return;
  }
  std::size_t total = 0;
  while (total < options_.max_bytes_per_poll) {
    std::size_t n = 0;
    const IoResult r = stream_.read_some(rx_, n);
    if (r == IoResult::kWouldBlock) break;
    if (r != IoResult::kOk) {
      disconnect(now_ns);
      return;
    }
    total += n;
    std::size_t off = 0;
    while (off < n) {
      std::size_t used = 0;
      const ParseEvent ev = parser_->feed({rx_.data() + off, n - off}, used);
      off += used;
      if (ev == ParseEvent::kNeedMore) break;
      on_event(ev, now_ns);
    }
  }

  // Watchdog.
  const bool went_stale =
      (state_ == HokuyoState::kStreaming && now_ns - last_scan_ns_ > options_.stale_after_ns) ||
      (state_ == HokuyoState::kStarting && now_ns > starting_deadline_ns_);
  if (went_stale) {
    state_ = HokuyoState::kStale;
    ++counters_.stale_events;
    next_restart_ns_ = now_ns;
  }
  if ((state_ == HokuyoState::kStale || state_ == HokuyoState::kSensorError) &&
      now_ns >= next_restart_ns_) {
    restart(now_ns);
    if (!flush()) disconnect(now_ns);
  }
}

void HokuyoDriver::on_event(ParseEvent ev, std::int64_t now_ns) noexcept {
  switch (ev) {
    case ParseEvent::kReply:
      on_reply(parser_->reply(), now_ns);
      break;
    case ParseEvent::kGarbage:
      ++counters_.garbage_lines;
      break;
    case ParseEvent::kBadChecksum:
      ++counters_.bad_checksums;
      break;
    case ParseEvent::kLineTooLong:
      ++counters_.lines_too_long;
      break;
    case ParseEvent::kBadData:
      ++counters_.bad_data;
      break;
    case ParseEvent::kBadStatus:
      ++counters_.bad_status;
      break;
    case ParseEvent::kNeedMore:
      break;
  }
}

void HokuyoDriver::on_reply(const ScipReply& r, std::int64_t now_ns) noexcept {
  const CommandType t = r.echo.type;
  if (t == CommandType::kPP) {
    SensorParams p;
    if (r.ok() && parse_params(r, p)) {
      params_ = p;
      // Ask only for steps this sensor has (a sensor with fewer steps refuses the MD with "04";
      // the restart then uses the clamped range).
      options_.start_step = std::clamp(options_.start_step, p.amin, p.amax);
      options_.end_step = std::clamp(options_.end_step, options_.start_step, p.amax);
    }
    return;
  }
  if (t == CommandType::kMD || t == CommandType::kME || t == CommandType::kMS) {
    if (r.status == kStatusScan && r.is_scan_data()) {
      publish(r, now_ns);
      return;
    }
    if (r.ok()) return;  // the acknowledgement of our MD
    ++counters_.sensor_errors;
    counters_.last_sensor_status = r.status;
    if (state_ != HokuyoState::kSensorError) {
      state_ = HokuyoState::kSensorError;
      next_restart_ns_ = now_ns + options_.restart_interval_ns;
    }
    return;
  }
  // QT, BM, VV, II, RS, G*: nothing to do. A refused QT ("not streaming") is harmless.
}

void HokuyoDriver::publish(const ScipReply& r, std::int64_t now_ns) noexcept {
  if (r.count <= 0 || r.count > core::LaserScan::kMaxBeams || params_.ares <= 0) {
    ++counters_.bad_data;
    return;
  }
  core::LaserScan& s = *latest_;
  const double step_rad = 2.0 * std::numbers::pi / params_.ares;
  const int cluster = r.echo.cluster == 0 ? 1 : r.echo.cluster;
  // A clustered reading covers `cluster` steps; its direction is their middle.
  s.angle_min_rad =
      static_cast<float>((r.echo.start_step - params_.afrt + 0.5 * (cluster - 1)) * step_rad);
  s.angle_increment_rad = static_cast<float>(cluster * step_rad);
  s.range_min_m = static_cast<float>(params_.dmin_mm * 1e-3);
  s.range_max_m = static_cast<float>(std::min(options_.max_range_m, params_.dmax_mm * 1e-3));
  s.count = r.count;
  const auto dmin = static_cast<std::uint32_t>(params_.dmin_mm);
  const auto dmax = static_cast<std::uint32_t>(params_.dmax_mm);
  const auto max_mm =
      static_cast<std::uint32_t>(std::lround(static_cast<double>(s.range_max_m) * 1000.0));
  for (int i = 0; i < r.count; ++i) {
    const auto k = static_cast<std::size_t>(i);
    const std::uint32_t mm = r.ranges_mm[k];
    if (mm < dmin || mm > dmax || mm > max_mm) {
      s.ranges_m[k] = core::LaserScan::kInvalid;
      ++counters_.invalid_readings;
    } else {
      s.ranges_m[k] = static_cast<float>(mm) * 0.001f;
    }
    (*intensities_)[k] = r.has_intensity ? r.intensities[k] : 0;
  }
  s.stamp_ns = now_ns - options_.first_beam_age_ns;
  if (have_sensor_time_) {
    sensor_time_ms_ += static_cast<std::int64_t>((r.timestamp_ms - last_sensor_ts_) & 0xFFFFFFU);
  } else {
    have_sensor_time_ = true;
    sensor_time_ms_ = r.timestamp_ms;
  }
  last_sensor_ts_ = r.timestamp_ms;
  if (has_new_) ++counters_.scans_dropped;
  has_new_ = true;
  ++counters_.scans;
  last_scan_ns_ = now_ns;
  state_ = HokuyoState::kStreaming;
}

bool HokuyoDriver::take_scan(core::LaserScan& out) noexcept {
  if (!has_new_) return false;
  out.stamp_ns = latest_->stamp_ns;
  out.angle_min_rad = latest_->angle_min_rad;
  out.angle_increment_rad = latest_->angle_increment_rad;
  out.range_min_m = latest_->range_min_m;
  out.range_max_m = latest_->range_max_m;
  out.count = latest_->count;
  std::copy_n(latest_->ranges_m.begin(), latest_->count, out.ranges_m.begin());
  has_new_ = false;
  return true;
}

}  // namespace incline::drivers::hokuyo
