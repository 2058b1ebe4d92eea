#pragma once
// The configuration space of a round robot on a traversable map: a cell is free for the
// footprint when the distance from its centre to the nearest blocked cell centre (occupied,
// unknown or off the map) is greater than the footprint radius. The distances come from the
// exact distance field (maps/distance), so a check is one byte per cell, never a loop over the
// footprint. Segment checks are exact on the grid: every cell of the segment's supercover
// (grid_line.h) is proven free, either visited one by one or, in the open, skipped in bulk
// using the distance field: from a cell whose centre is F cells clear of the footprint
// boundary, every cell touched by the next F - sqrt(2) cells of segment is free (the distance
// is 1-Lipschitz), so the walk jumps there.
//
// Also kept here, for the planners: the 4-connected components of the free cells (a segment
// moves between edge-adjacent cells, so these are exactly the regions a path can join; two
// points in different components are known unreachable at once) and, per component, the list
// of its cells (uniform sampling of C_free without rejection); and the narrow-passage cells of
// the static map (doors, gaps: FootprintMapOptions::narrow_passage_cells), which VSS-RRT
// samples more often.
//
// Replanning: set_overlay() adds the obstacle points the local costmap sees on top of the
// static map, stamping the footprint disk around each (the same test as the distance field:
// centre distance <= radius), then relabels the components.

#include <cstdint>
#include <span>
#include <vector>

#include "core/common/pose2d.h"
#include "core/planning/grid_line.h"
#include "maps/distance/distance_field.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::planning {

struct FootprintMapOptions {
  double footprint_radius_m = 0.32;  ///< the robot's circumscribed radius (RMP100 + margin)
  /// Longest jump of the segment walk in cells (0 disables the distance-field skipping). Also
  /// bounds the area an overlay point updates, so it trades open-space speed for overlay cost.
  int max_skip_cells = 16;
  /// A free cell is in a narrow passage when, along x or along y, the run of free cells
  /// through it is at most this long with blocked cells at both ends (a
  /// door, a gap between obstacles: the bridge test of Hsu et al. 2003 on the grid). The
  /// planners can sample these more often. 0: no narrow-passage cells.
  int narrow_passage_cells = 3;
};

/// Why a point is, or is not, a valid robot position.
enum class PointValidity : std::uint8_t {
  kFree,        ///< the footprint fits
  kOutsideMap,  ///< the point is off the grid
  kOccupied,    ///< the point's cell is occupied (or untraversable)
  kUnknown,     ///< the point's cell is unknown
  kTooClose,    ///< the cell is free but the footprint overlaps a blocked cell
};
[[nodiscard]] const char* to_string(PointValidity v) noexcept;

enum class MapStatus : std::uint8_t {
  kOk,
  kEmptyMap,          ///< zero width or height
  kBadResolution,     ///< resolution not finite and positive
  kBadRadius,         ///< footprint radius negative or not finite
  kGeometryMismatch,  ///< the distance field was computed for another geometry
  kFieldNotBlocking,  ///< the distance field does not count every occupied/unknown cell
};
[[nodiscard]] const char* to_string(MapStatus s) noexcept;

class FootprintMap {
 public:
  explicit FootprintMap(const FootprintMapOptions& options = {}) : options_(options) {}

  /// Builds the configuration space from a traversable map, computing its distance field
  /// (unknown counts as an obstacle). Not real-time safe (allocates).
  MapStatus set_map(const maps::OccupancyGrid& grid);
  /// Same, from a distance field already computed for `grid` (with unknown as obstacle).
  /// Not real-time safe (allocates).
  MapStatus set_map(const maps::OccupancyGrid& grid, const maps::DistanceField& field);

  /// Replaces the overlay by these obstacle points (world frame, metres): each blocks every
  /// cell within the footprint radius of its cell (and shortens the segment walk's jumps
  /// around it). Points off the map are ignored. Restores the static map first, then
  /// relabels the components. Real-time safe (no allocation); O(cells). Returns the number of
  /// points applied.
  int set_overlay(std::span<const core::Point2D> obstacle_points_m) noexcept;
  /// Removes the overlay. Real-time safe.
  void clear_overlay() noexcept { set_overlay({}); }

  [[nodiscard]] bool ready() const noexcept { return !blocked_.empty(); }
  [[nodiscard]] const maps::GridGeometry& geometry() const noexcept { return geometry_; }
  [[nodiscard]] const FootprintMapOptions& options() const noexcept { return options_; }
  [[nodiscard]] double resolution_m() const noexcept { return geometry_.resolution_m; }

  /// World (metres) → grid units, and back. Real-time safe.
  [[nodiscard]] GridPoint to_grid(const core::Point2D& p) const noexcept;
  [[nodiscard]] core::Point2D to_world(const GridPoint& g) const noexcept;

  [[nodiscard]] bool contains(int cx, int cy) const noexcept {
    return cx >= 0 && cy >= 0 && cx < geometry_.width && cy < geometry_.height;
  }
  /// Whether the footprint centred anywhere in cell (cx, cy) is free. Real-time safe.
  [[nodiscard]] bool cell_free(int cx, int cy) const noexcept {
    return contains(cx, cy) && blocked_[index(cx, cy)] == 0;
  }
  /// Whether the footprint centred anywhere in cell (cx, cy) is free on the static map (the
  /// overlay left out). Real-time safe.
  [[nodiscard]] bool static_cell_free(int cx, int cy) const noexcept {
    return contains(cx, cy) && static_blocked_[index(cx, cy)] == 0;
  }
  /// Changes (to a value no other map had) every time set_map() builds a static map, never
  /// with the overlay: what was derived from the static map stays valid while it is unchanged.
  [[nodiscard]] std::uint64_t revision() const noexcept { return revision_; }
  /// Whether the footprint centred at `g` is free. Real-time safe.
  [[nodiscard]] bool point_free(const GridPoint& g) const noexcept {
    return cell_free(static_cast<int>(std::floor(g.u)), static_cast<int>(std::floor(g.v)));
  }
  /// Classifies a world point for error reports. Real-time safe.
  [[nodiscard]] PointValidity classify(const core::Point2D& p) const noexcept;
  /// Distance from the cell holding `p` to the nearest blocked cell of the static map, in
  /// metres (0 off the map). Real-time safe.
  [[nodiscard]] double clearance_m(const core::Point2D& p) const noexcept;

  /// Whether every cell the segment touches is free. Real-time safe.
  [[nodiscard]] bool segment_free(const GridPoint& a, const GridPoint& b) const noexcept;
  /// Walks a→b and returns the parameter at which the segment enters its first blocked cell,
  /// or a value > 1 when the whole segment is free. The part [a, a + t (b - a)) for any t below
  /// the returned value touches only free cells. Real-time safe.
  [[nodiscard]] double first_blocked(const GridPoint& a, const GridPoint& b) const noexcept;

  /// Component label of a cell: 0 for blocked cells, 1.. for the 4-connected free regions.
  [[nodiscard]] std::int32_t component(int cx, int cy) const noexcept {
    return contains(cx, cy) ? labels_[index(cx, cy)] : 0;
  }
  [[nodiscard]] std::int32_t component(const GridPoint& g) const noexcept {
    return component(static_cast<int>(std::floor(g.u)), static_cast<int>(std::floor(g.v)));
  }
  [[nodiscard]] std::int32_t component_count() const noexcept { return component_count_; }
  /// Row-major indices of the cells of component `label` (1..component_count()).
  [[nodiscard]] std::span<const std::int32_t> component_cells(std::int32_t label) const noexcept;
  /// Row-major indices of the narrow-passage cells of the static map (see
  /// FootprintMapOptions::narrow_passage_cells); an overlay may block some of them.
  [[nodiscard]] std::span<const std::int32_t> narrow_cells() const noexcept {
    return {narrow_cells_.data(), narrow_cells_.size()};
  }
  /// Number of free cells (all components).
  [[nodiscard]] std::size_t free_cell_count() const noexcept;

 private:
  [[nodiscard]] std::size_t index(int cx, int cy) const noexcept {
    return static_cast<std::size_t>(cy) * static_cast<std::size_t>(geometry_.width) +
           static_cast<std::size_t>(cx);
  }
  void stamp(int cx, int cy) noexcept;
  void stamp_skip(int cx, int cy) noexcept;
  void label_components() noexcept;
  void find_narrow_cells();

  FootprintMapOptions options_;
  maps::GridGeometry geometry_;
  double radius_cells_sq_ = 0.0;  // footprint radius², grid units², with the tie tolerance
  int radius_cells_floor_ = 0;    // floor of the radius in cells (stamp extent)
  double cos_yaw_ = 1.0;
  double sin_yaw_ = 0.0;
  std::vector<std::int8_t> raw_;          // the static map's cell values (diagnostics)
  std::vector<float> static_distance_m_;  // static distance field (diagnostics)
  std::vector<std::uint8_t> static_blocked_;
  std::vector<std::uint8_t> blocked_;      // static + overlay
  std::vector<std::uint8_t> static_skip_;  // per free cell: safe jump of the walk, cells
  std::vector<std::uint8_t> skip_;         // static + overlay
  std::vector<std::uint8_t> overlay_;      // cells holding an overlay point (work buffer)
  std::vector<std::uint8_t> skip_stamp_;   // jump allowed at offset (dx, dy) from an obstacle
  int skip_stamp_r_ = 0;                   // the stamp spans [-r, r]^2
  double radius_cells_ = 0.0;
  std::vector<std::int32_t> labels_;
  std::vector<std::int32_t> queue_;        // flood-fill work buffer, one slot per cell
  std::vector<std::int32_t> comp_offset_;  // component c's cells: [offset[c], offset[c+1])
  std::vector<std::int32_t> comp_cells_;
  std::vector<std::int32_t> narrow_cells_;  // static map
  std::int32_t component_count_ = 0;
  std::uint64_t revision_ = 0;
};

}  // namespace incline::core::planning
