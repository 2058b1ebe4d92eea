#pragma once
// The map directory of ../shared/spec/cli.md for a traversable map: traversable.pgm/.yaml and
// layer_<i>.pgm/.yaml (map_server trinary: black occupied or untraversable, white free, grey
// unknown) and map.png, the layers and the traversable map side by side like the paper's
// Fig. 5(b), plus a panel coloured by why each cell got its value. Not real-time safe.

#include <string>

#include "core/common/expected.h"
#include "maps/traverse/traversable_map.h"

namespace incline::maps {

/// Writes the grids and the picture into `dir` (created if missing). Errors name the file.
core::Expected<void> write_map_dir(const TraversableMap& map, const std::string& dir);

/// Just the picture.
core::Expected<void> write_traverse_png(const TraversableMap& map, const std::string& path);

}  // namespace incline::maps
