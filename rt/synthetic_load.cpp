#include "rt/synthetic_load.h"

#include <algorithm>
#include <cmath>
#include <cstring>

namespace incline::rt {

namespace {
constexpr std::uint32_t kGrid = 200;  // likelihood-field side, cells
constexpr float kGridRes = 0.05f;
}  // namespace

SyntheticLoad::SyntheticLoad(const SyntheticLoadOptions& options)
    : can_queue_(64),
      options_(options),
      rng_(options.seed * 0x9E3779B97F4A7C15ULL + 1),
      scan_bytes_(static_cast<std::size_t>(options.beams) * 3),
      ranges_(options.beams),
      particles_(options.particles),
      distance_grid_(static_cast<std::size_t>(kGrid) * kGrid),
      costmap_(static_cast<std::size_t>(options.costmap_cells) * options.costmap_cells),
      bubbles_(static_cast<std::size_t>(options.band_bubbles) * 3) {
  for (std::size_t i = 0; i < distance_grid_.size(); ++i) {
    const std::size_t row = i / kGrid;
    const auto x = static_cast<float>(i % kGrid);
    const auto y = static_cast<float>(row);
    distance_grid_[i] = std::fabs(std::sin(x * 0.1f) * std::cos(y * 0.07f));
  }
  for (auto& p : particles_) {
    p.x = 5.0f + static_cast<float>(next_random() % 1000) * 1e-3f;
    p.y = 5.0f + static_cast<float>(next_random() % 1000) * 1e-3f;
    p.yaw = static_cast<float>(next_random() % 6283) * 1e-3f;
    p.weight = 1.0f / static_cast<float>(particles_.size());
  }
  for (std::size_t i = 0; i < options.band_bubbles; ++i) {
    bubbles_[3 * i] = static_cast<float>(i) * 0.2f;
    bubbles_[3 * i + 1] = 0.3f * std::sin(static_cast<float>(i));
    bubbles_[3 * i + 2] = 0.5f;
  }
}

std::uint32_t SyntheticLoad::next_random() noexcept {
  // xorshift64*: deterministic, cheap, good enough for synthetic noise.
  rng_ ^= rng_ >> 12;
  rng_ ^= rng_ << 25;
  rng_ ^= rng_ >> 27;
  return static_cast<std::uint32_t>((rng_ * 0x2545F4914F6CDD1DULL) >> 32);
}

std::uint32_t SyntheticLoad::scaled(std::uint32_t n) const noexcept {
  const double v = std::max(0.0, options_.work_scale) * n;
  return static_cast<std::uint32_t>(std::min(v, 1e9));
}

AddStageStatus SyntheticLoad::register_stages(Executive& executive) {
  struct Entry {
    const char* name;
    void (SyntheticLoad::*fn)(const CycleInfo&) noexcept;
    std::uint32_t every;
  };
  const Entry entries[] = {
      {"drivers", &SyntheticLoad::drivers, 1},
      {"amcl", &SyntheticLoad::amcl, std::max<std::uint32_t>(1, options_.amcl_every_n_cycles)},
      {"costmap", &SyntheticLoad::costmap, 1},
      {"band", &SyntheticLoad::band, 1},
      {"safety", &SyntheticLoad::safety, 1},
      {"can_out", &SyntheticLoad::can_out, 1},
  };
  for (const Entry& e : entries) {
    StageOptions so;
    so.name = e.name;
    so.every_n_cycles = e.every;
    const auto fn = e.fn;
    const auto s = executive.add_stage(so, [this, fn](const CycleInfo& c) { (this->*fn)(c); });
    if (s != AddStageStatus::kOk) return s;
  }
  return AddStageStatus::kOk;
}

void SyntheticLoad::drivers(const CycleInfo& cycle) noexcept {
  // "Read" a scan: fill the byte buffer as a device would, then decode it (SCIP-like 3-char
  // encoding, 6 bits per char) into ranges in metres.
  const auto n =
      std::min<std::size_t>(ranges_.size(), std::max<std::uint32_t>(1, scaled(options_.beams)));
  for (std::size_t i = 0; i < n * 3; ++i) {
    scan_bytes_[i] = static_cast<std::uint8_t>(0x30 + ((next_random() ^ cycle.cycle) & 0x3F));
  }
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint32_t v = (static_cast<std::uint32_t>(scan_bytes_[3 * i] - 0x30) << 12) |
                            (static_cast<std::uint32_t>(scan_bytes_[3 * i + 1] - 0x30) << 6) |
                            static_cast<std::uint32_t>(scan_bytes_[3 * i + 2] - 0x30);
    ranges_[i] = 0.02f + static_cast<float>(v % 30000) * 1e-3f;
  }
  checksum_ += static_cast<std::uint64_t>(ranges_[n / 2] * 1000.0f);
}

void SyntheticLoad::amcl(const CycleInfo& /*cycle*/) noexcept {
  // Motion update with noise, then a likelihood-field weight over a subset of beams.
  const std::size_t beams = std::max<std::uint32_t>(1, options_.amcl_beams);
  const std::size_t step = std::max<std::size_t>(1, ranges_.size() / beams);
  const auto np = std::min<std::size_t>(particles_.size(), scaled(options_.particles));
  float total = 0.0f;
  for (std::size_t k = 0; k < np; ++k) {
    Particle& p = particles_[k];
    const float noise = static_cast<float>(next_random() % 1000) * 1e-6f - 5e-4f;
    p.x += 0.01f * std::cos(p.yaw) + noise;
    p.y += 0.01f * std::sin(p.yaw) - noise;
    p.yaw += noise;
    if (p.x < 0.5f || p.x > 9.5f) p.x = 5.0f;
    if (p.y < 0.5f || p.y > 9.5f) p.y = 5.0f;
    float w = 0.0f;
    for (std::size_t b = 0; b < ranges_.size(); b += step) {
      const float a = p.yaw - 2.356f + static_cast<float>(b) * 0.00436f;
      const float r = std::min(ranges_[b], 4.0f);
      const auto gx = std::clamp(static_cast<int>((p.x + r * std::cos(a)) / kGridRes), 0,
                                 static_cast<int>(kGrid) - 1);
      const auto gy = std::clamp(static_cast<int>((p.y + r * std::sin(a)) / kGridRes), 0,
                                 static_cast<int>(kGrid) - 1);
      const float d =
          distance_grid_[static_cast<std::size_t>(gy) * kGrid + static_cast<std::size_t>(gx)];
      w += std::exp(-d * d * 8.0f);
    }
    p.weight = w;
    total += w;
  }
  float x = 0.0f, y = 0.0f;
  for (std::size_t k = 0; k < np; ++k) {
    const float w = total > 0.0f ? particles_[k].weight / total : 0.0f;
    x += w * particles_[k].x;
    y += w * particles_[k].y;
  }
  pose_[0] = x;
  pose_[1] = y;
  checksum_ += static_cast<std::uint64_t>(std::fabs(x + y) * 100.0f);
}

void SyntheticLoad::costmap(const CycleInfo& /*cycle*/) noexcept {
  // Clear, mark the end cell of every beam, then a cheap two-pass inflation.
  const std::size_t side = options_.costmap_cells;
  if (side == 0) return;
  std::memset(costmap_.data(), 0, costmap_.size());
  const float res = 0.05f;
  const float half = static_cast<float>(side) * res * 0.5f;
  const auto nb = std::min<std::size_t>(ranges_.size(), scaled(options_.beams));
  for (std::size_t b = 0; b < nb; ++b) {
    const float a = -2.356f + static_cast<float>(b) * 0.00436f;
    const float r = ranges_[b];
    const float x = r * std::cos(a) + half;
    const float y = r * std::sin(a) + half;
    if (x < 0.0f || y < 0.0f || x >= 2.0f * half || y >= 2.0f * half) continue;
    costmap_[static_cast<std::size_t>(y / res) * side + static_cast<std::size_t>(x / res)] = 254;
  }
  for (std::size_t r = 0; r < side; ++r) {
    std::uint8_t* row = &costmap_[r * side];
    for (std::size_t c = 1; c < side; ++c) row[c] = std::max<std::uint8_t>(row[c], row[c - 1] / 2);
    for (std::size_t c = side - 1; c-- > 0;)
      row[c] = std::max<std::uint8_t>(row[c], row[c + 1] / 2);
  }
  checksum_ += costmap_[(side / 2) * side + side / 2];
}

void SyntheticLoad::band(const CycleInfo& /*cycle*/) noexcept {
  // Elastic-band relaxation: contraction towards neighbours, repulsion by the bubble radius
  // taken from the costmap.
  const std::size_t n = options_.band_bubbles;
  if (n < 3) return;
  const std::uint32_t iterations = std::max<std::uint32_t>(1, scaled(10));
  for (std::uint32_t it = 0; it < iterations; ++it) {
    for (std::size_t i = 1; i + 1 < n; ++i) {
      float* b = &bubbles_[3 * i];
      const float* p = &bubbles_[3 * (i - 1)];
      const float* q = &bubbles_[3 * (i + 1)];
      const float fx = 0.5f * (p[0] + q[0]) - b[0];
      const float fy = 0.5f * (p[1] + q[1]) - b[1];
      const auto cell = static_cast<std::size_t>(std::fabs(b[1]) * 10.0f + static_cast<float>(i)) %
                        std::max<std::size_t>(1, costmap_.size());
      const float repulse = costmap_.empty() ? 0.0f : static_cast<float>(costmap_[cell]) / 2540.0f;
      b[0] += 0.2f * fx;
      b[1] += 0.2f * fy + (b[1] >= 0.0f ? repulse : -repulse) * 0.01f;
      b[2] = std::max(0.05f, 0.5f - repulse);
    }
  }
  command_[0] = std::clamp(bubbles_[3] - bubbles_[0], -1.0f, 1.0f);
  command_[1] = std::clamp(bubbles_[4] - bubbles_[1], -1.0f, 1.0f);
  checksum_ += static_cast<std::uint64_t>(std::fabs(command_[0] + command_[1]) * 1000.0f);
}

void SyntheticLoad::safety(const CycleInfo& /*cycle*/) noexcept {
  // Nearest return inside a rectangular footprint grown with the commanded speed.
  const float grow = 0.3f + std::fabs(command_[0]) * 0.5f;
  float nearest = 1e9f;
  for (std::size_t b = 0; b < ranges_.size(); ++b) {
    const float a = -2.356f + static_cast<float>(b) * 0.00436f;
    const float x = ranges_[b] * std::cos(a);
    const float y = ranges_[b] * std::sin(a);
    if (x > 0.0f && x < grow && std::fabs(y) < 0.35f) nearest = std::min(nearest, x);
  }
  if (nearest < 0.1f) command_[0] = command_[1] = 0.0f;
  checksum_ += static_cast<std::uint64_t>(std::min(nearest, 100.0f) * 10.0f);
}

void SyntheticLoad::can_out(const CycleInfo& cycle) noexcept {
  // Encode the command as the Segway's 0x413 frame (big-endian int16 fields), queue it, and
  // drain the queue as the bus writer would.
  SyntheticCanFrame f;
  f.id = 0x413;
  const auto v = static_cast<std::int16_t>(command_[0] * 1000.0f);
  const auto w = static_cast<std::int16_t>(command_[1] * 1000.0f);
  f.data[0] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(v) >> 8);
  f.data[1] = static_cast<std::uint8_t>(v);
  f.data[2] = static_cast<std::uint8_t>(static_cast<std::uint16_t>(w) >> 8);
  f.data[3] = static_cast<std::uint8_t>(w);
  f.data[7] = static_cast<std::uint8_t>(cycle.cycle);
  (void)can_queue_.try_push(f);
  SyntheticCanFrame out;
  while (can_queue_.try_pop(out)) {
    ++frames_sent_;
    checksum_ += out.data[0] ^ out.data[7];
  }
}

}  // namespace incline::rt
