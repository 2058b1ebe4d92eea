#pragma once
// A cheap lower bound on the length of the shortest collision-free path between two points of
// a FootprintMap, for deciding whether a planned path may be far from optimal (and is worth
// refining) without searching the grid per query.
//
// Landmark ("ALT", Goldberg & Harrelson 2005) bounds: once per static map, a grid Dijkstra
// from each of K landmarks (chosen farthest-point, so they sit at the ends of the map's
// corridors and rooms) over the free cells, with 16 moves (the 8 neighbours and the knight
// moves; each move needs the cells its segment crosses free). By the triangle inequality,
// |d(L, a) - d(L, b)| <= d(a, b) for every landmark L. A 16-move grid path is at most
// kGridStretch (1/cos(13.3°) = 1.0275) longer than the straight line it follows, so dividing
// by it turns the grid differences into bounds on the any-angle length; the end points' offsets
// from their cell centres come off too, and a half-cell margin (kSlackCells): next to obstacles
// the grid's stretch is not a proof, so this is a bound checked against Theta* in the tests and
// the bench rather than a theorem. The bound is the largest of these and the straight line.
//
// Built from the static map (FootprintMap::static_cell_free): an overlay only adds obstacles,
// which only lengthen paths, so the bound stays a bound while the static map is unchanged
// (FootprintMap::revision()). Every buffer is sized at construction for the geometry; build()
// does not allocate. Not real-time safe to build (O(K · cells · log cells): the café's 52 000
// cells, 12 landmarks: see docs/benchmarks.md); lower_bound() is real-time safe (2K loads).

#include <cstdint>
#include <vector>

#include "core/planning/footprint_map.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::planning {

struct LengthBoundOptions {
  int landmarks = 12;  ///< K (at most kMaxLandmarks): more give tighter bounds, K floats a cell
  /// Components with fewer free cells than this share of all free cells get no landmark of
  /// their own (specks left by the footprint; their queries get the straight-line bound).
  double min_component_share = 0.02;
  /// tighten(): most cells one query's bounded search may expand.
  int max_expansions = 4096;
  /// shortest_path(): most cells the same search may expand in all, to the goal (0: every
  /// cell of the map, which bounds it anyway: with a consistent heuristic no cell is expanded
  /// twice). 16384 cells take about 1 ms (café: 1200–1600 for its detour queries); beyond,
  /// the planner's RRT rounds take over.
  int max_path_expansions = 16384;
};

class LengthBound {
 public:
  /// The straight-line ratio of a 16-move grid path at its worst direction.
  static constexpr double kGridStretch = 1.0275;
  static constexpr int kMaxLandmarks = 64;
  /// Taken off every bound: next to obstacles the 16-move grid cannot always follow a free
  /// straight line within kGridStretch (a 1-cell passage at an odd angle makes it step
  /// around); measured excess on the café without this margin: 0.27 cells (tests/core).
  static constexpr double kSlackCells = 0.5;

  /// Sizes every buffer for maps of `geometry`. Not real-time safe (allocates).
  LengthBound(const LengthBoundOptions& options, const maps::GridGeometry& geometry);

  /// Computes the landmark distances on `map`'s static free cells. Returns false (and clears
  /// the bound) when the map is not built or has another geometry. Does not allocate; takes
  /// O(K · cells · log cells) time: call it when the static map changes, not per query.
  bool build(const FootprintMap& map) noexcept;
  /// Whether the landmark distances were built from `map`'s current static map.
  [[nodiscard]] bool matches(const FootprintMap& map) const noexcept {
    return built_revision_ != 0 && map.ready() && map.revision() == built_revision_;
  }
  /// A lower bound on the length (grid units) of any collision-free path from a to b (points
  /// in free cells), given the map build() saw or that map with more obstacles; the straight
  /// line when not built. Real-time safe.
  [[nodiscard]] double lower_bound(const GridPoint& a, const GridPoint& b) const noexcept;
  /// A tighter lower bound where the landmarks' is loose (around a single obstacle, where no
  /// landmark lies behind either end): A* on the same 16-move grid from a's cell to b's, with
  /// the landmark bound as its (consistent) heuristic. The smallest f = g + h it has to expand
  /// never exceeds the grid distance, so it is a lower bound at every step; the search stops
  /// as soon as that bound reaches `enough` (grid units: the caller needs no more), at b, or
  /// after max_expansions cells. Returns max(lower_bound(a, b), that bound). Real-time safe
  /// (no allocation; bounded by max_expansions). expansions() tells how many it took.
  [[nodiscard]] double tighten(const GridPoint& a, const GridPoint& b, double enough) noexcept;
  /// The shortest path from a to b on the same 16-move grid of the static free cells: the
  /// search tighten(a, b, ...) left off is resumed (or a new one started) and run to b's
  /// cell, within max_path_expansions in all. Writes a, the cell centres where the grid path
  /// turns, and b into out[0..n) and returns n (0: not found within the expansions, different
  /// components, or more than `capacity` vertices). Every segment crosses only cells free in
  /// the static map (a to its cell's centre stays in that free cell; collinear moves join
  /// into one segment); an overlay may still block it, so the caller checks it on its map.
  /// The path is in the homotopy class of the grid optimum, which is within kGridStretch of
  /// the any-angle optimum: smoothing it (PathSmoother) pulls it taut in that class.
  /// Afterwards search_bound() is the lower bound from the grid distance. Real-time safe (no
  /// allocation; bounded by max_path_expansions and the map size).
  int shortest_path(const GridPoint& a, const GridPoint& b, GridPoint* out, int capacity) noexcept;
  /// The lower bound (grid units) the last tighten() / shortest_path() reached.
  [[nodiscard]] double search_bound() const noexcept { return search_bound_; }
  /// Cells expanded by the last tighten() and the shortest_path() that resumed it.
  [[nodiscard]] int expansions() const noexcept { return expansions_; }
  [[nodiscard]] int landmark_count() const noexcept { return landmark_count_; }
  /// Cell index (row-major) of landmark k, for tests and pictures.
  [[nodiscard]] std::int32_t landmark_cell(int k) const noexcept {
    return landmark_cells_[static_cast<std::size_t>(k)];
  }

 private:
  /// Grid Dijkstra from `source` over the static free cells into distance row `row`.
  void dijkstra(std::int32_t source, float* row) noexcept;
  /// The landmarks' bound on the grid distance from cell c to the goal cell (grid units),
  /// whose landmark distances are to_goal[0..K); c in the goal's component.
  [[nodiscard]] float heuristic(std::int32_t c, const float* to_goal) const noexcept;
  [[nodiscard]] bool free_cell(int cx, int cy) const noexcept {
    return cx >= 0 && cy >= 0 && cx < geometry_.width && cy < geometry_.height &&
           free_[static_cast<std::size_t>(cy) * static_cast<std::size_t>(geometry_.width) +
                 static_cast<std::size_t>(cx)] != 0;
  }
  /// Starts tighten()'s A* from a's cell to b's (false: nothing to search: not built, ends
  /// not free, or in different components).
  bool begin_search(const GridPoint& a, const GridPoint& b) noexcept;
  /// Runs the A* begun by begin_search() until the bound reaches `enough`, the goal cell is
  /// next to expand (search_reached_), or `max_expansions` cells were expanded in all.
  void run_search(double enough, int max_expansions) noexcept;
  /// Empties the heap (heap_pos_ marks membership).
  void clear_heap() noexcept;
  /// Inserts `cell` with `key`, or moves it up after its key decreased to `key`.
  void heap_push(std::int32_t cell, float key) noexcept;
  std::int32_t heap_pop() noexcept;

  LengthBoundOptions options_;
  maps::GridGeometry geometry_;
  std::uint64_t built_revision_ = 0;
  int landmark_count_ = 0;
  /// Floats per cell in dist_: K rounded up to 4, so that the heuristic takes 4 at a time
  /// (the padding holds kUnreached for every cell and adds |U - U| = 0).
  int stride_ = 0;
  std::vector<float> dist_;  // cell c's distances to the K landmarks: [c * stride_, ... + K)
  std::vector<float> row_;   // one landmark's distances (build()'s work row)
  std::vector<std::int32_t> landmark_cells_;
  std::vector<float> nearest_;            // per cell: distance to the nearest landmark so far
  std::vector<std::int32_t> label_;       // per cell: static component (flood fill), 0 blocked
  std::vector<std::int32_t> label_size_;  // per label: cells
  // Binary min-heap of cells; the key sits next to the cell, so sifting compares adjacent
  // entries instead of loading each cell's key from a per-cell array (half of tighten()'s
  // time went to those loads: docs/benchmarks.md).
  struct HeapEntry {
    float key;
    std::int32_t cell;
  };
  std::vector<HeapEntry> heap_;
  std::vector<std::int32_t> heap_pos_;  // per cell: position in heap_, -1 when absent
  int heap_size_ = 0;
  // The static free cells build() saw (tighten() runs without the map), and tighten()'s search.
  std::vector<std::uint8_t> free_;
  // tighten()'s per-cell state, together in one 16-byte record: a cell seen for the first
  // time costs one cache line rather than one per array.
  struct SearchNode {
    float g = 0.0f;               // cost from the start cell (valid when stamped)
    float f = 0.0f;               // g + h, the heap's key
    std::uint32_t stamp = 0;      // search id that set g (no clearing per query)
    std::int32_t came_from = -1;  // predecessor on the search's best path
  };
  std::vector<SearchNode> nodes_;
  std::vector<std::uint16_t> moves_;  // per cell: bit i set when kMoves[i] is free from it
  std::uint32_t search_id_ = 0;
  int expansions_ = 0;
  // The search begin_search() set up (resumed by shortest_path()).
  bool search_active_ = false;
  bool search_reached_ = false;  // the goal cell is at the top of the heap: its g is final
  std::int32_t search_start_ = -1;
  std::int32_t search_goal_ = -1;
  double search_offsets_ = 0.0;  // end points' offsets from their cell centres + kSlackCells
  double search_bound_ = 0.0;
  alignas(16) float to_goal_[kMaxLandmarks] = {};  // the goal cell's landmark distances
};

}  // namespace incline::core::planning
