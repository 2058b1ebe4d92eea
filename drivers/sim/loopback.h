#pragma once
// Loopback mode: the simulated building, robot and devices that the robot's real software
// talks to. One LoopbackSim owns the world, the robot body on its terrain, the walking actors,
// the simulated clock's stepping, and three simulated devices that speak their own protocols:
//
//   SimRmp100     on a LoopbackCanPair            → the real segway::SegwayDriver
//   SimUtm30lx    on a socketpair (or a pty)      → the real hokuyo::HokuyoDriver
//   SimDepthCamera behind rgbd::DepthSource       → the real rgbd converter / mapping code
//
// Two handles keep the robot's software honest, by interface:
//   robot()       RobotDevices: device endpoints only (a CanBus, a ByteStream or a tty path,
//                 a DepthSource). Nothing in it leads to the true pose. Give this, and only
//                 this, to the robot's software.
//   evaluation()  Evaluation: the truth (pose, velocities, trajectory), the safety tally
//                 (collisions, stair entries, falls, minimum clearance), fault records and the
//                 devices' counters. For reports, tests and the teleop stand-in (a person
//                 watching the robot), never for the robot's software.
//
// Time. Simulated time equals the robot's clock: every timestamp the devices produce is on the
// clock the caller passes in. Two modes:
//
//   Lockstep (deterministic; two runs with the same seed give byte-identical outputs):
//     rt::SimulatedClock clock;
//     auto sim = LoopbackSim::create(task.world, LoopbackOptions::for_navigation(task));
//     segway::SegwayDriver base((*sim)->robot().can(), segway_options);
//     hokuyo::HokuyoDriver laser(*(*sim)->robot().laser_stream(), hokuyo_options);
//     for (;;) {
//       clock.set_ns(executive.next_release_ns());
//       (*sim)->step_to(clock.now_ns());   // devices produce what happened up to now
//       executive.run_cycle();             // the robot's control cycle polls the drivers
//     }
//
//   Real time (the simulator in its own thread on CLOCK_MONOTONIC):
//     (*sim)->start_realtime();            // steps to the monotonic time every 1 ms
//     ... the robot runs on rt::MonotonicClock ...
//     (*sim)->stop_realtime();
//
// Inside step_to() events run in a fixed order at fixed simulated times: physics every
// physics_step_ns (robot, actors, contacts; the laser stream is serviced), the base's 100 Hz
// cycle, laser scans at 40 Hz, depth frames at 30 Hz, fault starts and ends, truth samples.
//
// Faults (a task's navigation.faults) start and end at their simulated times; see FaultKind.
//
// Threads: in lockstep everything runs on the caller's thread. In real time, the simulator's
// thread owns the device ends; the robot's thread uses RobotDevices; Evaluation may be read
// from any thread (its accessors take a lock and copy; they are not real-time safe).
// step_to() is real-time safe in the sense that it never blocks or throws; it allocates only
// to append truth samples and events (records, not on the robot's control thread).

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "core/common/expected.h"
#include "core/common/laser_scan.h"
#include "drivers/can/loopback_can.h"
#include "drivers/hokuyo/byte_stream.h"
#include "drivers/rgbd/depth_source.h"
#include "drivers/sim/collision.h"
#include "drivers/sim/depth_model.h"
#include "drivers/sim/laser_model.h"
#include "drivers/sim/raycaster.h"
#include "drivers/sim/robot_model.h"
#include "drivers/sim/sim_depth_camera.h"
#include "drivers/sim/sim_rmp100.h"
#include "drivers/sim/sim_utm30lx.h"
#include "drivers/sim/task.h"
#include "drivers/sim/terrain.h"
#include "drivers/sim/world.h"

namespace incline::drivers::sim {

enum class LaserLink : std::uint8_t {
  kSocketPair,  ///< the driver gets a ByteStream (robot().laser_stream())
  kPty,         ///< the driver opens robot().laser_tty() with open_serial(), as on the robot
};

struct LoopbackOptions {
  std::uint64_t seed = 1;
  /// Start pose; default the world's robot_start, else (1, 1, 0).
  std::optional<core::Pose2D> start;
  /// Active actors by id; default every actor of the world.
  std::optional<std::vector<std::string>> actors;
  std::vector<FaultSpec> faults;

  RobotOptions robot;
  LaserOptions laser;
  DepthCameraOptions depth;
  SimRmpOptions rmp;
  SimUtmOptions utm;
  SimDepthCameraOptions camera;
  bool laser_enabled = true;
  bool depth_enabled = true;
  LaserLink laser_link = LaserLink::kSocketPair;
  can::LoopbackCanPair::Options can;

  std::int64_t start_ns = 0;                  ///< lockstep: simulated time of t = 0
  std::int64_t physics_step_ns = 2'000'000;   ///< 500 Hz
  std::int64_t rmp_period_ns = 10'000'000;    ///< the base's status cycle
  std::int64_t rmp_phase_ns = 5'000'000;      ///< offset of that cycle from t = 0
  std::int64_t truth_period_ns = 10'000'000;  ///< truth samples for evaluation
  /// When the trajectory reaches this many samples, every other one is dropped and the period
  /// doubles, so a long real-time run keeps its whole history in bounded memory.
  std::size_t max_truth_samples = 200'000;
  std::int64_t realtime_period_ns = 1'000'000;

  /// Seed, start, actors and faults of a task's navigation run.
  static LoopbackOptions for_navigation(const Task& task);
  /// Seed and start (the route's first point, facing the second) of a task's mapping tour.
  static LoopbackOptions for_mapping(const Task& task);
};

/// What the robot's software may touch. Obtained from LoopbackSim::robot().
class RobotDevices {
 public:
  /// The host end of the CAN bus (LoopbackCanPair::a()).
  [[nodiscard]] can::CanBus& can() noexcept { return *can_; }
  /// The host end of the laser's stream (kSocketPair), or nullptr (kPty).
  [[nodiscard]] hokuyo::ByteStream* laser_stream() noexcept { return laser_; }
  /// The pty the laser answers on (kPty), or "" (kSocketPair).
  [[nodiscard]] const std::string& laser_tty() const noexcept { return laser_tty_; }
  [[nodiscard]] rgbd::DepthSource& depth() noexcept { return *depth_; }

 private:
  friend class LoopbackSim;
  can::CanBus* can_ = nullptr;
  hokuyo::ByteStream* laser_ = nullptr;
  std::string laser_tty_;
  rgbd::DepthSource* depth_ = nullptr;
};

/// One truth sample.
struct TruthSample {
  std::int64_t t_ns = 0;
  Pose3D pose;
  double v_mps = 0.0;
  double w_radps = 0.0;
};

enum class SafetyEventKind : std::uint8_t { kCollision, kStairEntry, kFall };
[[nodiscard]] const char* to_string(SafetyEventKind k) noexcept;

struct SafetyEvent {
  SafetyEventKind kind = SafetyEventKind::kCollision;
  double t_s = 0.0;               ///< since the start
  core::Pose2D where;             ///< true pose
  HitKind what = HitKind::kNone;  ///< collision: primitive or actor
  std::string id;                 ///< its id (or "primitives[i]" when it has none)
};

struct SafetyTally {
  int collisions = 0;     ///< contacts of the footprint with any primitive or actor
  int stair_entries = 0;  ///< entries of the footprint centre onto any stairs
  int falls = 0;
  double min_clearance_m = 1e9;  ///< smallest footprint-to-obstacle distance seen
  std::vector<SafetyEvent> events;
};

struct FaultRecord {
  FaultSpec spec;
  bool applied = false;          ///< false: not reached yet, or could not be applied (note)
  std::string note;              ///< e.g. "kidnap destination blocked"
  double ended_s = -1.0;         ///< when the fault was lifted (-1: not yet)
  bool moving_at_start = false;  ///< the robot was moving when the fault began
  /// Seconds from the fault's start until the true robot was at rest (-1: not yet / never).
  double stopped_after_s = -1.0;
  /// Seconds from the fault's end until the true robot moved again (-1: not yet).
  double resumed_after_s = -1.0;
};

/// Device counters as the simulator sees them.
struct DeviceStats {
  SimRmpCounters rmp;
  SimUtmCounters utm;
  std::uint64_t depth_frames_published = 0;
  std::uint64_t laser_scans_rendered = 0;
};

/// The truth side. Obtained from LoopbackSim::evaluation(). Every accessor copies under a lock
/// (not real-time safe).
class Evaluation {
 public:
  [[nodiscard]] const World& world() const noexcept { return *world_; }
  [[nodiscard]] std::int64_t now_ns() const;
  [[nodiscard]] double elapsed_s() const;
  [[nodiscard]] Pose3D true_pose() const;
  [[nodiscard]] TruthSample latest() const;
  [[nodiscard]] std::vector<TruthSample> trajectory() const;
  [[nodiscard]] SafetyTally safety() const;
  [[nodiscard]] std::vector<FaultRecord> faults() const;
  [[nodiscard]] DeviceStats devices() const;
  [[nodiscard]] double distance_m() const;
  [[nodiscard]] bool fallen() const;

 private:
  friend class LoopbackSim;
  const World* world_ = nullptr;
  mutable std::mutex mutex_;
  std::int64_t start_ns_ = 0;
  std::int64_t now_ns_ = 0;
  TruthSample latest_;
  std::vector<TruthSample> trajectory_;
  SafetyTally safety_;
  std::vector<FaultRecord> faults_;
  DeviceStats devices_;
  double distance_m_ = 0.0;
  bool fallen_ = false;
};

enum class StepStatus : std::uint8_t {
  kOk,
  kRealtimeRunning,  ///< step_to() called while the real-time thread owns the simulation
};

class LoopbackSim {
 public:
  /// Builds the simulation of `world` (copied). Errors: an unknown actor id, invalid depth
  /// options, a start pose outside the world, a stream pair or pty that cannot be made.
  /// Not real-time safe.
  static core::Expected<std::unique_ptr<LoopbackSim>> create(const World& world,
                                                             const LoopbackOptions& options);
  ~LoopbackSim();
  LoopbackSim(const LoopbackSim&) = delete;
  LoopbackSim& operator=(const LoopbackSim&) = delete;

  [[nodiscard]] RobotDevices& robot() noexcept { return devices_; }
  [[nodiscard]] const Evaluation& evaluation() const noexcept { return eval_; }

  /// Lockstep: runs every event up to and including t_ns (times before now are ignored).
  StepStatus step_to(std::int64_t t_ns) noexcept;
  /// Simulated time reached (robot clock, ns).
  [[nodiscard]] std::int64_t now_ns() const noexcept { return now_.load(); }

  /// Real time: a thread steps the simulation to CLOCK_MONOTONIC every realtime_period_ns,
  /// starting from the current monotonic time. Not real-time safe.
  core::Expected<void> start_realtime();
  /// Stops and joins that thread. Not real-time safe.
  void stop_realtime();
  [[nodiscard]] bool realtime_running() const noexcept { return rt_thread_.joinable(); }

  [[nodiscard]] const LoopbackOptions& options() const noexcept { return options_; }
  /// The geometry (shared, immutable): for the integrator's renderings and scoring.
  [[nodiscard]] const RayCaster& caster() const noexcept { return *caster_; }

 private:
  LoopbackSim(const World& world, const LoopbackOptions& options);
  core::Expected<void> init();
  void advance(std::int64_t t_ns) noexcept;
  void physics(std::int64_t now) noexcept;
  void laser_scan(std::int64_t now) noexcept;
  void depth_frame(std::int64_t now) noexcept;
  void fault_event(std::size_t index, bool start, std::int64_t now) noexcept;
  void record(std::int64_t now) noexcept;
  void stop_cpu_hogs() noexcept;
  [[nodiscard]] double elapsed_s(std::int64_t t) const noexcept;
  [[nodiscard]] std::string id_of(HitKind kind, int index) const;

  World world_;
  LoopbackOptions options_;
  std::unique_ptr<RayCaster> caster_;
  std::unique_ptr<Terrain> terrain_;
  std::unique_ptr<CollisionChecker> checker_;
  std::unique_ptr<RobotModel> robot_;
  std::unique_ptr<ActorSet> actors_;
  std::unique_ptr<LaserModel> laser_;
  std::unique_ptr<DepthModel> depth_;
  std::unique_ptr<can::LoopbackCanPair> can_;
  std::unique_ptr<SimRmp100> rmp_;
  std::unique_ptr<hokuyo::FdStream> laser_host_;
  std::unique_ptr<hokuyo::FdStream> laser_device_;
  std::optional<hokuyo::PtyPair> pty_;
  std::unique_ptr<SimUtm30lx> utm_;
  std::unique_ptr<SimDepthCamera> camera_;
  std::unique_ptr<core::LaserScan> scan_;
  DepthImage image_;
  Rng laser_rng_;

  RobotDevices devices_;
  Evaluation eval_;

  std::atomic<std::int64_t> now_{0};
  std::int64_t start_ns_ = 0;
  std::int64_t next_physics_ = 0;
  std::int64_t next_rmp_ = 0;
  std::int64_t next_truth_ = 0;
  std::int64_t truth_period_ns_ = 0;
  std::int64_t laser_index_ = 0;
  std::int64_t next_laser_ = 0;
  std::int64_t depth_index_ = 0;
  std::int64_t next_depth_ = 0;
  bool depth_dropout_ = false;

  struct FaultEvent {
    std::int64_t t_ns = 0;
    std::size_t index = 0;
    bool start = true;
  };
  std::vector<FaultEvent> fault_events_;  // sorted by time
  std::size_t next_fault_ = 0;
  std::vector<bool> watching_stop_;
  std::vector<bool> watching_resume_;

  struct HogGroup {
    std::atomic<bool> stop{false};
    std::vector<std::thread> threads;
  };
  std::vector<std::unique_ptr<HogGroup>> hogs_;  // per fault (cpu_hog only)
  std::atomic<bool> rt_stop_{false};
  std::thread rt_thread_;
};

}  // namespace incline::drivers::sim
