#include "core/controller/plan_worker.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <ctime>
#include <limits>

namespace incline::core::controller {
namespace {

double thread_cpu_ms() noexcept {
  timespec ts{};
  (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) * 1e3 + static_cast<double>(ts.tv_nsec) * 1e-6;
}

navigator::PlanStatus to_nav(planning::PlanStatus s) noexcept {
  switch (s) {
    case planning::PlanStatus::kOk:
      return navigator::PlanStatus::kOk;
    case planning::PlanStatus::kInvalidStart:
      return navigator::PlanStatus::kInvalidStart;
    case planning::PlanStatus::kInvalidGoal:
      return navigator::PlanStatus::kInvalidGoal;
    case planning::PlanStatus::kUnreachable:
      return navigator::PlanStatus::kUnreachable;
    case planning::PlanStatus::kTimeout:
    case planning::PlanStatus::kNodeLimit:
    case planning::PlanStatus::kCancelled:
    case planning::PlanStatus::kNoMap:
      return navigator::PlanStatus::kTimeout;
  }
  return navigator::PlanStatus::kTimeout;
}

std::uint64_t mix(std::uint64_t seed, std::uint32_t id) noexcept {
  std::uint64_t z = seed + 0x9E3779B97F4A7C15ULL * (static_cast<std::uint64_t>(id) + 1);
  z = (z ^ (z >> 30)) * 0xBF58476D1CE4E5B9ULL;
  z = (z ^ (z >> 27)) * 0x94D049BB133111EBULL;
  return z ^ (z >> 31);
}

}  // namespace

const char* to_string(ImproveVerdict v) noexcept {
  switch (v) {
    case ImproveVerdict::kNone:
      return "none";
    case ImproveVerdict::kTaken:
      return "taken";
    case ImproveVerdict::kNotShorter:
      return "not_shorter";
    case ImproveVerdict::kNotFound:
      return "not_found";
    case ImproveVerdict::kPreempted:
      return "preempted";
    case ImproveVerdict::kDeferred:
      return "deferred";
    case ImproveVerdict::kStalePath:
      return "stale_path";
    case ImproveVerdict::kNotBlocked:
      return "not_blocked";
    case ImproveVerdict::kTooLong:
      return "too_long";
  }
  return "unknown";
}

PlanWorker::PlanWorker(const ControllerOptions& options, const maps::OccupancyGrid&,
                       Channels& channels, const PlanWorkerOptions& worker)
    : o_(options), w_(worker), ch_(channels), map_(options.footprint) {
  current_path_.reserve(kMaxPathPoints);
  overlay_.reserve(kMaxObstaclePoints +
                   kMaxRequestMovers * planning::max_mover_way_points(worker.reroute.way));
}

PlanWorkerOptions plan_worker_options(const service::Config& config) {
  PlanWorkerOptions w;
  w.improve.min_gain_m = config.navigator.improve_min_gain_m;
  w.improve.min_gain_fraction = config.navigator.improve_min_gain_fraction;
  w.improve.defer_radius_m = config.navigator.improve_defer_radius_m;
  const auto& n = config.navigator;
  w.reroute.way.horizon_s = n.reroute_horizon_s;
  w.reroute.way.time_margin_s = n.reroute_time_margin_s;
  w.reroute.way.robot_radius_m = config.robot.footprint_radius_m;
  w.reroute.way.cruise_speed_mps = config.limits.max_speed_mps;
  w.reroute.way.accel_mps2 = config.limits.max_accel_mps2;
  w.reroute.max_detour_m = n.reroute_max_detour_m;
  return w;
}

Expected<std::unique_ptr<PlanWorker>> PlanWorker::create(const ControllerOptions& options,
                                                         const maps::OccupancyGrid& traversable,
                                                         Channels& channels,
                                                         const PlanWorkerOptions& worker) {
  if (auto v = planning::validate(worker.reroute.way); !v) return Error{v.error()};
  std::unique_ptr<PlanWorker> w(new PlanWorker(options, traversable, channels, worker));
  const auto s = w->map_.set_map(traversable);
  if (s != planning::MapStatus::kOk) {
    return Error{std::string("traversable map unusable for planning: ") + planning::to_string(s)};
  }
  if (!std::isfinite(worker.improve.min_gain_m) || worker.improve.min_gain_m < 0.0 ||
      !std::isfinite(worker.improve.min_gain_fraction) || worker.improve.min_gain_fraction < 0.0 ||
      worker.improve.min_gain_fraction >= 1.0 || !std::isfinite(worker.improve.defer_radius_m) ||
      worker.improve.defer_radius_m < 0.0) {
    return Error{
        std::string("plan worker: improve.min_gain_m and defer_radius_m must be >= 0, "
                    "min_gain_fraction in [0, 1)")};
  }
  for (auto& p : w->planners_) {
    p = std::make_unique<planning::GlobalPlanner>(options.planner, traversable.geometry());
    // The landmark bound once per static map: without it refinement tests paths against the
    // straight line and refines round every table (overlays keep the bound valid).
    (void)p->prepare(w->map_);
  }
  w->msg_ = std::make_unique<PlanRequestMsg>();
  return w;
}

bool PlanWorker::poll() {
  if (!ch_.plan_requests.try_pop(*msg_)) return false;
  answer(*msg_);
  return true;
}

int PlanWorker::run_pending() {
  int n = 0;
  while (poll()) ++n;
  return n;
}

bool PlanWorker::snap_to_free(Point2D& p, double radius_m) const noexcept {
  const auto& g = map_.geometry();
  const auto c = g.world_to_cell(p.x_m, p.y_m);
  const int r = static_cast<int>(std::ceil(radius_m / g.resolution_m)) + 1;
  double best = radius_m * radius_m;  // exact distance from p to the cell centre
  bool found = false;
  Point2D out = p;
  for (int dy = -r; dy <= r; ++dy) {
    for (int dx = -r; dx <= r; ++dx) {
      if (!map_.cell_free(c.x + dx, c.y + dy)) continue;
      double wx = 0.0;
      double wy = 0.0;
      g.cell_to_world({c.x + dx, c.y + dy}, wx, wy);
      const double d2 = (wx - p.x_m) * (wx - p.x_m) + (wy - p.y_m) * (wy - p.y_m);
      if (d2 > best) continue;
      best = d2;
      out = {wx, wy};
      found = true;
    }
  }
  if (found) p = out;
  return found;
}

double PlanWorker::lay_overlay(std::span<const Point2D> points) {
  const auto t0 = std::chrono::steady_clock::now();
  map_.set_overlay(points);
  overlay_set_ = !points.empty();
  return std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
}

double PlanWorker::apply_obstacles(const PlanRequestMsg& msg) {
  if (msg.request.use_local_obstacles) {
    return lay_overlay(std::span<const Point2D>(msg.obstacles.data(), msg.obstacle_count));
  }
  if (!overlay_set_) return 0.0;
  return lay_overlay({});
}

std::span<const Point2D> PlanWorker::reroute_overlay(const PlanRequestMsg& msg, PlanRecord& rec) {
  // The costmap's points, then the ways' marks after them (no allocation: reserved).
  overlay_.assign(msg.obstacles.begin(), msg.obstacles.begin() + msg.obstacle_count);
  const std::size_t used = overlay_.size();
  overlay_.resize(overlay_.capacity());
  const std::size_t marks = planning::mover_way_points(
      w_.reroute.way, {msg.request.start.x_m, msg.request.start.y_m}, msg.robot_speed_mps,
      std::span<const planning::MovingObstacle>(
          msg.movers.data(), std::min<std::size_t>(msg.mover_count, kMaxRequestMovers)),
      std::span<Point2D>(overlay_).subspan(used));
  overlay_.resize(used + marks);
  rec.way_points = static_cast<std::uint32_t>(marks);
  return overlay_;
}

PlanWorker::PathPoint PlanWorker::nearest_on_current_path(const Point2D& p) const noexcept {
  // Over all segments (a path of two points or more).
  PathPoint best;
  double best_d2 = std::numeric_limits<double>::infinity();
  for (std::size_t i = 0; i + 1 < current_path_.size(); ++i) {
    const Point2D& a = current_path_[i];
    const Point2D& b = current_path_[i + 1];
    const double dx = b.x_m - a.x_m;
    const double dy = b.y_m - a.y_m;
    const double l2 = dx * dx + dy * dy;
    const double t =
        l2 > 0.0 ? std::clamp(((p.x_m - a.x_m) * dx + (p.y_m - a.y_m) * dy) / l2, 0.0, 1.0) : 0.0;
    const double qx = a.x_m + t * dx - p.x_m;
    const double qy = a.y_m + t * dy - p.y_m;
    const double d2 = qx * qx + qy * qy;
    if (d2 < best_d2) {
      best_d2 = d2;
      best = {i, t, std::sqrt(d2), {a.x_m + t * dx, a.y_m + t * dy}};
    }
  }
  return best;
}

bool PlanWorker::current_path_blocked(const Point2D& p) const noexcept {
  if (current_path_.size() < 2) return false;
  const PathPoint near = nearest_on_current_path(p);
  Point2D from = near.point;
  for (std::size_t i = near.segment + 1; i < current_path_.size(); ++i) {
    if (!map_.segment_free(map_.to_grid(from), map_.to_grid(current_path_[i]))) return true;
    from = current_path_[i];
  }
  return false;
}

double PlanWorker::remaining_length(const Point2D& p) const noexcept {
  const std::size_t n = current_path_.size();
  if (n == 0) return 0.0;
  if (n == 1) return std::hypot(p.x_m - current_path_[0].x_m, p.y_m - current_path_[0].y_m);
  // The nearest point over all segments, then the way along the path from it to the goal.
  const PathPoint near = nearest_on_current_path(p);
  const Point2D& a = current_path_[near.segment];
  const Point2D& b = current_path_[near.segment + 1];
  double len = near.distance_m + (1.0 - near.t) * std::hypot(b.x_m - a.x_m, b.y_m - a.y_m);
  for (std::size_t i = near.segment + 1; i + 1 < n; ++i) {
    len += std::hypot(current_path_[i + 1].x_m - current_path_[i].x_m,
                      current_path_[i + 1].y_m - current_path_[i].y_m);
  }
  return len;
}

std::uint32_t PlanWorker::publish(std::uint32_t request_id, const Point2D* lead,
                                  std::span<const Point2D> path, PlanRecord& rec) {
  PathMsg& out = ch_.path.write_buffer();
  out.path_id = next_path_id_++;
  out.request_id = request_id;
  out.count = 0;
  if (lead != nullptr && out.count < kMaxPathPoints) out.points[out.count++] = *lead;
  for (const auto& p : path) {
    if (out.count >= kMaxPathPoints) break;
    out.points[out.count++] = p;
  }
  current_path_.assign(out.points.begin(), out.points.begin() + out.count);
  current_path_id_ = out.path_id;
  rec.path = current_path_;
  rec.path_id = out.path_id;
  ch_.path.publish();
  return rec.path_id;
}

void PlanWorker::snap_ends(const navigator::PlanRequest& req, Point2D& start, Point2D& goal,
                           PlanRecord& rec) const noexcept {
  const auto cls = map_.classify(start);
  if (cls == planning::PointValidity::kTooClose || cls == planning::PointValidity::kOccupied) {
    rec.start_snapped = snap_to_free(start, o_.start_snap_radius_m);
  }
  if (map_.classify(goal) == planning::PointValidity::kTooClose) {
    rec.goal_snapped = snap_to_free(goal, o_.goal_snap_fraction * req.goal_tolerance_xy_m);
  }
}

void PlanWorker::record_search(const planning::PlanStats& st, PlanRecord& rec) noexcept {
  rec.solve_ms = st.solve_ms;
  rec.smooth_ms = st.smooth_ms;
  rec.iterations = st.iterations;
  rec.length_m = st.smoothed_length_m;
  rec.raw_length_m = st.raw_length_m;
}

void PlanWorker::improve(const PlanRequestMsg& msg, Point2D start, Point2D goal, std::uint64_t seed,
                         PlanRecord& rec, navigator::PlanResult& result) {
  const auto& req = msg.request;
  rec.improve = true;
  result.status = navigator::PlanStatus::kOk;  // path_id 0: keep the current path
  // Lowered first, then the queue looked at: a request pushed before this is in the queue,
  // one pushed after raises the flag again, which cancels the search.
  ch_.plan_preempt.store(false, std::memory_order_seq_cst);
  if (ch_.plan_requests.size_approx() > 0) {
    rec.verdict = ImproveVerdict::kPreempted;
    return;
  }
  if (req.current_path_id == 0 || req.current_path_id != current_path_id_) {
    rec.verdict = ImproveVerdict::kStalePath;
    return;
  }
  rec.reroute = req.reroute;
  if (req.reroute) {
    // Does the current path cross the ways at all? Their marks alone first (the costmap's
    // view of the tables is not the static map's, and is no reason to switch).
    const std::span<const Point2D> all = reroute_overlay(msg, rec);
    rec.overlay_ms = lay_overlay(all.last(rec.way_points));
    if (rec.way_points == 0 || !current_path_blocked(start)) {
      rec.verdict = ImproveVerdict::kNotBlocked;
      return;
    }
    rec.overlay_ms += lay_overlay(all);
  } else {
    rec.overlay_ms = apply_obstacles(msg);
  }
  rec.remaining_m = remaining_length(start);
  // An obstacle point on a cell the static map has free for the footprint is a new one (a
  // person, a chair); the costmap also sees the tables and walls, which do not count. A
  // reroute is asked for because of one.
  if (w_.improve.defer_radius_m > 0.0 && !req.reroute) {
    const double r2 = w_.improve.defer_radius_m * w_.improve.defer_radius_m;
    const auto& g = map_.geometry();
    for (std::uint32_t i = 0; i < msg.obstacle_count; ++i) {
      const Point2D& q = msg.obstacles[i];
      const double d2 =
          (q.x_m - start.x_m) * (q.x_m - start.x_m) + (q.y_m - start.y_m) * (q.y_m - start.y_m);
      if (d2 > r2) continue;
      const auto c = g.world_to_cell(q.x_m, q.y_m);
      if (map_.static_cell_free(c.x, c.y)) {
        rec.verdict = ImproveVerdict::kDeferred;
        return;
      }
    }
  }
  snap_ends(req, start, goal, rec);
  planning::GlobalPlanner& planner = *planners_[1 - current_];
  planning::Termination term = o_.termination;
  term.cancel = &ch_.plan_preempt;
  // A fresh search with refinement (solve(), not replan(): no old path, refine_rounds).
  const planning::PlanStatus s = planner.solve(map_, start, goal, seed, term);
  rec.status = s;
  const auto& st = planner.stats();
  record_search(st, rec);
  // Cancelled in the first search, or during refinement (the planner then answers with the
  // best path so far): either way a request waits, and the robot no longer wants this path.
  if (s == planning::PlanStatus::kCancelled || ch_.plan_preempt.load(std::memory_order_acquire) ||
      ch_.plan_requests.size_approx() > 0) {
    rec.verdict = ImproveVerdict::kPreempted;
    return;
  }
  if (s != planning::PlanStatus::kOk) {
    rec.verdict = ImproveVerdict::kNotFound;
    return;
  }
  const Point2D lead{req.start.x_m, req.start.y_m};
  const double length =
      st.smoothed_length_m +
      (rec.start_snapped ? std::hypot(start.x_m - lead.x_m, start.y_m - lead.y_m) : 0.0);
  const double gain =
      std::max(w_.improve.min_gain_m, w_.improve.min_gain_fraction * rec.remaining_m);
  if (req.reroute && !(length <= rec.remaining_m + w_.reroute.max_detour_m)) {
    rec.verdict = ImproveVerdict::kTooLong;
    rec.length_m = length;
    return;
  }
  if (!req.reroute && !(length <= rec.remaining_m - gain)) {
    rec.verdict = ImproveVerdict::kNotShorter;
    rec.length_m = length;
    return;
  }
  rec.length_m = length;
  rec.verdict = ImproveVerdict::kTaken;
  result.path_id = publish(req.id, rec.start_snapped ? &lead : nullptr, planner.path(), rec);
  current_ = 1 - current_;  // its replans now start from the path the robot follows
}

void PlanWorker::answer(const PlanRequestMsg& msg) {
  const auto& req = msg.request;
  PlanRecord rec;
  rec.request_id = req.id;
  rec.replan = req.use_local_obstacles && !req.improve;
  rec.stamp_ns = req.stamp_ns;
  rec.obstacle_points = msg.obstacle_count;
  Point2D goal{req.goal.x_m, req.goal.y_m};
  Point2D start{req.start.x_m, req.start.y_m};
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_ms();
  const std::uint64_t seed = mix(o_.seed, req.id);
  navigator::PlanResult result;
  result.request_id = req.id;
  if (req.improve) {
    improve(msg, start, goal, seed, rec, result);
    rec.time_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    rec.cpu_ms = thread_cpu_ms() - cpu0;
    if (!ch_.plan_results.try_push(result)) ++results_dropped_;
    records_.push_back(std::move(rec));
    return;
  }
  const double overlay_ms = apply_obstacles(msg);
  snap_ends(req, start, goal, rec);
  planning::GlobalPlanner& planner = replanner();
  // A replan goes through replan() (the overlay is laid already): to the same goal it may add
  // the still-free parts of the last path to the trees (PlannerOptions::replan_reuse_path).
  planning::PlanStatus s = req.use_local_obstacles
                               ? planner.replan(map_, start, goal, seed, o_.termination)
                               : planner.solve(map_, start, goal, seed, o_.termination);
  const auto t1 = std::chrono::steady_clock::now();
  rec.status = s;
  rec.time_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  rec.cpu_ms = thread_cpu_ms() - cpu0;
  record_search(planner.stats(), rec);
  rec.overlay_ms = overlay_ms;

  result.status = to_nav(s);
  if (s == planning::PlanStatus::kOk) {
    const Point2D lead{req.start.x_m, req.start.y_m};
    result.path_id = publish(req.id, rec.start_snapped ? &lead : nullptr, planner.path(), rec);
  }
  if (records_.size() < w_.max_tree_records) {
    for (int t = 0; t < 2; ++t) {
      const auto pts = planner.tree_points(t);
      const auto par = planner.tree_parents(t);
      for (std::size_t i = 0; i < pts.size() && i < par.size(); ++i) {
        if (par[i] < 0) continue;
        rec.tree_segments[t].emplace_back(map_.to_world(pts[i]),
                                          map_.to_world(pts[static_cast<std::size_t>(par[i])]));
      }
    }
  }
  if (!ch_.plan_results.try_push(result)) ++results_dropped_;
  records_.push_back(std::move(rec));
}

}  // namespace incline::core::controller
