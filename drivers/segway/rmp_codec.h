#pragma once
// Codec for the Segway RMP (RMP50/100 family) CAN protocol, both directions, so the driver
// (decodes status, encodes commands) and the simulated RMP100 in drivers/sim (decodes
// commands, encodes status) share one implementation.
//
// Wire layout: every frame has a standard 11-bit id and 8 data bytes read as four big-endian
// 16-bit slots (slot k = bytes 2k, 2k+1, high byte first). A 32-bit value spans two slots,
// LOW word first (slot k = bits 0..15, slot k+1 = bits 16..31).
//
//   id     dir          slot 0             slot 1          slot 2            slot 3
//   0x400  base → host  firmware build id  reserved        reserved          reserved
//   0x401  base → host  pitch              pitch rate      roll              roll rate
//   0x402  base → host  left wheel vel     right wheel vel yaw rate          servo frames
//   0x403  base → host  left wheel distance (int32)        right wheel distance (int32)
//   0x404  base → host  fore-aft distance (int32)          integrated yaw (int32)
//   0x405  base → host  left motor torque  right torque    reserved          reserved
//   0x406  base → host  operational mode   gain schedule   UI battery        base battery
//   0x407  base → host  velocity command   turn command    reserved          reserved
//   0x680  CU  → UI     controller mode    status word 1   status word 2     reserved
//   0x412  host → base  shutdown (all zero)
//   0x413  host → base  velocity command   turn command    config command id config parameter
//
// The base sends 0x400..0x407 (and 0x680) every 10 ms. It zeroes its own motion command about
// 0.4 s after the last 0x413, so the host must send 0x413 continuously (the driver does, every
// control cycle).
//
// Every structure holds raw wire counts; RmpScale converts to SI. All functions here are pure
// and real-time safe (no allocation, no exceptions, no I/O).

#include <cstdint>
#include <string_view>
#include <variant>

#include "drivers/can/can_bus.h"

namespace incline::drivers::segway {

using can::Frame;

// ------------------------------------------------------------------------------------ ids

inline constexpr std::uint32_t kIdBuildInfo = 0x400;
inline constexpr std::uint32_t kIdPitchRoll = 0x401;
inline constexpr std::uint32_t kIdWheelRates = 0x402;
inline constexpr std::uint32_t kIdWheelDistances = 0x403;
inline constexpr std::uint32_t kIdForeAftYaw = 0x404;
inline constexpr std::uint32_t kIdMotorTorques = 0x405;
inline constexpr std::uint32_t kIdModeBattery = 0x406;
inline constexpr std::uint32_t kIdCommandEcho = 0x407;
inline constexpr std::uint32_t kIdCuStatus = 0x680;
inline constexpr std::uint32_t kIdShutdown = 0x412;
inline constexpr std::uint32_t kIdCommand = 0x413;

/// Limits of the 0x413 motion fields (counts).
inline constexpr std::int16_t kMaxVelocityCounts = 1176;
inline constexpr std::int16_t kMaxTurnCounts = 1024;

// ------------------------------------------------------------------------------- messages

/// 0x400: firmware build id.
struct BuildInfo {
  std::uint16_t build_id = 0;
  friend bool operator==(const BuildInfo&, const BuildInfo&) = default;
};

/// 0x401: body pitch/roll and their rates, 7.8 counts per degree (per deg/s).
struct PitchRoll {
  std::int16_t pitch = 0;
  std::int16_t pitch_rate = 0;
  std::int16_t roll = 0;
  std::int16_t roll_rate = 0;
  friend bool operator==(const PitchRoll&, const PitchRoll&) = default;
};

/// 0x402: wheel velocities (401 counts per m/s), yaw rate (7.8 counts per deg/s, positive
/// clockwise seen from above, as the Player and Orca RMP drivers read it), and the base's
/// 100 Hz servo frame counter.
struct WheelRates {
  std::int16_t left_velocity = 0;
  std::int16_t right_velocity = 0;
  std::int16_t yaw_rate = 0;
  std::uint16_t servo_frames = 0;
  friend bool operator==(const WheelRates&, const WheelRates&) = default;
};

/// 0x403: integrated wheel distances, 40181 counts per metre, int32 that wrap around.
struct WheelDistances {
  std::int32_t left = 0;
  std::int32_t right = 0;
  friend bool operator==(const WheelDistances&, const WheelDistances&) = default;
};

/// 0x404: integrated fore-aft distance (counts per metre as 0x403) and integrated yaw
/// (117031 counts per revolution).
struct ForeAftYaw {
  std::int32_t fore_aft = 0;
  std::int32_t yaw = 0;
  friend bool operator==(const ForeAftYaw&, const ForeAftYaw&) = default;
};

/// 0x405: motor torques, 1463 counts per N·m (RMP50/100).
struct MotorTorques {
  std::int16_t left = 0;
  std::int16_t right = 0;
  friend bool operator==(const MotorTorques&, const MotorTorques&) = default;
};

/// Operational modes (0x406 slot 0; also the parameter of ConfigCommand::kOperationalMode).
enum class OperationalMode : std::uint16_t {
  kDisabled = 0,
  kTractor = 1,
  kBalance = 2,
  kPowerDown = 3,
};

/// Balance-controller gain schedules.
enum class GainSchedule : std::uint16_t { kLight = 0, kTall = 1, kHeavy = 2 };

/// 0x406: operational mode, gain schedule, UI battery (V = 1.4 + 0.0125·counts) and base
/// battery (4 counts per volt).
struct ModeBattery {
  std::uint16_t operational_mode = 0;
  std::uint16_t gain_schedule = 0;
  std::uint16_t ui_battery = 0;
  std::uint16_t base_battery = 0;
  friend bool operator==(const ModeBattery&, const ModeBattery&) = default;
};

/// 0x407: the motion command the base is executing (echo of 0x413 after its own limits).
struct CommandEcho {
  std::int16_t velocity = 0;
  std::int16_t turn = 0;
  friend bool operator==(const CommandEcho&, const CommandEcho&) = default;
};

/// 0x680: CU status. Decode the words with the masks below (cu_health()).
struct CuStatus {
  std::uint16_t controller_mode = 0;
  std::uint16_t word1 = 0;
  std::uint16_t word2 = 0;
  friend bool operator==(const CuStatus&, const CuStatus&) = default;
};

/// Configuration command ids carried in 0x413 slot 2 (slot 3 is the parameter).
enum class ConfigCommand : std::uint16_t {
  kNone = 0,
  kVelocityScale = 10,      ///< parameter 0..16: max velocity = parameter/16 of full scale
  kAccelerationScale = 11,  ///< parameter 0..16
  kTurnScale = 12,          ///< parameter 0..16
  kGainSchedule = 13,       ///< parameter GainSchedule 0..2
  kCurrentLimit = 14,       ///< parameter 0..256: current limit = parameter/256
  kBalanceLockout = 15,     ///< parameter 0 = balance allowed, 1 = locked out
  kOperationalMode = 16,    ///< parameter OperationalMode 1..3 (tractor, balance, power down)
  kResetIntegrators = 50,   ///< parameter bit mask ResetBits
};

/// Parameter bits of ConfigCommand::kResetIntegrators.
inline constexpr std::uint16_t kResetRightWheel = 0x01;
inline constexpr std::uint16_t kResetLeftWheel = 0x02;
inline constexpr std::uint16_t kResetYaw = 0x04;
inline constexpr std::uint16_t kResetForeAft = 0x08;
inline constexpr std::uint16_t kResetAll = 0x0F;

/// 0x413: motion command (velocity ±1176, turn ±1024 counts) plus one configuration command.
struct MotionCommand {
  std::int16_t velocity = 0;
  std::int16_t turn = 0;
  std::uint16_t config_id = 0;
  std::uint16_t config_param = 0;
  friend bool operator==(const MotionCommand&, const MotionCommand&) = default;
};

/// 0x412: power the base down.
struct Shutdown {
  friend bool operator==(const Shutdown&, const Shutdown&) = default;
};

/// Any RMP message.
using RmpMessage =
    std::variant<BuildInfo, PitchRoll, WheelRates, WheelDistances, ForeAftYaw, MotorTorques,
                 ModeBattery, CommandEcho, CuStatus, MotionCommand, Shutdown>;

// ---------------------------------------------------------------------------- encode/decode

/// Outcome of a decode. Everything but kOk means the frame must not be used.
enum class DecodeStatus : std::uint8_t {
  kOk,
  kUnknownId,    ///< not an RMP id (or the wrong one for the type asked for)
  kBadLength,    ///< dlc is not 8 (0x412 also accepts 0)
  kNotStandard,  ///< extended-id, remote or error frame
  kOutOfRange,   ///< 0x413 velocity/turn beyond ±1176/±1024 (fields are still filled in)
  kBadConfig,    ///< 0x413 unknown configuration id or parameter out of its range
};

[[nodiscard]] std::string_view to_string(DecodeStatus s) noexcept;

// Encoders: exact wire frames, id + 8 bytes (0x412: 8 zero bytes).
[[nodiscard]] Frame encode(const BuildInfo& m) noexcept;
[[nodiscard]] Frame encode(const PitchRoll& m) noexcept;
[[nodiscard]] Frame encode(const WheelRates& m) noexcept;
[[nodiscard]] Frame encode(const WheelDistances& m) noexcept;
[[nodiscard]] Frame encode(const ForeAftYaw& m) noexcept;
[[nodiscard]] Frame encode(const MotorTorques& m) noexcept;
[[nodiscard]] Frame encode(const ModeBattery& m) noexcept;
[[nodiscard]] Frame encode(const CommandEcho& m) noexcept;
[[nodiscard]] Frame encode(const CuStatus& m) noexcept;
/// Encodes the command as given; it does NOT clamp (use make_command() to build one within
/// the limits). The driver only ever sends make_command() results.
[[nodiscard]] Frame encode(const MotionCommand& m) noexcept;
[[nodiscard]] Frame encode(const Shutdown& m) noexcept;
[[nodiscard]] Frame encode(const RmpMessage& m) noexcept;

// Typed decoders: kUnknownId when the frame carries another message.
DecodeStatus decode(const Frame& f, BuildInfo& out) noexcept;
DecodeStatus decode(const Frame& f, PitchRoll& out) noexcept;
DecodeStatus decode(const Frame& f, WheelRates& out) noexcept;
DecodeStatus decode(const Frame& f, WheelDistances& out) noexcept;
DecodeStatus decode(const Frame& f, ForeAftYaw& out) noexcept;
DecodeStatus decode(const Frame& f, MotorTorques& out) noexcept;
DecodeStatus decode(const Frame& f, ModeBattery& out) noexcept;
DecodeStatus decode(const Frame& f, CommandEcho& out) noexcept;
DecodeStatus decode(const Frame& f, CuStatus& out) noexcept;
/// Validates the limits and the configuration command (kOutOfRange / kBadConfig) after
/// filling `out`, so a simulator can still see what was asked.
DecodeStatus decode(const Frame& f, MotionCommand& out) noexcept;
DecodeStatus decode(const Frame& f, Shutdown& out) noexcept;
/// Decodes whichever RMP message the frame carries.
// NOLINTNEXTLINE(bugprone-exception-escape): all alternatives are trivially copyable.
DecodeStatus decode_any(const Frame& f, RmpMessage& out) noexcept;

/// True when `param` is valid for configuration command `id`. kNone accepts any parameter (the
/// base ignores it; the driver sends 0); an unknown id is never valid.
[[nodiscard]] bool config_param_valid(std::uint16_t id, std::uint16_t param) noexcept;

/// A motion command clamped to ±1176 / ±1024 counts (inputs rounded to nearest, NaN → 0).
[[nodiscard]] MotionCommand make_command(double velocity_counts, double turn_counts,
                                         ConfigCommand config = ConfigCommand::kNone,
                                         std::uint16_t param = 0) noexcept;

// ------------------------------------------------------------------------------ status words

// CU status word 1 (0x680 slot 1).
inline constexpr std::uint16_t kW1SafetyShutdown1 = 0x0001;
inline constexpr std::uint16_t kW1SafetyShutdown2 = 0x0004;
inline constexpr std::uint16_t kW1DisableResponse = 0x0008;
inline constexpr std::uint16_t kW1SpeedLimit4Mph = 0x0010;
inline constexpr std::uint16_t kW1SpeedLimit0Mph = 0x0020;
inline constexpr std::uint16_t kW1SystemIntegrityFault = 0x0040;
inline constexpr std::uint16_t kW1MotorsEnabled = 0x0080;
inline constexpr std::uint16_t kW1BalanceMode = 0x0100;
inline constexpr std::uint16_t kW1YawTransient = 0x0200;
inline constexpr std::uint16_t kW1EmptyBatteryHazard = 0x0400;
inline constexpr std::uint16_t kW1WheelSlip = 0x1000;
inline constexpr std::uint16_t kW1MotorFeedbackFault = 0x2000;
inline constexpr std::uint16_t kW1LowBatteryHazard = 0x4000;
// CU status word 2 (0x680 slot 2): per side A (low byte) and B (high byte).
inline constexpr std::uint16_t kW2PitchLimitA = 0x0001;
inline constexpr std::uint16_t kW2EStopOpenA = 0x0002;
inline constexpr std::uint16_t kW2PositionErrorA = 0x0004;
inline constexpr std::uint16_t kW2MaxVelocityA = 0x0008;
inline constexpr std::uint16_t kW2BatteryEmptyA = 0x0010;
inline constexpr std::uint16_t kW2BatteryTempA = 0x0020;
inline constexpr std::uint16_t kW2RollLimitA = 0x0040;
inline constexpr std::uint16_t kW2LowBusVoltageA = 0x0080;
inline constexpr std::uint16_t kW2SideB = 8;  ///< shift: side B bits are side A bits << 8

/// What the status words say, as flags the driver acts on.
struct CuHealth {
  bool motors_enabled = false;
  bool estop = false;            ///< e-stop switch open (either side)
  bool safety_shutdown = false;  ///< safety shutdown type 1/2, system integrity, limit trips
  bool battery_empty = false;    ///< empty battery hazard / battery empty (either side)
  bool low_battery = false;      ///< low battery hazard / low bus voltage (warning)
  bool motor_fault = false;      ///< motor feedback fault
  bool wheel_slip = false;       ///< wheel slip flag (warning; odometry less trustworthy)
  bool speed_limited = false;    ///< speed limit to 4 or 0 mph
  friend bool operator==(const CuHealth&, const CuHealth&) = default;
};

[[nodiscard]] CuHealth cu_health(const CuStatus& s) noexcept;

// ------------------------------------------------------------------------------ SI scales

/// Unit conversions. Defaults are the RMP50/100 values of the Segway data reference (as used
/// by the Player and Orca drivers). One object is shared by the driver and the simulator so
/// both sides agree.
struct RmpScale {
  double counts_per_mps = 401.0;      ///< 0x402 wheel velocities, 0x413/0x407 velocity
  double counts_per_m = 40181.0;      ///< 0x403 / 0x404 distances
  double counts_per_rev = 117031.0;   ///< 0x404 integrated yaw
  double counts_per_deg = 7.8;        ///< 0x401 pitch/roll, and per deg/s for rates
  double counts_per_nm = 1463.0;      ///< 0x405
  double base_counts_per_volt = 4.0;  ///< 0x406 base battery
  double ui_volts_offset = 1.4;       ///< 0x406 UI battery: V = offset + counts·per_count
  double ui_volts_per_count = 0.0125;
  /// Turn command scale: 0x413 turn counts per rad/s of yaw rate. Public sources disagree
  /// (7.8 counts per deg/s = 446.9 in Player; 1024/π = 325.9 for standard firmware and 562/π
  /// for ACFR firmware in Orca). The default is 1024/π, which for every standard-firmware
  /// reading turns no faster than commanded. Calibrate per robot against the 0x402 yaw rate
  /// (TurnScaleCalibrator, docs/drivers.md).
  double turn_counts_per_radps = 1024.0 / 3.14159265358979323846;
  /// +1: a positive turn command turns counter-clockwise (left). Calibration reveals a sign
  /// error as a negative fitted scale.
  double turn_sign = 1.0;
  /// 0x402 yaw rate sign: -1 because the base reports clockwise-positive.
  double yaw_rate_sign = -1.0;

  [[nodiscard]] double velocity_mps(std::int16_t counts) const noexcept {
    return counts / counts_per_mps;
  }
  [[nodiscard]] double distance_m(std::int64_t counts) const noexcept {
    return static_cast<double>(counts) / counts_per_m;
  }
  [[nodiscard]] double yaw_rate_radps(std::int16_t counts) const noexcept {
    return yaw_rate_sign * counts / counts_per_deg * (3.14159265358979323846 / 180.0);
  }
  [[nodiscard]] double angle_rad(std::int16_t counts) const noexcept {
    return counts / counts_per_deg * (3.14159265358979323846 / 180.0);
  }
  [[nodiscard]] double integrated_yaw_rad(std::int64_t counts) const noexcept {
    return static_cast<double>(counts) / counts_per_rev * 2.0 * 3.14159265358979323846;
  }
  [[nodiscard]] double torque_nm(std::int16_t counts) const noexcept {
    return counts / counts_per_nm;
  }
  [[nodiscard]] double base_battery_v(std::uint16_t counts) const noexcept {
    return counts / base_counts_per_volt;
  }
  [[nodiscard]] double ui_battery_v(std::uint16_t counts) const noexcept {
    return ui_volts_offset + counts * ui_volts_per_count;
  }
  /// SI → 0x413 counts (unclamped; make_command() clamps).
  [[nodiscard]] double velocity_counts(double v_mps) const noexcept {
    return v_mps * counts_per_mps;
  }
  [[nodiscard]] double turn_counts(double w_radps) const noexcept {
    return turn_sign * w_radps * turn_counts_per_radps;
  }
};

/// Wrap-safe difference of two int32 integrator readings (later − earlier), valid while the
/// true change is below 2^31 counts (53 km of wheel travel at 40181 counts/m).
[[nodiscard]] constexpr std::int32_t wrapping_delta(std::int32_t later,
                                                    std::int32_t earlier) noexcept {
  return static_cast<std::int32_t>(static_cast<std::uint32_t>(later) -
                                   static_cast<std::uint32_t>(earlier));
}

}  // namespace incline::drivers::segway
