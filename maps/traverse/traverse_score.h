#pragma once
// Cell-by-cell comparison of a traversable map with a simulated world's ground truth
// (drivers/sim/world_truth.h), for `incline traverse --score` and the tests.
//
// Each score is the fraction of the *observed* truth cells of a class (the map cell there is not
// unknown) that the map classifies right:
//   stairs_untraversable  kStairs cells untraversable
//   ramp_traversable      kRamp (a ramp's interior below theta) free
//   ramp_edges_occupied   kRampEdge (the bands along a ramp's open sides) untraversable
//   steep_untraversable   kSteepRamp (ramp interior at or above theta) untraversable
//   floor_free            kFloor and kPlatform cells farther than floor_margin_m from any other
//                         class (obstacles, stairs, ramps, drop-offs) free
//   obstacles_occupied    kObstacle (footprints of walls, boxes, cylinders, tables) untraversable
// and `observed` is the fraction of the world's floor area (every truth cell that is not an
// obstacle footprint) that the map does not leave unknown.
//
// A cell whose 8 neighbours are not all of its own class straddles a class boundary at the
// map's resolution; for the area classes (stairs, ramp, steep ramp, obstacles) such cells are not
// scored. The band classes (ramp edges) are scored whole. Drop-off bands are not scored (the
// spec has no key for them), but they are excluded from floor_free.
// Not real-time safe.

#include <cstdint>
#include <string>

#include "drivers/sim/world.h"
#include "drivers/sim/world_truth.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::maps {

struct ScoreOptions {
  drivers::sim::TruthOptions truth;  ///< resolution and theta are taken from the map/options
  double floor_margin_m = 0.10;      ///< floor cells this close to another class are not scored
};

struct ClassScore {
  std::uint32_t cells = 0;     ///< truth cells of the class that are scored
  std::uint32_t observed = 0;  ///< ... not unknown in the map
  std::uint32_t right = 0;     ///< ... classified right
  /// right / observed, NaN when nothing was observed.
  [[nodiscard]] double fraction() const noexcept;
};

struct TraverseScore {
  double observed = 0.0;
  ClassScore stairs_untraversable;
  ClassScore ramp_traversable;
  ClassScore ramp_edges_occupied;
  ClassScore steep_untraversable;
  ClassScore floor_free;
  ClassScore obstacles_occupied;
  std::uint32_t floor_area_cells = 0;
  std::uint32_t floor_area_observed = 0;
};

/// Scores `map` against `world` (truth rasterised at the map's resolution and `theta_rad`).
[[nodiscard]] TraverseScore score_traversable_map(const OccupancyGrid& map,
                                                  const drivers::sim::World& world,
                                                  double theta_rad,
                                                  const ScoreOptions& options = {});

}  // namespace incline::maps
