#pragma once
// The maps a navigation run needs, read from a map directory (../shared/spec/cli.md, "Map
// directory"):
//   traversable.yaml  the traversable map: the global planner's and the costmap's static layer
//   laser.yaml        the 2D laser map AMCL localizes in (written by `incline map` from the
//                     SLAM poses; an added file of the map directory). Without it AMCL uses
//                     the traversable map, whose slope edges and stair cells a laser never sees.
//   ground            the ground surface for the costmap's slope awareness, derived from the
//                     traversable-map analysis when the directory holds it (see GroundData).
// Also the evaluation helper that writes the TRUE maps of a simulated world as a map directory
// (the world's ground truth, to run navigation on a perfect map). Not real-time safe.

#include <cstdint>
#include <optional>
#include <string>
#include <vector>

#include "core/common/expected.h"
#include "drivers/sim/world.h"
#include "maps/costmap/ground_surface.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::controller {

/// Per-cell ground for the costmap's slope test (owns the arrays GroundSurface views).
struct GroundData {
  maps::GridGeometry geometry;
  std::vector<float> height_m;     ///< NaN where unknown
  std::vector<std::uint8_t> kind;  ///< maps::GroundKind

  [[nodiscard]] maps::GroundSurface view() const noexcept { return {geometry, height_m, kind}; }
  [[nodiscard]] bool empty() const noexcept { return height_m.empty(); }
};

struct MapBundle {
  std::string directory;
  maps::OccupancyGrid traversable;
  maps::OccupancyGrid laser;
  bool laser_from_traversable = false;  ///< no laser.yaml: AMCL uses the traversable map
  GroundData ground;                    ///< empty: no slope awareness
};

/// Reads a map directory. Errors name the file.
Expected<MapBundle> load_map_bundle(const std::string& directory,
                                    const std::string& traversable_name = "traversable.yaml");

/// Writes `ground.yaml` + `ground.bin` (heights as float32 and kinds as bytes, row-major, the
/// geometry in the YAML). Errors name the file.
Expected<void> save_ground(const GroundData& ground, const std::string& directory);
/// Reads them back; nullopt-like empty GroundData when the directory has none.
Expected<GroundData> load_ground(const std::string& directory);

/// The true maps of a world, for evaluation: traversable.yaml from the world's ground truth
/// (drivers/sim world_truth), laser.yaml from the solid faces the laser plane cuts on the floor
/// and on every platform, and the true ground surface. Writes into `directory` (created).
Expected<void> write_truth_map_dir(const drivers::sim::World& world, const std::string& directory,
                                   double laser_height_m = 0.30);

/// The laser map alone (see write_truth_map_dir).
maps::OccupancyGrid truth_laser_map(const drivers::sim::World& world, double laser_height_m);
/// The ground alone.
GroundData truth_ground(const drivers::sim::World& world);

}  // namespace incline::core::controller
