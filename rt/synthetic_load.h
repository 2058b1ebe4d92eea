#pragma once
// A synthetic control cycle for latency profiling (`incline profile`) and for the allocation
// tests: six stages named and shaped like the real ones (drivers poll, AMCL, local costmap,
// elastic band, safety, CAN out), doing real arithmetic and memory traffic over buffers sized
// at construction. Every stage is real-time safe: no allocation, no lock, no system call.

#include <cstddef>
#include <cstdint>
#include <vector>

#include "rt/executive.h"
#include "rt/spsc_queue.h"

namespace incline::rt {

struct SyntheticLoadOptions {
  /// Multiplies the work of every stage (1.0: about 150-200 us per cycle on one core of the
  /// development VM, most of it in "amcl").
  double work_scale = 1.0;
  std::uint32_t particles = 300;     // AMCL-like particle count
  std::uint32_t amcl_beams = 30;     // beams AMCL weighs per particle
  std::uint32_t beams = 1081;        // UTM-30LX: 1081 ranges per scan
  std::uint32_t costmap_cells = 80;  // local costmap side, cells
  std::uint32_t band_bubbles = 30;   // elastic band length
  std::uint32_t amcl_every_n_cycles = 1;
  std::uint64_t seed = 1;
};

/// The CAN frame the synthetic CAN-out stage queues.
struct SyntheticCanFrame {
  std::uint32_t id = 0;
  std::uint8_t data[8] = {};
};

class SyntheticLoad {
 public:
  /// Sizes every buffer. Not real-time safe.
  explicit SyntheticLoad(const SyntheticLoadOptions& options);

  /// Registers the six stages, in control-cycle order. Not real-time safe.
  /// Returns the first non-ok status, if any.
  AddStageStatus register_stages(Executive& executive);

  // The stages (real-time safe).
  void drivers(const CycleInfo& cycle) noexcept;
  void amcl(const CycleInfo& cycle) noexcept;
  void costmap(const CycleInfo& cycle) noexcept;
  void band(const CycleInfo& cycle) noexcept;
  void safety(const CycleInfo& cycle) noexcept;
  void can_out(const CycleInfo& cycle) noexcept;

  /// A value depending on every stage's output, so no work can be optimised away.
  [[nodiscard]] std::uint64_t checksum() const noexcept { return checksum_; }
  /// CAN frames "sent" (pushed to the outgoing queue and drained as a bus would).
  [[nodiscard]] std::uint64_t frames_sent() const noexcept { return frames_sent_; }

 private:
  struct Particle {
    float x = 0, y = 0, yaw = 0, weight = 0;
  };
  [[nodiscard]] std::uint32_t next_random() noexcept;
  [[nodiscard]] std::uint32_t scaled(std::uint32_t n) const noexcept;

  SpscQueue<SyntheticCanFrame> can_queue_;  // first: its 128-byte alignment pads least here
  SyntheticLoadOptions options_;
  std::uint64_t rng_;
  std::vector<std::uint8_t> scan_bytes_;  // a raw scan as the driver would read it
  std::vector<float> ranges_;
  std::vector<Particle> particles_;
  std::vector<float> distance_grid_;  // AMCL likelihood field
  std::vector<std::uint8_t> costmap_;
  std::vector<float> bubbles_;  // x, y, radius per bubble
  float pose_[3] = {0, 0, 0};
  float command_[2] = {0, 0};
  std::uint64_t checksum_ = 0;
  std::uint64_t frames_sent_ = 0;
};

}  // namespace incline::rt
