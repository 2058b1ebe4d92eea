#pragma once
// Multi-layer maps and the traversable map of the paper's Sec. IV-B, from an OctoMap octree.
//
// Layers. The octree is cut bottom to top into horizontal layers d apart (d ≥ the octree
// resolution r, rounded to a multiple of it); layer i is the slab of voxel rows starting i·d
// above the floor's top voxel, projected to a 2D occupied / free / unknown grid (occupied if any
// voxel of the slab is occupied, free if one is free and none occupied). Every column's ground
// is the top of its lowest occupied voxel that has observed free space directly above; its
// level is the number of layers below that height, so "layer i's occupied region" (where the
// ground reaches layer i) is {level ≥ i} and its edge is the layer's contour.
//
// The paper's rule, eqs. (1)-(2): F = 0 (untraversable) if α ≥ θ, F = 1 (slope, traversable)
// if α < θ, with α = arctan(d / l) and l = r·v the edge difference between layers. Here α is
// measured over a stack of N consecutive layers (N = `layers`, default 4, so a stack spans
// (N-1)·d of height): for a cell between the contours of layer L and layer L+N-1,
//     α = arctan((N-1)·d / l),   l = r·v, v = voxel count between the two contours through the
// cell (geodesic distance on the ground, not across steps). With N = 2 this is the paper's
// per-layer-pair α_i; a larger N averages over N-1 layer pairs, which keeps a voxel-quantised
// 8° ramp below 10° and a 12° ramp above it. The stack slides up the layers in steps of d, so
// surfaces at any height are covered (the café's 0.36 m platform needs 8 layers of 0.05 m while
// one stack of 4 spans 0.15 m); the number of layer maps written is however many the ground's
// height range needs, at least N.
//
// Cases the paper leaves open, decided here:
//  * Layers disagree (one stack through a cell says slope, another says steep): untraversable.
//    Stairs with d < rise give both (treads look gentle between risers, risers vertical).
//  * A step (neighbouring ground more than max_step apart, i.e. two layers' contours at the
//    same place: v = 0, α = 90°) is untraversable on its upper side for step_edge_band_m: a
//    platform edge with no ramp is a drop-off. The lower side is not marked: from below the
//    step is an obstacle face, which the upper cells already block.
//  * A staircase's treads lie between a drop and a rise (steps) closer together than the
//    robot's footprint diameter (2·footprint_radius_m), the drop's top and the rise's foot
//    within a step of each other's height (both on the tread): untraversable, whatever the
//    stacks say between its risers. (A ramp's low side, where its drop to the floor grows from
//    one step to two, has cells near a drop's top two rows up and near that drop's own foot on
//    the floor: not a tread.) Cliff-bounded patches too small to hold the footprint (small box
//    tops) are untraversable too. The landing at the top of a staircase (a drop onto a tread) is
//    untraversable for stair_top_band_m (default 0.35 m ≥ a code-compliant run),
//    because the world's stair footprint includes its top tread flush with the landing and
//    falling down a staircase is what this map exists to prevent.
//  * The side edges of a slope (the paper: "marked as occupied for safety") are the lateral
//    boundary of the slope region — the cells whose stacks say "gentle slope", extended
//    downhill by one layer's run to the foot of the ramp, where the ramp is within one voxel
//    of the floor and no stack can see it, and uphill by one layer's run to its top, which lies
//    in the plateau's row (up to a layer's run of ramp, depending on where the plateau falls in
//    its voxel row) — for slope_edge_band_m. The part of the uphill extension on the plateau
//    beyond the top is flat ground of the same surface and gets no edges. The band is measured
//    from the slope's actual side: where the outer cells of its surface are already
//    untraversable (its side drop reads as a step, steep or stairs there), they count towards
//    the band's width, so the band does not reach further into the ramp. A notch in the
//    region's foot (neighbouring rows reach the floor at different places, the region continues
//    within a few cells across it) is not a side.
//  * Steep slopes (α ≥ θ) are untraversable, extended by one layer's run downhill and uphill
//    (their first and last layer are invisible to stacks as well).
//  * Obstacles: occupied voxels above the ground up to robot_height_m (table tops, overhangs,
//    walls); a column whose observed free space ends (unknown above) at or below the height of
//    overhangs on both sides of it along an axis, within 0.30 m, through columns unobserved at
//    that height too, is under the same top: it could not have seen it (a table top straddling
//    a voxel boundary, seen from below, reads free in patches, since the rays passing under it
//    clear the voxel row its hits fall in; a top seen from afar at a grazing angle gets a hit
//    every few decimetres, and the columns between were observed only near the floor, by the
//    rays to the floor under the top); a column with occupied voxels and no
//    ground at all (a wall's face, a column) too; and "ground" more than max_ground_height_m above
//    the floor (the top of the visible part of a wall, a shelf): the map covers one storey.
//  * Unknown stays unknown: no ground observed and no obstacle. A floor voxel (within a step of
//    the floor's height) with only unknown voxels up to observed free space within 0.30 m above
//    it is floor, not a wall's face: near the camera the rays fall steeply onto the floor and
//    their last free_space_margin (0.3 m) clears nothing just above it.
//  * A horizontal surface on a voxel boundary splits between two rows. The floor's two rows are
//    one floor when the smaller holds >= 5 % of the larger's columns and most of its cells
//    touch it (interleaved; a ramp's first row is a strip that touches it only along an edge),
//    and patches of floor one row lower are floor (levels below the floor count as the floor).
//    A platform top split in two large parts is a plateau, not a slope: a cell's stacks count
//    only where its own level's band, between the nearest lower and higher level through it,
//    is at most d / tan(2°) wide.
//  * The median filter of ground rows corrects noise and isolated spikes but not a platform's
//    convex corners (a cell with 3 neighbours at its height keeps it).
//
// The second method (TraverseMethod::kHeightMap) is a classic 2.5D elevation map for
// comparison: the top occupied voxel per column below robot height, untraversable where the
// local plane fit's slope is ≥ θ or a neighbour differs by more than max_step; no layers, no
// overhang handling.
//
// Not real-time safe (allocates; runs in the map/plan thread).

#include <cmath>
#include <cstdint>
#include <numbers>
#include <string>
#include <vector>

#include "core/common/expected.h"
#include "maps/grid/occupancy_grid.h"

namespace octomap {
class OcTree;
}

namespace incline::maps {

enum class TraverseMethod : std::uint8_t { kLayers, kHeightMap };
[[nodiscard]] const char* to_string(TraverseMethod m) noexcept;

struct TraverseOptions {
  TraverseMethod method = TraverseMethod::kLayers;
  int layers = 4;                ///< N: layers per stack (≥ 2)
  double layer_spacing_m = 0.0;  ///< d; 0 = the octree resolution (the minimum)
  double theta_rad = 10.0 * std::numbers::pi / 180.0;  ///< the robot's climbing limit
  double robot_height_m = 1.0;          ///< obstacles are occupied voxels up to this height
  double max_step_m = 0.0;              ///< steps above this are cliffs; 0 = one voxel
  double step_edge_band_m = 0.10;       ///< untraversable band on the upper side of a step
  double stair_top_band_m = 0.35;       ///< ... at the top of a staircase
  double slope_edge_band_m = 0.10;      ///< occupied band along a slope's side edges
  double footprint_radius_m = 0.32;     ///< cliff-bounded patches narrower than this are out
  double base_height_m = std::nan("");  ///< the floor's height; NaN = the commonest ground
  double max_ground_height_m = 0.70;    ///< higher "ground" is a wall top or shelf: obstacle
  double min_z_m = -1.0;                ///< octree rows looked at: [min_z, max_z] (map frame)
  double max_z_m = 3.0;
  double max_slope_search_m = 4.0;   ///< stacks longer than this are flat ground
  double heightmap_window_m = 0.30;  ///< heightmap: half-size of the plane-fit window

  /// Empty when valid (for an octree of resolution `resolution_m`), else the bad field.
  [[nodiscard]] std::string validate(double resolution_m) const;
};

/// Why a cell got its value (for pictures, tests and debugging).
enum class CellReason : std::uint8_t {
  kUnknown,      ///< no ground observed, no obstacle
  kFree,         ///< flat ground
  kSlope,        ///< on a slope below theta
  kObstacle,     ///< occupied voxels within robot height above the ground, or a wall face
  kSteep,        ///< slope at or above theta (a stack of layers rises too fast)
  kStep,         ///< upper side of a step / drop-off
  kStairTop,     ///< the landing at the top of a staircase
  kNarrowPatch,  ///< a cliff-bounded patch too small for the footprint (a small box top)
  kStairs,       ///< a tread: between a drop and a rise closer than the footprint's diameter
  kSlopeEdge,    ///< side edge of a slope
};
[[nodiscard]] const char* to_string(CellReason r) noexcept;

/// Per-cell ground: the surface height to expect (for the local costmap's slope awareness) and
/// its slope. NaN where there is no ground (unknown or obstacle). Heights are the centre of the
/// ground's top voxel averaged with same-surface neighbours (±r/2 quantisation).
struct GroundGrid {
  GridGeometry geometry;
  std::vector<float> height_m;
  std::vector<float> slope_rad;

  [[nodiscard]] bool valid(CellIndex c) const noexcept {
    return geometry.contains(c) && !std::isnan(height_m[geometry.index(c)]);
  }
  /// Ground height at a world point, NaN outside or without ground. Real-time safe.
  [[nodiscard]] float height_at(double x_m, double y_m) const noexcept {
    const auto c = geometry.world_to_cell(x_m, y_m);
    return geometry.contains(c) ? height_m[geometry.index(c)] : std::nanf("");
  }
  [[nodiscard]] float slope_at(double x_m, double y_m) const noexcept {
    const auto c = geometry.world_to_cell(x_m, y_m);
    return geometry.contains(c) ? slope_rad[geometry.index(c)] : std::nanf("");
  }
};

/// One projected layer: the slab [z_min_m, z_max_m).
struct LayerMap {
  double z_min_m = 0.0;
  double z_max_m = 0.0;
  OccupancyGrid grid;
};

struct TraverseStats {
  double extract_ms = 0.0;     ///< octree → dense voxel columns
  double classify_ms = 0.0;    ///< columns → traversable map
  double base_height_m = 0.0;  ///< the floor height used
  double layer_spacing_m = 0.0;
  int cells_free = 0;
  int cells_occupied = 0;
  int cells_unknown = 0;
};

struct TraversableMap {
  TraverseMethod method = TraverseMethod::kLayers;
  OccupancyGrid grid;            ///< the traversable map: 0 free, 100 untraversable, -1 unknown
  std::vector<LayerMap> layers;  ///< bottom to top (kLayers only)
  GroundGrid ground;
  std::vector<CellReason> reason;  ///< per cell, row-major as grid
  TraverseStats stats;
};

/// Octree → layers → traversable map. Errors: invalid options, an octree without a single
/// observed ground surface, or one too large to analyse. Not real-time safe.
core::Expected<TraversableMap> build_traversable_map(const octomap::OcTree& tree,
                                                     const TraverseOptions& options = {});

}  // namespace incline::maps
