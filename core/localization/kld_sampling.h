#pragma once
// KLD-sampling (Fox, "Adapting the sample size in particle filters through KLD-sampling",
// IJRR 2003): the number of particles that keeps the Kullback-Leibler distance between the
// particle approximation and the true posterior below ε with probability 1−δ, given the
// number k of histogram bins the particles occupy:
//   n(k) = (k−1)/(2ε) · (1 − 2/(9(k−1)) + sqrt(2/(9(k−1))) · z_{1−δ})³
// and a fixed-capacity hash set of (x, y, yaw) bins to count k. Unlike ROS amcl, z is the
// standard-normal quantile of the configured probability (ROS passes 0.99 as z itself) and
// one occupied bin needs one particle (ROS returns max_particles for k ≤ 1).

#include <cstdint>
#include <vector>

#include "core/common/pose2d.h"

namespace incline::core {

/// Upper quantile z with Φ(z) = p of the standard normal, p in (0, 1). Not real-time safe
/// only in the sense of cost (bisection, ~100 erfc calls); call at init.
[[nodiscard]] double standard_normal_quantile(double p) noexcept;

/// n(k) of KLD-sampling for error `epsilon` and quantile `z`; 1 for k ≤ 1. Real-time safe.
[[nodiscard]] int kld_sample_bound(int k, double epsilon, double z) noexcept;

/// Histogram bin of a pose: cells of bin_xy_m × bin_xy_m × bin_yaw_rad, yaw wrapping.
struct PoseBinning {
  double bin_xy_m = 0.5;
  double bin_yaw_rad = 0.174532925199;  ///< 10°
  /// Number of yaw bins over a full turn.
  [[nodiscard]] int yaw_bins() const noexcept;
  /// Packed bin key of a pose. Real-time safe.
  [[nodiscard]] std::uint64_t key(const Pose2D& p) const noexcept;
  /// Packed key from bin indices (yaw index taken modulo yaw_bins()). Real-time safe.
  [[nodiscard]] std::uint64_t key(int ix, int iy, int iyaw) const noexcept;
  /// Bin indices of a pose. Real-time safe.
  void indices(const Pose2D& p, int& ix, int& iy, int& iyaw) const noexcept;
};

/// A set of bin keys with ids 0..size()-1 in order of first insertion; open addressing with a
/// capacity fixed at init. Real-time safe after reserve().
class BinSet {
 public:
  /// Room for `max_entries` distinct keys. Not real-time safe (allocates).
  void reserve(int max_entries);
  /// Empties the set in O(size()). Real-time safe.
  void clear() noexcept;
  /// Id of `key`, inserting it if new; -1 when the set is full. Real-time safe.
  int insert(std::uint64_t key) noexcept;
  /// Id of `key` or -1. Real-time safe.
  [[nodiscard]] int find(std::uint64_t key) const noexcept;
  [[nodiscard]] int size() const noexcept { return size_; }
  [[nodiscard]] int max_entries() const noexcept { return max_entries_; }

 private:
  std::vector<std::uint64_t> keys_;
  std::vector<std::int32_t> ids_;    // per slot, -1 empty
  std::vector<std::uint32_t> used_;  // slots in use, for clear()
  std::uint64_t mask_ = 0;
  int size_ = 0;
  int max_entries_ = 0;
};

}  // namespace incline::core
