#include "core/planning/global_planner.h"

#include <algorithm>
#include <cmath>
#include <utility>

#include "core/planning/crossing_bound.h"

namespace incline::core::planning {
namespace {

using Clock = std::chrono::steady_clock;

double ms_since(Clock::time_point t0) noexcept {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

GridPoint lerp(const GridPoint& a, const GridPoint& b, double t) noexcept {
  return {a.u + t * (b.u - a.u), a.v + t * (b.v - a.v)};
}

}  // namespace

const char* to_string(PlannerKind k) noexcept {
  switch (k) {
    case PlannerKind::kVssRrt:
      return "vss-rrt";
    case PlannerKind::kRrt:
      return "rrt";
    case PlannerKind::kRrtConnect:
      return "rrt-connect";
  }
  return "?";
}

bool parse_planner_kind(std::string_view name, PlannerKind& out) noexcept {
  for (const auto k : {PlannerKind::kVssRrt, PlannerKind::kRrt, PlannerKind::kRrtConnect}) {
    if (name == to_string(k)) {
      out = k;
      return true;
    }
  }
  return false;
}

const char* to_string(PlanStatus s) noexcept {
  switch (s) {
    case PlanStatus::kOk:
      return "ok";
    case PlanStatus::kInvalidStart:
      return "invalid_start";
    case PlanStatus::kInvalidGoal:
      return "invalid_goal";
    case PlanStatus::kUnreachable:
      return "unreachable";
    case PlanStatus::kTimeout:
      return "timeout";
    case PlanStatus::kNodeLimit:
      return "node_limit";
    case PlanStatus::kCancelled:
      return "cancelled";
    case PlanStatus::kNoMap:
      return "no_map";
  }
  return "?";
}

GlobalPlanner::GlobalPlanner(const PlannerOptions& options, const maps::GridGeometry& geometry)
    : options_(options),
      geometry_(geometry),
      smoother_(options.smoothing, 2 * std::max(1, options.max_nodes_per_tree) + 2),
      bound_(options.length_bound, geometry) {
  const double res = geometry.resolution_m > 0.0 ? geometry.resolution_m : 1.0;
  step_cells_ = std::max(1e-3, options.step_m / res);
  backoff_cells_ = std::max(0.0, options.obstacle_backoff_m / res);
  min_extension_cells_ = std::max(1e-3, options.min_extension_m / res);
  const int cap = std::max(1, options.max_nodes_per_tree);
  for (auto& t : trees_) {
    t.index.reset(
        NearestIndexOptions{.capacity = cap,
                            .width = static_cast<double>(geometry.width),
                            .height = static_cast<double>(geometry.height),
                            .bucket_size = std::max(1.0, options.nn_bucket_size_m / res)});
    t.parent.assign(static_cast<std::size_t>(cap), -1);
  }
  const std::size_t path_cap = 2 * static_cast<std::size_t>(cap) + 2;
  raw_grid_.resize(path_cap);
  path_grid_.resize(path_cap);
  cand_raw_.resize(path_cap);
  cand_path_.resize(path_cap);
  raw_world_.resize(path_cap);
  path_world_.resize(path_cap);
  prev_path_.resize(path_cap);
}

std::span<const GridPoint> GlobalPlanner::tree_points(int tree) const noexcept {
  if (tree < 0 || tree > 1) return {};
  return trees_[tree].index.points();
}

std::span<const std::int32_t> GlobalPlanner::tree_parents(int tree) const noexcept {
  if (tree < 0 || tree > 1) return {};
  return {trees_[tree].parent.data(), static_cast<std::size_t>(trees_[tree].index.size())};
}

bool GlobalPlanner::out_of_budget(const Termination& t, std::int64_t iteration,
                                  PlanStatus& why) const noexcept {
  if (t.cancel != nullptr && t.cancel->load(std::memory_order_relaxed)) {
    why = PlanStatus::kCancelled;
    return true;
  }
  if (iteration > t.max_iterations || (t.time_budget > std::chrono::nanoseconds::zero() &&
                                       Clock::now() - started_ >= t.time_budget)) {
    why = PlanStatus::kTimeout;
    return true;
  }
  return false;
}

int GlobalPlanner::add_node(Tree& tree, const GridPoint& p, int parent) noexcept {
  const int id = tree.index.insert(p);
  if (id < 0) {
    pool_full_ = true;
    return -1;
  }
  tree.parent[static_cast<std::size_t>(id)] = parent;
  return id;
}

GridPoint GlobalPlanner::sample() noexcept {
  // Uniform over the free cells of the start's component (C_free as far as this query can
  // reach), then uniform inside the cell. While refining, only inside the informed ellipse
  // (a few tries, then any free point: the ellipse may hold few free cells).
  ++stats_.samples;
  const auto n = static_cast<std::uint32_t>(sample_cells_.size());
  GridPoint p;
  for (int attempt = 0; attempt < 16; ++attempt) {
    std::int32_t c = sample_cells_[rng_.below(n)];
    if (!narrow_cells_.empty() && options_.narrow_sample_fraction > 0.0 &&
        rng_.uniform() < options_.narrow_sample_fraction) {
      // A narrow-passage cell, if it lies in this query's component (an overlay may have
      // blocked it, or it lies elsewhere): otherwise the uniform draw stands.
      const std::int32_t nc =
          narrow_cells_[rng_.below(static_cast<std::uint32_t>(narrow_cells_.size()))];
      if (map_->component(nc % geometry_.width, nc / geometry_.width) == sample_component_) c = nc;
    }
    const int cx = c % geometry_.width;
    const int cy = c / geometry_.width;
    const double du = rng_.uniform();
    const double dv = rng_.uniform();
    p = {cx + du, cy + dv};
    if (informed_cells_ <= 0.0 ||
        distance(p, start_grid_) + distance(p, goal_grid_) <= informed_cells_) {
      break;
    }
  }
  return p;
}

GlobalPlanner::Extend GlobalPlanner::extend(Tree& tree, const GridPoint& target,
                                            int& new_id) noexcept {
  new_id = -1;
  ++stats_.extensions;
  if (options_.kind == PlannerKind::kVssRrt) {
    // Connect x_near straight to x_rand; on a collision keep the last free point before it.
    // When that gets nowhere (x_near sits against the obstacle between it and x_rand: in a
    // map of rooms, most samples lie behind a wall from their nearest node), try the next
    // nearest nodes, one of which may see past the obstacle (through the door). One k-nearest
    // query serves them all (its first is the nearest).
    int ids[NearestIndex::kMaxK];
    const int k = std::clamp(options_.extend_candidates, 1, NearestIndex::kMaxK);
    const int n = k == 1 ? ((ids[0] = tree.index.nearest(target)) >= 0 ? 1 : 0)
                         : tree.index.k_nearest(target, k, ids);
    if (n == 0) return Extend::kTrapped;
    // A sample this close to the tree adds nothing (the nearest is within min_extension).
    if (distance(tree.index.point(ids[0]), target) < min_extension_cells_) return Extend::kTrapped;
    for (int i = 0; i < n; ++i) {
      const Extend r = extend_from(tree, ids[i], target, new_id);
      if (r != Extend::kTrapped) {
        if (i > 0) ++stats_.extensions_retried;
        return r;
      }
      if (pool_full_) return r;
    }
    ++stats_.extensions_blocked;
    return Extend::kTrapped;
  }

  const int near = tree.index.nearest(target);
  if (near < 0) return Extend::kTrapped;
  const GridPoint from = tree.index.point(near);
  const double d = distance(from, target);
  if (d < min_extension_cells_) return Extend::kTrapped;

  // Fixed step σ: move at most σ towards the target; drop the extension if it collides.
  const bool reaches = d <= step_cells_;
  const GridPoint to = reaches ? target : lerp(from, target, step_cells_ / d);
  if (!segment_free(from, to)) {
    ++stats_.extensions_blocked;
    return Extend::kTrapped;
  }
  new_id = add_node(tree, to, near);
  if (new_id < 0) return Extend::kTrapped;
  return reaches ? Extend::kReached : Extend::kAdvanced;
}

GlobalPlanner::Extend GlobalPlanner::extend_from(Tree& tree, int near, const GridPoint& target,
                                                 int& new_id) noexcept {
  const GridPoint from = tree.index.point(near);
  const double d = distance(from, target);
  if (d < min_extension_cells_) return Extend::kTrapped;
  ++stats_.segment_checks;
  const double t_hit = map_->first_blocked(from, target);
  if (t_hit > 1.0) {
    new_id = add_node(tree, target, near);
    return new_id >= 0 ? Extend::kReached : Extend::kTrapped;
  }
  const double t = t_hit - backoff_cells_ / d;
  if (t * d < min_extension_cells_) return Extend::kTrapped;
  new_id = add_node(tree, lerp(from, target, t), near);
  return new_id >= 0 ? Extend::kAdvanced : Extend::kTrapped;
}

bool GlobalPlanner::try_join(const Tree& other, const GridPoint& p, int& other_id) noexcept {
  int ids[NearestIndex::kMaxK];
  const int n = other.index.k_nearest(p, options_.join_candidates, ids);
  for (int i = 0; i < n; ++i) {
    const GridPoint& q = other.index.point(ids[i]);
    if (options_.kind == PlannerKind::kRrt && distance(p, q) > step_cells_) return false;
    if (segment_free(p, q)) {
      other_id = ids[i];
      return true;
    }
  }
  return false;
}

PlanStatus GlobalPlanner::search_bidirectional(const Termination& term) noexcept {
  // Algorithm 1: the direct segment collided; extend each tree towards the other root first
  // (for vss-rrt this keeps the last free point of l_init seen from either end).
  for (int i = 0; i < 2; ++i) {
    int id = -1;
    const Extend r = extend(trees_[i], trees_[1 - i].index.point(0), id);
    if (r != Extend::kTrapped) {
      int other = -1;
      if (try_join(trees_[1 - i], trees_[i].index.point(id), other)) {
        build_path(i == 0 ? id : other, i == 0 ? other : id);
        return PlanStatus::kOk;
      }
    }
  }
  for (std::int64_t iter = 1;; ++iter) {
    PlanStatus why = PlanStatus::kTimeout;
    if (out_of_budget(term, iter, why)) return why;
    // replan(): the old path's chains join the trees after seed_at_ iterations from scratch.
    if (seed_count_ >= 2 && iter == seed_at_ + 1) {
      const int n = seed_count_;
      seed_count_ = 0;
      stats_.seeded_after_iterations = seed_at_;
      if (seed_and_join(n)) return PlanStatus::kOk;
      if (pool_full_) return PlanStatus::kNodeLimit;
    }
    stats_.iterations = iter;
    for (int i = 0; i < 2; ++i) {
      int id = -1;
      const Extend r = extend(trees_[i], sample(), id);
      if (pool_full_) return PlanStatus::kNodeLimit;
      if (r == Extend::kTrapped) continue;
      int other = -1;
      if (try_join(trees_[1 - i], trees_[i].index.point(id), other)) {
        build_path(i == 0 ? id : other, i == 0 ? other : id);
        return PlanStatus::kOk;
      }
    }
  }
}

PlanStatus GlobalPlanner::search_connect(const Termination& term) noexcept {
  int a = 0;
  for (std::int64_t iter = 1;; ++iter) {
    PlanStatus why = PlanStatus::kTimeout;
    if (out_of_budget(term, iter, why)) return why;
    stats_.iterations = iter;
    const int b = 1 - a;
    int id = -1;
    const Extend r = extend(trees_[a], sample(), id);
    if (pool_full_) return PlanStatus::kNodeLimit;
    if (r != Extend::kTrapped) {
      // CONNECT: step the other tree towards the new node until it arrives or is blocked.
      const GridPoint target = trees_[a].index.point(id);
      while (true) {
        int id_b = -1;
        const Extend rb = extend(trees_[b], target, id_b);
        if (pool_full_) return PlanStatus::kNodeLimit;
        if (rb == Extend::kReached) {
          build_path(a == 0 ? id : id_b, a == 0 ? id_b : id);
          return PlanStatus::kOk;
        }
        if (rb == Extend::kTrapped) break;
      }
    }
    a = b;
  }
}

void GlobalPlanner::build_path(int start_tree_node, int goal_tree_node) noexcept {
  int n = 0;
  for (int k = start_tree_node; k >= 0; k = trees_[0].parent[static_cast<std::size_t>(k)]) {
    cand_raw_[static_cast<std::size_t>(n++)] = trees_[0].index.point(k);
  }
  std::reverse(cand_raw_.begin(), cand_raw_.begin() + n);
  for (int k = goal_tree_node; k >= 0; k = trees_[1].parent[static_cast<std::size_t>(k)]) {
    const GridPoint& p = trees_[1].index.point(k);
    if (n > 0 && cand_raw_[static_cast<std::size_t>(n - 1)] == p) continue;  // joined exactly
    cand_raw_[static_cast<std::size_t>(n++)] = p;
  }
  cand_raw_count_ = n;
}

void GlobalPlanner::reset_trees(const GridPoint& s, const GridPoint& g) noexcept {
  for (auto& t : trees_) t.index.clear();
  pool_full_ = false;
  add_node(trees_[0], s, -1);
  add_node(trees_[1], g, -1);
}

bool GlobalPlanner::seed_from_previous(int n) noexcept {
  // prev_path_[0..n) runs from the old start to this goal. The robot's tree: the farthest old
  // vertex the new start sees, then on along the old path while its edges stay free. The
  // goal's tree: from the goal backwards while the edges stay free, down to the vertex after
  // the robot's chain. The new obstacle sits between the two chains.
  const GridPoint* p = prev_path_.data();
  int first = -1;
  for (int i = n - 2; i >= 0 && first < 0; --i) {
    if (segment_free(start_grid_, p[i])) first = i;
  }
  int last_a = 0;  // node id of the end of the robot's chain in tree 0
  int end_a = -1;  // old index of that end
  if (first >= 0) {
    int parent = 0;
    for (int i = first; i < n - 1; ++i) {
      if (i > first && !segment_free(p[i - 1], p[i])) break;
      const int id = add_node(trees_[0], p[i], parent);
      if (id < 0) return false;
      ++stats_.reused_nodes;
      parent = id;
      last_a = id;
      end_a = i;
    }
    // The whole rest of the old path is free: the robot's chain reaches the goal.
    if (end_a == n - 2 && segment_free(p[n - 2], goal_grid_)) {
      build_path(last_a, 0);
      return true;
    }
  }
  int parent = 0;
  for (int i = n - 2; i > end_a; --i) {
    if (!segment_free(p[i + 1], p[i])) break;
    const int id = add_node(trees_[1], p[i], parent);
    if (id < 0) return false;
    ++stats_.reused_nodes;
    parent = id;
  }
  return false;
}

bool GlobalPlanner::seed_and_join(int n) noexcept {
  const int first0 = trees_[0].index.size();
  const int first1 = trees_[1].index.size();
  if (seed_from_previous(n)) return true;
  // A chain's vertex that sees the other tree joins them (the goal's chain usually reaches
  // back to just behind the obstacle, where the robot's tree has grown by now).
  for (int i = 0; i < 2; ++i) {
    const int first = i == 0 ? first0 : first1;
    for (int id = first; id < trees_[i].index.size(); ++id) {
      int other = -1;
      if (try_join(trees_[1 - i], trees_[i].index.point(id), other)) {
        build_path(i == 0 ? id : other, i == 0 ? other : id);
        return true;
      }
    }
  }
  return false;
}

double GlobalPlanner::smooth_candidate() noexcept {
  const auto t0 = Clock::now();
  const auto raw =
      std::span<const GridPoint>(cand_raw_.data(), static_cast<std::size_t>(cand_raw_count_));
  std::copy(raw.begin(), raw.end(), cand_path_.begin());
  int n = smoother_.smooth(*map_, cand_path_.data(), cand_raw_count_);
  stats_.segment_checks += smoother_.segment_checks();
  // Defence in depth: the smoother only keeps checked segments, but a path that fails the
  // final check is never handed out; the raw one (checked edge by edge) is used instead.
  for (int i = 1; i < n; ++i) {
    if (!segment_free(cand_path_[static_cast<std::size_t>(i - 1)],
                      cand_path_[static_cast<std::size_t>(i)])) {
      std::copy(raw.begin(), raw.end(), cand_path_.begin());
      n = cand_raw_count_;
      break;
    }
  }
  cand_path_count_ = n;
  stats_.smooth_ms += ms_since(t0);
  return polyline_length({cand_path_.data(), static_cast<std::size_t>(n)});
}

bool GlobalPlanner::try_grid_path(double& best, double& lower) noexcept {
  stats_.grid_path = 1;
  const int n = bound_.shortest_path(start_grid_, goal_grid_, cand_raw_.data(),
                                     static_cast<int>(cand_raw_.size()));
  lower = std::max(lower, bound_.search_bound());
  if (n < 2) return false;
  // Free on the static map; the overlay (a replan's obstacles) may block it.
  for (int i = 1; i < n; ++i) {
    if (!segment_free(cand_raw_[static_cast<std::size_t>(i - 1)],
                      cand_raw_[static_cast<std::size_t>(i)])) {
      return false;
    }
  }
  cand_raw_count_ = n;
  const double len = smooth_candidate();
  if (!(len < best)) return false;
  best = len;
  keep_candidate();
  stats_.grid_path = 2;
  return true;
}

void GlobalPlanner::keep_candidate() noexcept {
  // Swapping the buffers keeps every allocation where it is.
  std::swap(raw_grid_, cand_raw_);
  std::swap(path_grid_, cand_path_);
  raw_count_ = cand_raw_count_;
  path_count_ = cand_path_count_;
}

PlanStatus GlobalPlanner::search(const Termination& termination) noexcept {
  stats_.iterations = 0;
  return options_.kind == PlannerKind::kRrtConnect ? search_connect(termination)
                                                   : search_bidirectional(termination);
}

PlanStatus GlobalPlanner::solve(const FootprintMap& map, const core::Point2D& start,
                                const core::Point2D& goal, std::uint64_t seed,
                                const Termination& termination) noexcept {
  started_ = Clock::now();
  stats_ = PlanStats{};
  const int reuse = prev_count_;  // set by replan() for this call only
  prev_count_ = 0;
  seed_count_ = 0;
  raw_count_ = 0;
  path_count_ = 0;
  informed_cells_ = 0.0;
  for (auto& t : trees_) t.index.clear();
  pool_full_ = false;
  if (!map.ready() || !(map.geometry() == geometry_)) return PlanStatus::kNoMap;

  stats_.start_validity = map.classify(start);
  stats_.goal_validity = map.classify(goal);
  if (stats_.start_validity != PointValidity::kFree) return PlanStatus::kInvalidStart;
  if (stats_.goal_validity != PointValidity::kFree) return PlanStatus::kInvalidGoal;

  map_ = &map;
  const GridPoint s = map.to_grid(start);
  const GridPoint g = map.to_grid(goal);
  start_grid_ = s;
  goal_grid_ = g;
  reset_trees(s, g);

  const std::int32_t comp = map.component(s);
  if (comp != map.component(g)) {
    stats_.solve_ms = ms_since(started_);
    return PlanStatus::kUnreachable;
  }
  double best = 0.0;
  if (segment_free(s, g)) {
    stats_.direct = true;
    cand_raw_[0] = s;
    cand_raw_[1] = g;
    cand_raw_count_ = 2;
    stats_.solve_ms = ms_since(started_);
    best = smooth_candidate();
    keep_candidate();
  } else {
    const std::int64_t seed_after = std::max(0, options_.replan_seed_after_iterations);
    if (reuse >= 2 && seed_after == 0) {
      stats_.seeded_after_iterations = 0;
      if (seed_from_previous(reuse)) {
        // The old path is free again from the robot on (the obstacle left it).
        stats_.solve_ms = ms_since(started_);
        best = smooth_candidate();
        keep_candidate();
        return finish(map, start, goal, best);
      }
    } else if (reuse >= 2) {
      seed_count_ = reuse;  // search() adds the chains after seed_after iterations
      seed_at_ = seed_after;
    }
    sample_cells_ = map.component_cells(comp);
    // Narrow-passage samples are part of VSS-RRT; the baselines sample as in the paper.
    narrow_cells_ = options_.kind == PlannerKind::kVssRrt ? map.narrow_cells()
                                                          : std::span<const std::int32_t>{};
    sample_component_ = comp;
    rng_.reseed(seed);
    const PlanStatus status = search(termination);
    seed_count_ = 0;  // the refinement rounds search from scratch
    stats_.iterations_first = stats_.iterations;
    stats_.start_tree_nodes = trees_[0].index.size();
    stats_.goal_tree_nodes = trees_[1].index.size();
    stats_.solve_ms = ms_since(started_);
    if (status != PlanStatus::kOk) return status;
    best = smooth_candidate();
    keep_candidate();
    // Refinement: more searches, sampling only where a shorter path could pass (the ellipse
    // with foci start and goal and the best length as major axis), each kept when it smooths
    // shorter. Runs only while the best may be more than refine_target_ratio times the optimum
    // (against the lower bound), until the rounds or the termination condition run out.
    const double straight = distance(s, g);
    const double ratio = options_.refine_target_ratio;
    // A replan to the same goal refines less: the robot is waiting for it (latency first).
    const int rounds = reuse >= 2 ? options_.replan_refine_rounds : options_.refine_rounds;
    const bool bounded = bound_.matches(map);
    double lower = bounded ? bound_.lower_bound(s, g) : straight;
    if (options_.crossing_bound && ratio > 0.0 && rounds > 0 && best > ratio * lower) {
      // Round the obstacle on the straight line (exact, a few short walks on this map).
      lower = std::max(lower, crossing_bound(map, s, g, best / ratio));
      ++stats_.bound_tests;
    }
    if (bounded && ratio > 0.0 && rounds > 0 && best > ratio * lower) {
      // Neither can vouch for this path: search for a tighter bound, only as far as needed
      // to vouch for it (bounded), before paying for refinement.
      lower = std::max(lower, bound_.tighten(s, g, best / ratio));
      ++stats_.bound_tests;
      // Still not vouched for: the grid's shortest path (the same A*, resumed to the goal)
      // shows the optimum's side of every obstacle, where RRT rounds may keep missing it.
      PlanStatus why = PlanStatus::kTimeout;
      if (options_.refine_grid_path && best > ratio * lower &&
          !out_of_budget(termination, 0, why)) {
        (void)try_grid_path(best, lower);
      }
      stats_.bound_expansions = bound_.expansions();
    }
    stats_.lower_bound_m = lower * geometry_.resolution_m;
    const double target =
        ratio > 0.0 ? std::max(1.001 * straight, ratio * lower) : 1.001 * straight;
    const std::int64_t first_iterations = stats_.iterations;
    std::int64_t total_iterations = first_iterations;
    for (int round = 1; round <= rounds; ++round) {
      PlanStatus why = PlanStatus::kTimeout;
      if (best <= target || out_of_budget(termination, 0, why)) break;
      reset_trees(s, g);
      rng_.reseed(seed + std::uint64_t{0x9E3779B97F4A7C15} * static_cast<std::uint64_t>(round));
      informed_cells_ =
          options_.refine_ellipse_slack > 0.0 ? best * options_.refine_ellipse_slack : 0.0;
      // A round may take a few times the first search's iterations: beyond that a shorter
      // path is unlikely and the budget is better left to the caller.
      Termination round_term = termination;
      round_term.max_iterations =
          std::min(termination.max_iterations, std::max<std::int64_t>(64, 4 * first_iterations));
      const PlanStatus r = search(round_term);
      total_iterations += stats_.iterations;
      ++stats_.refine_rounds;
      if (r == PlanStatus::kCancelled) break;
      if (r != PlanStatus::kOk) continue;  // this round ran out: try another seed
      const double len = smooth_candidate();
      if (len < best) {
        best = len;
        keep_candidate();
        ++stats_.refine_improvements;
      }
    }
    informed_cells_ = 0.0;
    stats_.iterations = total_iterations;
  }

  return finish(map, start, goal, best);
}

PlanStatus GlobalPlanner::finish(const FootprintMap& map, const core::Point2D& start,
                                 const core::Point2D& goal, double best) noexcept {
  const double res = geometry_.resolution_m;
  stats_.raw_points = raw_count_;
  stats_.raw_length_m =
      polyline_length({raw_grid_.data(), static_cast<std::size_t>(raw_count_)}) * res;
  for (int i = 0; i < raw_count_; ++i) {
    raw_world_[static_cast<std::size_t>(i)] = map.to_world(raw_grid_[static_cast<std::size_t>(i)]);
  }
  // The end points are the caller's, exactly (not their round trip through grid units).
  raw_world_[0] = start;
  raw_world_[static_cast<std::size_t>(raw_count_ - 1)] = goal;
  for (int i = 0; i < path_count_; ++i) {
    path_world_[static_cast<std::size_t>(i)] =
        map.to_world(path_grid_[static_cast<std::size_t>(i)]);
  }
  path_world_[0] = start;
  path_world_[static_cast<std::size_t>(path_count_ - 1)] = goal;
  stats_.smoothed_points = path_count_;
  stats_.smoothed_length_m = best * res;
  return PlanStatus::kOk;
}

PlanStatus GlobalPlanner::replan(FootprintMap& map, const core::Point2D& start,
                                 const core::Point2D& goal,
                                 std::span<const core::Point2D> obstacle_points_m,
                                 std::uint64_t seed, const Termination& termination) noexcept {
  const auto t0 = Clock::now();
  map.set_overlay(obstacle_points_m);
  const double overlay_ms = ms_since(t0);
  const PlanStatus s = replan(std::as_const(map), start, goal, seed, termination);
  stats_.overlay_ms = overlay_ms;
  return s;
}

PlanStatus GlobalPlanner::replan(const FootprintMap& map, const core::Point2D& start,
                                 const core::Point2D& goal, std::uint64_t seed,
                                 const Termination& termination) noexcept {
  // The last path, kept for this call when it went to the same goal (solve() clears it).
  prev_count_ = 0;
  if (options_.replan_reuse_path && path_count_ >= 2 && map.ready() &&
      map.geometry() == geometry_ &&
      distance(path_grid_[static_cast<std::size_t>(path_count_ - 1)], map.to_grid(goal)) < 1e-6) {
    std::copy(path_grid_.begin(), path_grid_.begin() + path_count_, prev_path_.begin());
    prev_count_ = path_count_;
  }
  return solve(map, start, goal, seed, termination);
}

}  // namespace incline::core::planning
