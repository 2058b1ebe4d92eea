#pragma once
// The global planner: variable step size bidirectional RRT (Wang et al., IROS 2017, Sec. V-A,
// Algorithm 1) and, in the same code with the same collision checker, the baselines it is
// compared with: fixed-step bidirectional RRT (the paper's "standard RRT" of Fig. 7) and
// fixed-step RRT-Connect (Kuffner & LaValle 2000).
//
// VSS-RRT, as Algorithm 1:
//  - try the direct start–goal segment first; if it collides, walk it from both ends and root
//    the trees' first children at the last free points (the "two points from l_init");
//  - each iteration, for each tree: sample x_rand in C_free, find x_near, and connect x_near
//    straight to x_rand; if the segment collides, x_new is the last free point before the
//    obstacle (no step limit: the step adapts to the free space);
//  - the trees join when a new node sees (has a free segment to) the other tree: one of its
//    join_candidates nearest nodes (16 by default; 1 is the literal "nearest node" rule, which
//    needs far more iterations through corridors: see docs/benchmarks.md); the path is read
//    back through both trees, then shortcut and smoothed (path_smoother.h).
// For narrow passages (doors), three changes, each measured in docs/benchmarks.md: x_new
// stops 0.1 m before the obstacle rather than a hair before it (a node against a wall is the
// nearest node of every sample behind it, and all those extensions are blocked at once); a
// blocked extension is retried from the next nearest node (extend_candidates); and half the
// samples come from the narrow-passage cells (narrow_sample_fraction), where there are any.
// The literal rule is extend_candidates 1, narrow_sample_fraction 0, obstacle_backoff_m 0.005.
//
// Replanning to the same goal searches from scratch for replan_seed_after_iterations (so the
// route around the new obstacle is chosen freely), then adds the still-free parts of the last
// path to both trees (replan_reuse_path), which then join at once in the common case: the
// replan's cost is bounded even when the goal lies behind a long narrow passage.
// The fixed-step RRT differs only in the extension (at most σ, dropped when it collides) and
// in joining (candidates within σ). RRT-Connect extends one tree by σ towards x_rand and then
// greedily steps the other tree towards the new node.
//
// Refinement (refine_rounds > 0, by default 3) runs only while the path may be more than
// refine_target_ratio times the optimum, judged against lower bounds on the optimal length,
// cheapest first: the landmark bound (length_bound.h, built once per static map by
// prepare(); the straight line without it), the crossing bound round the obstacle on the
// straight line (crossing_bound.h, exact, on the map with its overlay), and the bounded A* on
// the 16-move grid (LengthBound::tighten), only as far as it takes to vouch for the path.
// When none vouches, the path really may be too long (the wrong side of an obstacle, which no
// smoothing can change): the same A* is run on to the goal and its grid path, which lies in
// the homotopy class of the grid optimum, is smoothed and kept when shorter
// (refine_grid_path); only if an overlay blocks it (or its expansions run out) do RRT rounds
// follow: more searches from fresh seeds sampling the informed ellipse of the best length.
// When refinement stops on a bound, the path is within refine_target_ratio of the optimal
// length. A replan() to the same goal refines only with replan_refine_rounds (0 by default:
// latency first, the robot waits for it).
//
// Queries are answered like OMPL's solve(termination): a status with distinct failures. Start
// and goal are validated first; two valid points in different free components (labelled once
// per map in FootprintMap) are reported unreachable at once, without searching. Every buffer
// (node pools, nearest-neighbour indices, paths, smoother) is sized at construction from the
// options and the map geometry; solve() does not allocate and is real-time safe, but it is
// meant for the map/plan thread (it runs for up to the time budget).

#include <atomic>
#include <chrono>
#include <cstdint>
#include <span>
#include <string_view>
#include <vector>

#include "core/common/pose2d.h"
#include "core/planning/footprint_map.h"
#include "core/planning/length_bound.h"
#include "core/planning/nearest_index.h"
#include "core/planning/path_smoother.h"
#include "core/planning/random.h"

namespace incline::core::planning {

enum class PlannerKind : std::uint8_t {
  kVssRrt,      ///< variable step size bidirectional RRT (the paper's planner)
  kRrt,         ///< fixed step σ, two trees, joined when within σ and visible (paper Fig. 7)
  kRrtConnect,  ///< fixed step σ, Kuffner's greedy CONNECT
};
[[nodiscard]] const char* to_string(PlannerKind k) noexcept;
/// Parses "vss-rrt", "rrt" or "rrt-connect". Returns false on anything else.
[[nodiscard]] bool parse_planner_kind(std::string_view name, PlannerKind& out) noexcept;

enum class PlanStatus : std::uint8_t {
  kOk,            ///< a path was found (path() holds it)
  kInvalidStart,  ///< start off the map, in an obstacle, in unknown space or too close to one
  kInvalidGoal,   ///< same for the goal
  kUnreachable,   ///< start and goal lie in different free components: no path exists
  kTimeout,       ///< the termination condition (time or iterations) ended the search
  kNodeLimit,     ///< a tree's node pool filled up before a path was found
  /// The caller's cancel flag was raised before a first path was found. Raised (or the budget
  /// spent) during refinement, the search is anytime: it stops and answers kOk with the best
  /// path so far.
  kCancelled,
  kNoMap,  ///< the map is not built, or has another geometry than the planner's
};
/// "ok", "invalid_start", "invalid_goal", "unreachable", "timeout", "node_limit",
/// "cancelled", "no_map".
[[nodiscard]] const char* to_string(PlanStatus s) noexcept;

struct PlannerOptions {
  PlannerKind kind = PlannerKind::kVssRrt;
  double step_m = 1.0;             ///< σ of the fixed-step planners (vss-rrt ignores it)
  int max_nodes_per_tree = 20000;  ///< node pool of each tree
  double nn_bucket_size_m = 0.5;   ///< bucket edge of the nearest-neighbour index
  /// vss-rrt: x_new stops this far before the obstacle (along the segment). Not a hair's
  /// breadth: a node right against a wall is the nearest node of every sample behind that
  /// wall and each of their extensions is blocked at once (0.005 m: 90 % of the extensions
  /// on the room map dropped, 4x the iterations; bench: VSS-RRT variants table).
  double obstacle_backoff_m = 0.1;
  double min_extension_m = 0.05;  ///< shorter extensions are dropped (no progress)
  /// vss-rrt, rrt: a new node "sees the other tree" when one of the other tree's
  /// join_candidates nearest nodes is visible from it (1 = the nearest only). A node that
  /// enters a corridor sees far along it, rarely to the nearest node: more candidates join
  /// the trees through narrow passages in far fewer iterations (bench: Fig. 7 table).
  int join_candidates = 16;
  /// vss-rrt: when x_near's straight line to x_rand is blocked before it gets anywhere
  /// (x_new would be under min_extension from x_near), the extension is tried from the next
  /// nearest nodes, up to this many in all (1: x_near only, the literal rule). In a map of
  /// rooms most samples lie behind a wall from their nearest node, which sits against that
  /// wall; the second nearest often sees past it. More than 2 lengthen the café's tail
  /// (bench: VSS-RRT variants table).
  int extend_candidates = 2;
  /// vss-rrt: share of the samples drawn from the map's narrow-passage cells (doors,
  /// gaps: FootprintMap::narrow_cells) of the query's component instead of all its free cells.
  /// A door cell is seen from most of the convex room before it, so a sample there puts a
  /// node in the door, from which the next room is in view. Maps without such cells (the
  /// café at the robot's footprint) sample as before.
  double narrow_sample_fraction = 0.5;
  /// Refinement: after the first path, when the bounds cannot vouch for it, the grid path
  /// (refine_grid_path) and then up to this many more searches (within the termination
  /// condition), sampling only the ellipse where a shorter path could pass; the shortest
  /// smoothed path is kept. 0: the first path (the paper's planner), no bound test at all.
  int refine_rounds = 3;
  /// Refinement runs only while the best path is longer than this times the lower bound on
  /// the optimal length (LengthBound; the straight line without prepare()): a path within it
  /// is within it of the optimum. 0: every round runs (no test).
  double refine_target_ratio = 1.10;
  /// Refinement, first step (with prepare(), and when the bound cannot vouch for the first
  /// path): the shortest path on the 16-move grid of the static map, from the same A* that
  /// tightened the bound (LengthBound::shortest_path, resumed where it stopped), smoothed and
  /// kept when shorter. It lies in the homotopy class of the optimum, which RRT rounds may
  /// miss (random-64-64-10 1.575, room-64-64-8 1.744 after 3 rounds: docs/benchmarks.md);
  /// the rounds run only when it still leaves the path unvouched (an overlay blocks it, or
  /// max_path_expansions ran out). false: rounds only.
  bool refine_grid_path = true;
  /// Refinement's test: before the bounded A*, the crossing bound (crossing_bound.h: exact,
  /// round the obstacle on the straight line, on the map with its overlay; under 2 µs). It
  /// vouches for the café's "round a table / column / pane" paths, which otherwise took the
  /// A* 50–250 cells (4–14 µs). false: landmarks and the A* only.
  bool crossing_bound = true;
  /// The landmark table prepare() builds (0 landmarks: no table, the straight-line bound).
  LengthBoundOptions length_bound{};
  /// Refinement samples inside the ellipse whose major axis is this times the best smoothed
  /// length (raw RRT paths are longer than their smoothing, so 1.0 is too tight); 0: anywhere.
  double refine_ellipse_slack = 1.2;
  /// replan() to the same goal: refinement rounds (the same bound test as refine_rounds).
  /// 0 by default: replans are latency-bound (issue 9: ≤ 2 ms). A replan around a passing
  /// person can take the far side of a table (task5 seeds 1 and 7 on the mapped café: 25.7
  /// and 28.0 m against 15.3 m); 1 round shortened those to 20.9 and 17.3 m but made seed 1's
  /// replan 2.48 ms (docs/benchmarks.md, issue 9).
  int replan_refine_rounds = 0;
  /// replan() to the same goal: the trees start from what is still free of the previous path
  /// (the robot's tree from the farthest old vertex it sees, onwards while the old edges are
  /// free; the goal's tree from the goal backwards the same way), so the search only has to
  /// get around the new obstacle. false: every replan searches from scratch.
  bool replan_reuse_path = true;
  /// replan() with replan_reuse_path: the search first runs from scratch, as a first plan,
  /// for this many iterations (the route around the new obstacle is chosen freely, as before),
  /// and only then are the still-free chains of the last path added to the trees, which then
  /// join at once in the common case. Bounds the slow replans: a goal behind a long narrow
  /// passage (the café's ramp) took a search from scratch 400–1200 iterations (6 ms) to find
  /// again (docs/benchmarks.md, issue 9). 0: the chains seed the trees before the first
  /// iteration (every replan follows the old path wherever it is still free).
  int replan_seed_after_iterations = 120;
  SmootherOptions smoothing{};
};

/// When to stop searching (the first condition met ends the search).
struct Termination {
  std::int64_t max_iterations = 1'000'000;
  std::chrono::nanoseconds time_budget = std::chrono::milliseconds(50);  ///< <= 0: unlimited
  const std::atomic<bool>* cancel = nullptr;  ///< raised by another thread to abort

  static Termination iterations(std::int64_t n) {
    return {n, std::chrono::nanoseconds::zero(), nullptr};
  }
  static Termination time(std::chrono::nanoseconds budget) {
    return {1'000'000'000, budget, nullptr};
  }
};

struct PlanStats {
  std::int64_t iterations = 0;  ///< loop iterations (vss-rrt, rrt: one sample per tree), all rounds
  std::int64_t iterations_first = 0;  ///< of the first search (before any refinement)
  int refine_rounds = 0;              ///< refinement searches run
  int refine_improvements = 0;        ///< ... that shortened the path
  double lower_bound_m = 0.0;         ///< the lower bound on the optimal length refinement used
  int bound_expansions = 0;           ///< cells LengthBound::tighten() expanded for it
  /// Bounds computed beyond the landmarks' (0: they, or the straight line, vouched for the
  /// path; 1: the crossing bound was computed, crossing_bound.h; 2: the bounded A* ran too).
  int bound_tests = 0;
  /// Refinement took the grid's shortest path (PlannerOptions::refine_grid_path): 0 not
  /// tried, 1 tried but not kept (blocked by an overlay or not shorter), 2 kept.
  int grid_path = 0;
  std::int64_t samples = 0;
  std::int64_t extensions = 0;          ///< extension attempts (samples, connect steps)
  std::int64_t extensions_blocked = 0;  ///< dropped: blocked before min_extension from x_near
  std::int64_t extensions_retried = 0;  ///< ... of those saved by another near node
  std::int64_t segment_checks = 0;      ///< by the search and the smoother
  int start_tree_nodes = 0;
  int goal_tree_nodes = 0;
  bool direct = false;    ///< the direct start–goal segment was free
  double solve_ms = 0.0;  ///< the first search, until its raw path
  double smooth_ms = 0.0;
  double overlay_ms = 0.0;  ///< replan(): applying the obstacles and relabelling
  int reused_nodes = 0;     ///< replan(): old path vertices added to the trees
  /// replan(): the iteration after which the old path's chains were added (0: before the
  /// first; -1: not added, the search joined first or there was no old path to this goal).
  std::int64_t seeded_after_iterations = -1;
  double raw_length_m = 0.0;
  double smoothed_length_m = 0.0;
  int raw_points = 0;
  int smoothed_points = 0;
  PointValidity start_validity = PointValidity::kFree;
  PointValidity goal_validity = PointValidity::kFree;
};

class GlobalPlanner {
 public:
  /// Sizes every buffer for maps of `geometry`. Not real-time safe (allocates).
  GlobalPlanner(const PlannerOptions& options, const maps::GridGeometry& geometry);

  /// Builds the lower bound on path lengths (LengthBound) for `map`'s static map, which
  /// refinement tests paths against; call it after each FootprintMap::set_map (overlays do not
  /// invalidate it). Without it, or after the static map changed, solve() falls back to the
  /// straight-line bound (more refinement, the same guarantees). Does not allocate; not
  /// real-time safe (tens of ms on a 50 000-cell map: docs/benchmarks.md). Returns false when
  /// the map is not built or has another geometry.
  bool prepare(const FootprintMap& map) noexcept { return bound_.build(map); }

  /// Plans from `start` to `goal` (world frame, metres) on `map`, drawing samples from `seed`.
  /// Real-time safe (no allocation); bounded by `termination`.
  PlanStatus solve(const FootprintMap& map, const core::Point2D& start, const core::Point2D& goal,
                   std::uint64_t seed, const Termination& termination) noexcept;

  /// Replanning for the navigator: lays the obstacles the local costmap sees over the static
  /// map (FootprintMap::set_overlay, replacing the previous overlay), then plans from the new
  /// start. stats().overlay_ms is the overlay part. When the goal is the last path's goal
  /// (and PlannerOptions::replan_reuse_path), the still-free parts of the last path seed the
  /// trees (stats().reused_nodes). Real-time safe (no allocation).
  PlanStatus replan(FootprintMap& map, const core::Point2D& start, const core::Point2D& goal,
                    std::span<const core::Point2D> obstacle_points_m, std::uint64_t seed,
                    const Termination& termination) noexcept;
  /// The same on a map whose overlay the caller has laid already (the plan worker lays it
  /// first to validate and snap the start against it). Real-time safe (no allocation).
  PlanStatus replan(const FootprintMap& map, const core::Point2D& start, const core::Point2D& goal,
                    std::uint64_t seed, const Termination& termination) noexcept;

  /// The last path found, start to goal: smoothed (or raw when smoothing is off).
  [[nodiscard]] std::span<const core::Point2D> path() const noexcept {
    return {path_world_.data(), static_cast<std::size_t>(path_count_)};
  }
  /// The last path as read back through the trees, before shortcutting.
  [[nodiscard]] std::span<const core::Point2D> raw_path() const noexcept {
    return {raw_world_.data(), static_cast<std::size_t>(raw_count_)};
  }
  [[nodiscard]] const PlanStats& stats() const noexcept { return stats_; }
  [[nodiscard]] const PlannerOptions& options() const noexcept { return options_; }

  /// The trees of the last query, in grid units (tree 0 rooted at the start, 1 at the goal;
  /// parent -1 marks the root). For pictures and tests.
  [[nodiscard]] std::span<const GridPoint> tree_points(int tree) const noexcept;
  [[nodiscard]] std::span<const std::int32_t> tree_parents(int tree) const noexcept;

 private:
  struct Tree {
    NearestIndex index;  // points + nearest neighbour; node id = index id
    std::vector<std::int32_t> parent;
  };
  enum class Extend : std::uint8_t { kTrapped, kAdvanced, kReached };

  [[nodiscard]] bool out_of_budget(const Termination& t, std::int64_t iteration,
                                   PlanStatus& why) const noexcept;
  int add_node(Tree& tree, const GridPoint& p, int parent) noexcept;
  GridPoint sample() noexcept;
  Extend extend(Tree& tree, const GridPoint& target, int& new_id) noexcept;
  Extend extend_from(Tree& tree, int near, const GridPoint& target, int& new_id) noexcept;
  bool try_join(const Tree& other, const GridPoint& p, int& other_id) noexcept;
  PlanStatus search(const Termination& t) noexcept;
  PlanStatus search_bidirectional(const Termination& t) noexcept;
  PlanStatus search_connect(const Termination& t) noexcept;
  void build_path(int start_tree_node, int goal_tree_node) noexcept;  // into cand_raw_
  void reset_trees(const GridPoint& s, const GridPoint& g) noexcept;
  /// Adds the still-free chains of prev_path_ to the trees; true when they already join
  /// (the path is in cand_raw_ then).
  bool seed_from_previous(int n) noexcept;
  /// seed_from_previous() into trees that have grown already, then the joins of the added
  /// nodes with the other tree; true when a path is in cand_raw_.
  bool seed_and_join(int n) noexcept;
  /// The world-frame path and its statistics from the kept result.
  PlanStatus finish(const FootprintMap& map, const core::Point2D& start, const core::Point2D& goal,
                    double best) noexcept;
  double smooth_candidate() noexcept;  // cand_raw_ -> cand_path_, returns its length (cells)
  /// Refinement's first step: the bound's grid path into cand_raw_, checked on map_ (with its
  /// overlay), smoothed and kept when shorter than `best` (updated). True when kept.
  bool try_grid_path(double& best, double& lower) noexcept;
  void keep_candidate() noexcept;  // the candidate becomes the result
  bool segment_free(const GridPoint& a, const GridPoint& b) noexcept {
    ++stats_.segment_checks;
    return map_->segment_free(a, b);
  }

  PlannerOptions options_;
  maps::GridGeometry geometry_;
  double step_cells_ = 0.0;
  double backoff_cells_ = 0.0;
  double min_extension_cells_ = 0.0;
  Tree trees_[2];
  Random rng_;
  PathSmoother smoother_;
  LengthBound bound_;
  std::vector<GridPoint> raw_grid_;
  std::vector<GridPoint> path_grid_;
  std::vector<GridPoint> cand_raw_;
  std::vector<GridPoint> cand_path_;
  int cand_raw_count_ = 0;
  int cand_path_count_ = 0;
  std::vector<core::Point2D> raw_world_;
  std::vector<core::Point2D> path_world_;
  int raw_count_ = 0;
  int path_count_ = 0;
  PlanStats stats_;
  // Per query.
  const FootprintMap* map_ = nullptr;
  std::span<const std::int32_t> sample_cells_;
  std::span<const std::int32_t> narrow_cells_;
  std::int32_t sample_component_ = 0;
  GridPoint start_grid_;
  GridPoint goal_grid_;
  double informed_cells_ = 0.0;  // > 0 while refining: samples inside this ellipse
  std::chrono::steady_clock::time_point started_;
  bool pool_full_ = false;
  std::vector<GridPoint> prev_path_;  // replan(): the last path, grid units
  int prev_count_ = 0;                // > 0 while solve() may reuse it
  int seed_count_ = 0;                // search(): old path vertices to add at seed_at_
  std::int64_t seed_at_ = 0;          // search(): iteration after which they are added
};

}  // namespace incline::core::planning
