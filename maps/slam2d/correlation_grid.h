#pragma once
// The lookup table of Olson's correlative scan matching: a grid over a local map where each
// cell holds how likely a laser return is there, exp(-d²/2σ²) of the distance d from the cell
// centre to the nearest map point (exact point positions, not rasterised ones), quantised to
// 0..255. Coarser copies of it ("levels", Cartographer's precomputation grids) hold at (x, y)
// the maximum of level 0 over the 2^h × 2^h cells starting there, which is what makes
// branch-and-bound search exact. Each cell also keeps the index of its nearest map point, so
// the refinement step finds correspondences without a k-d tree.
//
// Not real-time safe: build() resizes its buffers (they are reused, so a map of the same size
// or smaller allocates nothing). Lookups are real-time safe.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/common/pose2d.h"
#include "maps/slam2d/scan_points.h"

namespace incline::maps::slam2d {

/// A map point in the world frame; `normal` is the unit normal of its line (when it has one).
struct MapPoint {
  Eigen::Vector2d point;
  Eigen::Vector2d normal;
  bool has_normal = false;
};

/// Appends the points of `scan` seen from the sensor pose `pose` to `out`, in world frame.
void append_map_points(const core::Pose2D& pose, const ScanPoints& scan,
                       std::vector<MapPoint>& out);

struct CorrelationGridOptions {
  double resolution_m = 0.05;     ///< cell edge of level 0
  double kernel_sigma_m = 0.05;   ///< σ of the return likelihood around each map point
  double kernel_radius_m = 0.15;  ///< cells farther than this from every point read 0
  /// Largest grid edge in cells: a bigger local map is clipped (bounds the work and memory).
  int max_cells_per_side = 3000;
};

class CorrelationGrid {
 public:
  explicit CorrelationGrid(const CorrelationGridOptions& options = {});

  /// Rebuilds the table from world points. The grid covers their bounding box grown by the
  /// kernel radius (every cell beyond reads 0), plus a border of zeros on the low sides wide
  /// enough that the max-pooled levels are exact for windows starting outside the grid;
  /// clipped to max_cells_per_side around the box centre. `levels` ≥ 1 is the number of
  /// tables (level 0 plus levels-1 max-pooled ones). Not real-time safe.
  void build(const std::vector<MapPoint>& points, int levels);
  /// As above, but the grid covers only `region` (world box, e.g. where a scan can land
  /// within its search window) intersected with the points' box: cells elsewhere would never
  /// be looked up, and building them is most of the cost.
  void build(const std::vector<MapPoint>& points, const Eigen::Vector2d& region_min,
             const Eigen::Vector2d& region_max, int levels);

  [[nodiscard]] int width() const noexcept { return width_; }
  [[nodiscard]] int height() const noexcept { return height_; }
  [[nodiscard]] int levels() const noexcept { return static_cast<int>(levels_.size()); }
  [[nodiscard]] double resolution_m() const noexcept { return options_.resolution_m; }
  [[nodiscard]] const Eigen::Vector2d& origin() const noexcept { return origin_; }
  [[nodiscard]] const std::vector<MapPoint>& points() const noexcept { return points_; }
  [[nodiscard]] bool empty() const noexcept { return points_.empty(); }
  /// World box the grid covers.
  [[nodiscard]] Eigen::Vector2d region_min() const noexcept { return origin_; }
  [[nodiscard]] Eigen::Vector2d region_max() const noexcept {
    return origin_ + options_.resolution_m * Eigen::Vector2d(width_, height_);
  }

  /// Cell index (floor) of a world coordinate. Real-time safe.
  [[nodiscard]] int cell_x(double x_m) const noexcept;
  [[nodiscard]] int cell_y(double y_m) const noexcept;

  /// Row-major table of a level (width × height). Real-time safe.
  [[nodiscard]] const std::uint8_t* level_data(int level) const noexcept {
    return levels_[static_cast<std::size_t>(level)].data();
  }
  /// Value 0..255 at a cell of a level; 0 outside the grid. Real-time safe.
  [[nodiscard]] std::uint8_t value(int level, int cx, int cy) const noexcept {
    if (static_cast<unsigned>(cx) >= static_cast<unsigned>(width_) ||
        static_cast<unsigned>(cy) >= static_cast<unsigned>(height_)) {
      return 0;
    }
    return level_data(level)[static_cast<std::size_t>(cy) * static_cast<std::size_t>(width_) +
                             static_cast<std::size_t>(cx)];
  }
  /// Index into points() of the map point nearest to the cell centre (among those within the
  /// kernel radius), or -1. Real-time safe.
  [[nodiscard]] int nearest_point(int cx, int cy) const noexcept {
    if (static_cast<unsigned>(cx) >= static_cast<unsigned>(width_) ||
        static_cast<unsigned>(cy) >= static_cast<unsigned>(height_)) {
      return -1;
    }
    return nearest_[static_cast<std::size_t>(cy) * static_cast<std::size_t>(width_) +
                    static_cast<std::size_t>(cx)];
  }
  /// Bilinearly interpolated level-0 likelihood in [0, 1] at a world point. Real-time safe.
  [[nodiscard]] double likelihood(const Eigen::Vector2d& world) const noexcept;

 private:
  void build_box(const Eigen::Vector2d& lo, const Eigen::Vector2d& hi, int levels);

  CorrelationGridOptions options_;
  std::vector<MapPoint> points_;
  Eigen::Vector2d origin_ = Eigen::Vector2d::Zero();  // world position of cell (0,0)'s corner
  double inv_resolution_ = 20.0;
  int width_ = 0;
  int height_ = 0;
  std::vector<std::vector<std::uint8_t>> levels_;
  std::vector<std::int32_t> nearest_;
  std::vector<std::uint8_t> scratch_;
  std::vector<float> best_d2_;
  std::vector<std::uint8_t> kernel_lut_;  // value by quantised squared distance
  double lut_scale_ = 0.0;                // LUT index per m²
};

}  // namespace incline::maps::slam2d
