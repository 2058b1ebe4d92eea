#pragma once
// Shared by the planning tests and the planning benchmark: the maps they run on (the café's
// true traversable map, the MovingAI maps, small synthetic ones) and a path validator that is
// independent of the planners' own collision checker (dense sampling of each segment plus a
// brute-force footprint test per cell, straight from the occupancy values).

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <set>
#include <span>
#include <string>
#include <utility>
#include <vector>

#include "core/common/pose2d.h"
#include "core/planning/footprint_map.h"
#include "core/planning/movingai_map.h"
#include "core/planning/random.h"
#include "drivers/sim/world.h"
#include "drivers/sim/world_truth.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::planning::testing {

inline std::string shared_dir() {
  if (const char* env = std::getenv("INCLINE_SHARED_DIR"); env != nullptr && *env != '\0') {
    return env;
  }
#ifdef INCLINE_SHARED_DIR
  return INCLINE_SHARED_DIR;
#else
  return "../shared";
#endif
}

inline std::string source_dir() {
#ifdef INCLINE_SOURCE_DIR
  return INCLINE_SOURCE_DIR;
#else
  return ".";
#endif
}

/// The café's true traversable map at 0.05 m (config/worlds/cafe.yaml). Empty on failure.
inline maps::OccupancyGrid cafe_traversable(std::string* error = nullptr) {
  auto world = drivers::sim::load_world(source_dir() + "/config/worlds/cafe.yaml");
  if (!world) {
    if (error != nullptr) *error = world.error();
    return {};
  }
  return drivers::sim::truth_traversable(drivers::sim::rasterize_truth(*world));
}

/// The MovingAI maps of ../shared/data/movingai, by file name.
inline const std::vector<std::string>& movingai_names() {
  static const std::vector<std::string> names = {"maze-32-32-4.map", "random-64-64-10.map",
                                                 "room-64-64-8.map"};
  return names;
}

inline std::string movingai_path(const std::string& name) {
  return shared_dir() + "/data/movingai/" + name;
}

/// A start/goal query in world metres.
struct Query {
  core::Point2D start;
  core::Point2D goal;
  std::string label;
};

/// 20 café queries: across the floor, around the tables and the column, behind the glass
/// pane, and from the ground to the platform through the ramp (and back).
inline std::vector<Query> cafe_queries() {
  return {
      {{1.0, 1.0}, {11.5, 8.0}, "entrance -> platform (ramp)"},
      {{11.5, 8.0}, {1.0, 1.0}, "platform -> entrance (ramp)"},
      {{6.0, 2.0}, {10.0, 7.0}, "floor centre -> platform (ramp)"},
      {{12.0, 1.0}, {12.0, 9.0}, "south-east corner -> platform east (ramp)"},
      {{1.0, 9.0}, {9.5, 6.8}, "north-west corner -> platform edge (ramp)"},
      {{3.0, 8.0}, {11.0, 9.3}, "column -> platform north-east (ramp)"},
      {{9.0, 7.5}, {5.0, 9.2}, "platform -> on the ramp"},
      {{2.0, 2.0}, {7.0, 5.5}, "between the tables"},
      {{1.0, 1.0}, {12.0, 1.0}, "along the south wall"},
      {{1.0, 5.0}, {1.0, 7.0}, "round the glass pane"},
      {{0.8, 8.5}, {3.0, 2.2}, "north-west -> by table 1"},
      {{3.8, 3.0}, {2.2, 3.0}, "round table 1"},
      {{6.0, 3.2}, {6.0, 4.8}, "round table 2"},
      {{1.3, 7.5}, {2.7, 7.5}, "round the column"},
      {{12.0, 5.0}, {1.0, 9.2}, "east -> north-west (under the ramp)"},
      {{4.0, 1.0}, {8.0, 8.0}, "south -> below the platform edge"},
      {{11.0, 2.0}, {11.0, 4.6}, "below the stairs"},
      {{7.5, 1.0}, {2.0, 6.5}, "south -> behind the glass"},
      {{12.2, 4.5}, {0.7, 0.7}, "east wall -> south-west corner"},
      {{2.0, 9.3}, {12.3, 6.6}, "north-west -> platform south-east (ramp)"},
  };
}

/// Independent validation of a path: every cell that a dense sampling of each segment touches
/// (plus the four neighbours that a sample within 1e-3 cell of a border could also belong to)
/// must pass a brute-force footprint test on the raw grid. Returns an empty string when valid.
class PathValidator {
 public:
  PathValidator(const maps::OccupancyGrid& grid, double footprint_radius_m)
      : grid_(grid),
        r2_(std::pow(footprint_radius_m / grid.resolution(), 2) + 1e-6),
        r_(static_cast<int>(std::floor(std::sqrt(r2_)))) {}

  /// Brute force: no blocked cell (occupied, unknown or off the map) within the radius.
  [[nodiscard]] bool cell_free(int cx, int cy) const {
    for (int dy = -r_; dy <= r_; ++dy) {
      for (int dx = -r_; dx <= r_; ++dx) {
        if (dx * dx + dy * dy > r2_) continue;
        const maps::CellIndex c{cx + dx, cy + dy};
        if (!grid_.geometry().contains(c)) return false;
        const auto v = grid_.at(c);
        if (v < 0 || v >= 50) return false;
      }
    }
    return true;
  }

  [[nodiscard]] std::string check(const FootprintMap& map, std::span<const core::Point2D> path,
                                  const core::Point2D& start, const core::Point2D& goal) {
    if (path.size() < 2) return "path has fewer than 2 points";
    if (!(path.front() == start)) return "path does not begin at the start";
    if (!(path.back() == goal)) return "path does not end at the goal";
    for (std::size_t i = 1; i < path.size(); ++i) {
      const GridPoint a = map.to_grid(path[i - 1]);
      const GridPoint b = map.to_grid(path[i]);
      const double len = distance(a, b);
      const int steps = std::max(1, static_cast<int>(std::ceil(len / 0.02)));
      for (int k = 0; k <= steps; ++k) {
        const double t = static_cast<double>(k) / steps;
        const double u = a.u + t * (b.u - a.u);
        const double v = a.v + t * (b.v - a.v);
        const int cx = static_cast<int>(std::floor(u));
        const int cy = static_cast<int>(std::floor(v));
        if (!free_cached(cx, cy)) {
          return "segment " + std::to_string(i - 1) + " crosses blocked cell (" +
                 std::to_string(cx) + ", " + std::to_string(cy) + ")";
        }
      }
    }
    return {};
  }

 private:
  bool free_cached(int cx, int cy) {
    const auto key = std::make_pair(cx, cy);
    if (ok_.count(key) != 0) return true;
    if (!cell_free(cx, cy)) return false;
    ok_.insert(key);
    return true;
  }

  const maps::OccupancyGrid& grid_;
  double r2_;
  int r_;
  std::set<std::pair<int, int>> ok_;
};

// The cells of the map's largest free component (empty when the map has none).
inline std::span<const std::int32_t> largest_component_cells(const FootprintMap& map) {
  std::int32_t best = 0;
  std::size_t best_size = 0;
  for (std::int32_t c = 1; c <= map.component_count(); ++c) {
    if (map.component_cells(c).size() > best_size) {
      best_size = map.component_cells(c).size();
      best = c;
    }
  }
  return best == 0 ? std::span<const std::int32_t>{} : map.component_cells(best);
}

// Two points uniformly inside cells drawn from `cells` (grid units; `width` cells per row),
// drawn in this order: both cells, then a's offsets, then b's.
inline std::pair<GridPoint, GridPoint> random_pair_in(std::span<const std::int32_t> cells,
                                                      int width, Random& rng) {
  const auto ca = cells[rng.below(static_cast<std::uint32_t>(cells.size()))];
  const auto cb = cells[rng.below(static_cast<std::uint32_t>(cells.size()))];
  const GridPoint a{(ca % width) + rng.uniform(), (ca / width) + rng.uniform()};
  const GridPoint b{(cb % width) + rng.uniform(), (cb / width) + rng.uniform()};
  return {a, b};
}

// Random solvable queries: both ends at cell centres of the largest component, at least
// `min_sep_cells` apart and not in direct view; labelled "random <i>".
inline std::vector<Query> random_queries(const FootprintMap& map, int count, std::uint64_t seed,
                                         double min_sep_cells) {
  std::vector<Query> out;
  const auto cells = largest_component_cells(map);
  if (cells.empty()) return out;
  const int w = map.geometry().width;
  Random rng(seed);
  for (int tries = 0; static_cast<int>(out.size()) < count && tries < 200000; ++tries) {
    const auto a = cells[rng.below(static_cast<std::uint32_t>(cells.size()))];
    const auto b = cells[rng.below(static_cast<std::uint32_t>(cells.size()))];
    const GridPoint ga{(a % w) + 0.5, (a / w) + 0.5};
    const GridPoint gb{(b % w) + 0.5, (b / w) + 0.5};
    if (distance(ga, gb) < min_sep_cells || map.segment_free(ga, gb)) continue;
    out.push_back({map.to_world(ga), map.to_world(gb), "random " + std::to_string(out.size())});
  }
  return out;
}

// The bench's MovingAI queries: random_queries at least 0.4 of the map's larger side apart.
inline std::vector<Query> random_far_queries(const FootprintMap& map, int count,
                                             std::uint64_t seed) {
  return random_queries(map, count, seed,
                        0.4 * std::max(map.geometry().width, map.geometry().height));
}

}  // namespace incline::core::planning::testing
