#include "drivers/segway/rmp_codec.h"

#include <cmath>
#include <type_traits>
#include <utility>

namespace incline::drivers::segway {
namespace {

// Slot helpers: four big-endian 16-bit slots; 32-bit values low word first.
void put_slot(Frame& f, int slot, std::uint16_t v) noexcept {
  f.data[2 * slot] = static_cast<std::uint8_t>(v >> 8);
  f.data[2 * slot + 1] = static_cast<std::uint8_t>(v & 0xFF);
}
void put_slot(Frame& f, int slot, std::int16_t v) noexcept {
  put_slot(f, slot, static_cast<std::uint16_t>(v));
}
void put_u32(Frame& f, int slot, std::int32_t v) noexcept {
  const auto u = static_cast<std::uint32_t>(v);
  put_slot(f, slot, static_cast<std::uint16_t>(u & 0xFFFF));
  put_slot(f, slot + 1, static_cast<std::uint16_t>(u >> 16));
}
std::uint16_t get_u16(const Frame& f, int slot) noexcept {
  return static_cast<std::uint16_t>((f.data[2 * slot] << 8) | f.data[2 * slot + 1]);
}
std::int16_t get_i16(const Frame& f, int slot) noexcept {
  return static_cast<std::int16_t>(get_u16(f, slot));
}
std::int32_t get_i32(const Frame& f, int slot) noexcept {
  const std::uint32_t lo = get_u16(f, slot);
  const std::uint32_t hi = get_u16(f, slot + 1);
  return static_cast<std::int32_t>(lo | (hi << 16));
}

Frame blank(std::uint32_t id) noexcept {
  Frame f{};
  f.can_id = id;
  f.len = 8;
  return f;
}

// Common checks for a frame expected to carry `id`.
DecodeStatus check(const Frame& f, std::uint32_t id, bool allow_empty = false) noexcept {
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
    return DecodeStatus::kNotStandard;
  }
  if ((f.can_id & CAN_SFF_MASK) != id) return DecodeStatus::kUnknownId;
  if (f.len == 8 || (allow_empty && f.len == 0)) return DecodeStatus::kOk;
  return DecodeStatus::kBadLength;
}

}  // namespace

std::string_view to_string(DecodeStatus s) noexcept {
  switch (s) {
    case DecodeStatus::kOk:
      return "ok";
    case DecodeStatus::kUnknownId:
      return "unknown_id";
    case DecodeStatus::kBadLength:
      return "bad_length";
    case DecodeStatus::kNotStandard:
      return "not_standard";
    case DecodeStatus::kOutOfRange:
      return "out_of_range";
    case DecodeStatus::kBadConfig:
      return "bad_config";
  }
  return "?";
}

Frame encode(const BuildInfo& m) noexcept {
  Frame f = blank(kIdBuildInfo);
  put_slot(f, 0, m.build_id);
  return f;
}
Frame encode(const PitchRoll& m) noexcept {
  Frame f = blank(kIdPitchRoll);
  put_slot(f, 0, m.pitch);
  put_slot(f, 1, m.pitch_rate);
  put_slot(f, 2, m.roll);
  put_slot(f, 3, m.roll_rate);
  return f;
}
Frame encode(const WheelRates& m) noexcept {
  Frame f = blank(kIdWheelRates);
  put_slot(f, 0, m.left_velocity);
  put_slot(f, 1, m.right_velocity);
  put_slot(f, 2, m.yaw_rate);
  put_slot(f, 3, m.servo_frames);
  return f;
}
Frame encode(const WheelDistances& m) noexcept {
  Frame f = blank(kIdWheelDistances);
  put_u32(f, 0, m.left);
  put_u32(f, 2, m.right);
  return f;
}
Frame encode(const ForeAftYaw& m) noexcept {
  Frame f = blank(kIdForeAftYaw);
  put_u32(f, 0, m.fore_aft);
  put_u32(f, 2, m.yaw);
  return f;
}
Frame encode(const MotorTorques& m) noexcept {
  Frame f = blank(kIdMotorTorques);
  put_slot(f, 0, m.left);
  put_slot(f, 1, m.right);
  return f;
}
Frame encode(const ModeBattery& m) noexcept {
  Frame f = blank(kIdModeBattery);
  put_slot(f, 0, m.operational_mode);
  put_slot(f, 1, m.gain_schedule);
  put_slot(f, 2, m.ui_battery);
  put_slot(f, 3, m.base_battery);
  return f;
}
Frame encode(const CommandEcho& m) noexcept {
  Frame f = blank(kIdCommandEcho);
  put_slot(f, 0, m.velocity);
  put_slot(f, 1, m.turn);
  return f;
}
Frame encode(const CuStatus& m) noexcept {
  Frame f = blank(kIdCuStatus);
  put_slot(f, 0, m.controller_mode);
  put_slot(f, 1, m.word1);
  put_slot(f, 2, m.word2);
  return f;
}
Frame encode(const MotionCommand& m) noexcept {
  Frame f = blank(kIdCommand);
  put_slot(f, 0, m.velocity);
  put_slot(f, 1, m.turn);
  put_slot(f, 2, m.config_id);
  put_slot(f, 3, m.config_param);
  return f;
}
Frame encode(const Shutdown& /*m*/) noexcept {
  return blank(kIdShutdown);
}

namespace {
// std::get_if per alternative instead of std::visit: no bad_variant_access path.
template <std::size_t... I>
Frame encode_alternative(const RmpMessage& m, std::index_sequence<I...> /*unused*/) noexcept {
  Frame f{};
  ((m.index() == I ? static_cast<void>(f = encode(*std::get_if<I>(&m))) : static_cast<void>(0)),
   ...);
  return f;
}
}  // namespace

Frame encode(const RmpMessage& m) noexcept {
  return encode_alternative(m, std::make_index_sequence<std::variant_size_v<RmpMessage>>{});
}

DecodeStatus decode(const Frame& f, BuildInfo& out) noexcept {
  const DecodeStatus s = check(f, kIdBuildInfo);
  if (s == DecodeStatus::kOk) out.build_id = get_u16(f, 0);
  return s;
}
DecodeStatus decode(const Frame& f, PitchRoll& out) noexcept {
  const DecodeStatus s = check(f, kIdPitchRoll);
  if (s == DecodeStatus::kOk) {
    out = {get_i16(f, 0), get_i16(f, 1), get_i16(f, 2), get_i16(f, 3)};
  }
  return s;
}
DecodeStatus decode(const Frame& f, WheelRates& out) noexcept {
  const DecodeStatus s = check(f, kIdWheelRates);
  if (s == DecodeStatus::kOk) {
    out = {get_i16(f, 0), get_i16(f, 1), get_i16(f, 2), get_u16(f, 3)};
  }
  return s;
}
DecodeStatus decode(const Frame& f, WheelDistances& out) noexcept {
  const DecodeStatus s = check(f, kIdWheelDistances);
  if (s == DecodeStatus::kOk) out = {get_i32(f, 0), get_i32(f, 2)};
  return s;
}
DecodeStatus decode(const Frame& f, ForeAftYaw& out) noexcept {
  const DecodeStatus s = check(f, kIdForeAftYaw);
  if (s == DecodeStatus::kOk) out = {get_i32(f, 0), get_i32(f, 2)};
  return s;
}
DecodeStatus decode(const Frame& f, MotorTorques& out) noexcept {
  const DecodeStatus s = check(f, kIdMotorTorques);
  if (s == DecodeStatus::kOk) out = {get_i16(f, 0), get_i16(f, 1)};
  return s;
}
DecodeStatus decode(const Frame& f, ModeBattery& out) noexcept {
  const DecodeStatus s = check(f, kIdModeBattery);
  if (s == DecodeStatus::kOk) {
    out = {get_u16(f, 0), get_u16(f, 1), get_u16(f, 2), get_u16(f, 3)};
  }
  return s;
}
DecodeStatus decode(const Frame& f, CommandEcho& out) noexcept {
  const DecodeStatus s = check(f, kIdCommandEcho);
  if (s == DecodeStatus::kOk) out = {get_i16(f, 0), get_i16(f, 1)};
  return s;
}
DecodeStatus decode(const Frame& f, CuStatus& out) noexcept {
  const DecodeStatus s = check(f, kIdCuStatus);
  if (s == DecodeStatus::kOk) out = {get_u16(f, 0), get_u16(f, 1), get_u16(f, 2)};
  return s;
}
DecodeStatus decode(const Frame& f, MotionCommand& out) noexcept {
  const DecodeStatus s = check(f, kIdCommand);
  if (s != DecodeStatus::kOk) return s;
  out = {get_i16(f, 0), get_i16(f, 1), get_u16(f, 2), get_u16(f, 3)};
  if (out.velocity > kMaxVelocityCounts || out.velocity < -kMaxVelocityCounts ||
      out.turn > kMaxTurnCounts || out.turn < -kMaxTurnCounts) {
    return DecodeStatus::kOutOfRange;
  }
  if (!config_param_valid(out.config_id, out.config_param)) return DecodeStatus::kBadConfig;
  return DecodeStatus::kOk;
}
DecodeStatus decode(const Frame& f, Shutdown& /*out*/) noexcept {
  return check(f, kIdShutdown, /*allow_empty=*/true);
}

// Every alternative is trivially copyable, so assigning one cannot throw.
static_assert(std::is_trivially_copyable_v<RmpMessage>);

// NOLINTNEXTLINE(bugprone-exception-escape): see the static_assert above.
DecodeStatus decode_any(const Frame& f, RmpMessage& out) noexcept {
  if ((f.can_id & (CAN_EFF_FLAG | CAN_RTR_FLAG | CAN_ERR_FLAG)) != 0) {
    return DecodeStatus::kNotStandard;
  }
  auto as = [&](auto msg) {
    const DecodeStatus s = decode(f, msg);
    if (s == DecodeStatus::kOk || s == DecodeStatus::kOutOfRange || s == DecodeStatus::kBadConfig) {
      out.emplace<decltype(msg)>(msg);
    }
    return s;
  };
  switch (f.can_id & CAN_SFF_MASK) {
    case kIdBuildInfo:
      return as(BuildInfo{});
    case kIdPitchRoll:
      return as(PitchRoll{});
    case kIdWheelRates:
      return as(WheelRates{});
    case kIdWheelDistances:
      return as(WheelDistances{});
    case kIdForeAftYaw:
      return as(ForeAftYaw{});
    case kIdMotorTorques:
      return as(MotorTorques{});
    case kIdModeBattery:
      return as(ModeBattery{});
    case kIdCommandEcho:
      return as(CommandEcho{});
    case kIdCuStatus:
      return as(CuStatus{});
    case kIdCommand:
      return as(MotionCommand{});
    case kIdShutdown:
      return as(Shutdown{});
    default:
      return DecodeStatus::kUnknownId;
  }
}

bool config_param_valid(std::uint16_t id, std::uint16_t param) noexcept {
  switch (static_cast<ConfigCommand>(id)) {
    case ConfigCommand::kNone:
      return true;
    case ConfigCommand::kVelocityScale:
    case ConfigCommand::kAccelerationScale:
    case ConfigCommand::kTurnScale:
      return param <= 16;
    case ConfigCommand::kGainSchedule:
      return param <= 2;
    case ConfigCommand::kCurrentLimit:
      return param <= 256;
    case ConfigCommand::kBalanceLockout:
      return param <= 1;
    case ConfigCommand::kOperationalMode:
      return param >= 1 && param <= 3;
    case ConfigCommand::kResetIntegrators:
      return param >= 1 && param <= kResetAll;
  }
  return false;
}

MotionCommand make_command(double velocity_counts, double turn_counts, ConfigCommand config,
                           std::uint16_t param) noexcept {
  auto clamp_round = [](double v, std::int16_t limit) -> std::int16_t {
    if (!std::isfinite(v)) return 0;  // NaN/inf never becomes motion
    const double r = std::nearbyint(v);
    if (r > limit) return limit;
    if (r < -limit) return static_cast<std::int16_t>(-limit);
    return static_cast<std::int16_t>(r);
  };
  return {clamp_round(velocity_counts, kMaxVelocityCounts),
          clamp_round(turn_counts, kMaxTurnCounts), static_cast<std::uint16_t>(config), param};
}

CuHealth cu_health(const CuStatus& s) noexcept {
  const std::uint16_t w1 = s.word1;
  const std::uint16_t w2 = s.word2;
  auto either = [w2](std::uint16_t a_bit) {
    return (w2 & (a_bit | static_cast<std::uint16_t>(a_bit << kW2SideB))) != 0;
  };
  CuHealth h;
  h.motors_enabled = (w1 & kW1MotorsEnabled) != 0;
  h.estop = either(kW2EStopOpenA);
  h.safety_shutdown =
      (w1 & (kW1SafetyShutdown1 | kW1SafetyShutdown2 | kW1SystemIntegrityFault)) != 0 ||
      either(kW2PitchLimitA) || either(kW2PositionErrorA) || either(kW2RollLimitA) ||
      either(kW2BatteryTempA);
  h.battery_empty = (w1 & kW1EmptyBatteryHazard) != 0 || either(kW2BatteryEmptyA);
  h.low_battery = (w1 & kW1LowBatteryHazard) != 0 || either(kW2LowBusVoltageA);
  h.motor_fault = (w1 & kW1MotorFeedbackFault) != 0;
  h.wheel_slip = (w1 & kW1WheelSlip) != 0;
  h.speed_limited = (w1 & (kW1SpeedLimit4Mph | kW1SpeedLimit0Mph)) != 0;
  return h;
}

}  // namespace incline::drivers::segway
