#pragma once
// Occupancy grid from laser scans at known poses (SLAM output or a log's corrected poses):
// log-odds per cell, a hit at each return and a miss on every cell the beam crossed
// (Bresenham), then map_server's trinary classes. Not real-time safe.

#include <vector>

#include "core/common/expected.h"
#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::maps::slam2d {

struct GridBuilderOptions {
  double resolution_m = 0.05;
  double max_range_m = 30.0;     ///< returns farther than this (or invalid) are not used
  double margin_m = 0.5;         ///< unknown border around the observed area
  double hit_log_odds = 0.85;    ///< ≈ p 0.7 per hit
  double miss_log_odds = -0.45;  ///< ≈ p 0.39 per miss
  double clamp_log_odds = 5.0;
  double occupied_probability = 0.6;  ///< at or above: occupied (one hit is enough)
  double free_probability = 0.4;      ///< at or below: free (one miss is enough)
  int max_cells = 40'000'000;         ///< refuse maps larger than this (bad poses)
};

/// Builds the grid. `poses[i]` is the laser pose of `scans[i]` in the map frame.
core::Expected<OccupancyGrid> build_occupancy_grid(const std::vector<core::Pose2D>& poses,
                                                   const std::vector<core::LaserScan>& scans,
                                                   const GridBuilderOptions& options = {});

}  // namespace incline::maps::slam2d
