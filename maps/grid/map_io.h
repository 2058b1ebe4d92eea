#pragma once
// ROS map_server files: a YAML (image, resolution, origin, negate, occupied_thresh,
// free_thresh, mode) next to an 8-bit PGM image. Not real-time safe (file I/O, allocation).

#include <cstdint>
#include <string>
#include <vector>

#include "core/common/expected.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::maps {

/// An 8-bit grey image, row 0 at the top (as stored in the file).
struct GreyImage {
  int width = 0;
  int height = 0;
  std::vector<std::uint8_t> pixels;
};

/// Reads a binary (P5) or ASCII (P2) PGM with maxval ≤ 255. Errors name the file.
core::Expected<GreyImage> read_pgm(const std::string& path);
/// Writes a binary P5 PGM.
core::Expected<void> write_pgm(const std::string& path, const GreyImage& image);

struct MapMetadata {
  std::string image;  ///< as written in the YAML (relative to the YAML's folder)
  double resolution_m = 0.05;
  core::Pose2D origin;
  bool negate = false;
  double occupied_thresh = 0.65;
  double free_thresh = 0.196;
  std::string mode = "trinary";  ///< trinary, scale or raw
};

/// Loads a map_server YAML and its image. Every missing or malformed field is an error that
/// names the file and the key (and the line where yaml-cpp knows it).
core::Expected<OccupancyGrid> load_map(const std::string& yaml_path);

/// Writes `<stem>.pgm` and `<stem>.yaml` beside each other in map_saver's trinary encoding
/// (free 254, occupied 0, unknown 205). `yaml_path` must end in .yaml.
core::Expected<void> save_map(const OccupancyGrid& grid, const std::string& yaml_path);

}  // namespace incline::maps
