#include "core/controller/plan_worker.h"

#include <chrono>
#include <cmath>
#include <ctime>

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

PlanWorker::PlanWorker(const ControllerOptions& options, const maps::OccupancyGrid&,
                       Channels& channels, const PlanWorkerOptions& worker)
    : o_(options), w_(worker), ch_(channels), map_(options.footprint) {}

Expected<std::unique_ptr<PlanWorker>> PlanWorker::create(const ControllerOptions& options,
                                                         const maps::OccupancyGrid& traversable,
                                                         Channels& channels,
                                                         const PlanWorkerOptions& worker) {
  std::unique_ptr<PlanWorker> w(new PlanWorker(options, traversable, channels, worker));
  const auto s = w->map_.set_map(traversable);
  if (s != planning::MapStatus::kOk) {
    return Error{std::string("traversable map unusable for planning: ") + planning::to_string(s)};
  }
  w->planner_ = std::make_unique<planning::GlobalPlanner>(options.planner, traversable.geometry());
  // The landmark bound once per static map: without it refinement tests paths against the
  // straight line and refines round every table (overlays keep the bound valid).
  (void)w->planner_->prepare(w->map_);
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

void PlanWorker::answer(const PlanRequestMsg& msg) {
  const auto& req = msg.request;
  PlanRecord rec;
  rec.request_id = req.id;
  rec.replan = req.use_local_obstacles;
  rec.stamp_ns = req.stamp_ns;
  rec.obstacle_points = msg.obstacle_count;
  Point2D goal{req.goal.x_m, req.goal.y_m};
  Point2D start{req.start.x_m, req.start.y_m};
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = thread_cpu_ms();
  double overlay_ms = 0.0;
  if (req.use_local_obstacles) {
    map_.set_overlay(std::span<const Point2D>(msg.obstacles.data(), msg.obstacle_count));
    overlay_set_ = msg.obstacle_count > 0;
    overlay_ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
  } else if (overlay_set_) {
    map_.clear_overlay();
    overlay_set_ = false;
  }
  const std::uint64_t seed = mix(o_.seed, req.id);
  const auto cls = map_.classify(start);
  if (cls == planning::PointValidity::kTooClose || cls == planning::PointValidity::kOccupied) {
    rec.start_snapped = snap_to_free(start, o_.start_snap_radius_m);
  }
  if (map_.classify(goal) == planning::PointValidity::kTooClose) {
    rec.goal_snapped = snap_to_free(goal, o_.goal_snap_fraction * req.goal_tolerance_xy_m);
  }
  // A replan goes through replan() (the overlay is laid already): to the same goal it may add
  // the still-free parts of the last path to the trees (PlannerOptions::replan_reuse_path).
  planning::PlanStatus s = req.use_local_obstacles
                               ? planner_->replan(map_, start, goal, seed, o_.termination)
                               : planner_->solve(map_, start, goal, seed, o_.termination);
  const auto t1 = std::chrono::steady_clock::now();
  rec.status = s;
  rec.time_ms = std::chrono::duration<double, std::milli>(t1 - t0).count();
  rec.cpu_ms = thread_cpu_ms() - cpu0;
  const auto& st = planner_->stats();
  rec.solve_ms = st.solve_ms;
  rec.smooth_ms = st.smooth_ms;
  rec.overlay_ms = overlay_ms;
  rec.iterations = st.iterations;
  rec.length_m = st.smoothed_length_m;
  rec.raw_length_m = st.raw_length_m;

  navigator::PlanResult result;
  result.request_id = req.id;
  result.status = to_nav(s);
  if (s == planning::PlanStatus::kOk) {
    const auto path = planner_->path();
    PathMsg& out = ch_.path.write_buffer();
    out.path_id = next_path_id_++;
    out.request_id = req.id;
    out.count = 0;
    if (rec.start_snapped && out.count < kMaxPathPoints) {
      out.points[out.count++] = {req.start.x_m, req.start.y_m};
    }
    for (const auto& p : path) {
      if (out.count >= kMaxPathPoints) break;
      out.points[out.count++] = p;
    }
    rec.path.assign(out.points.begin(), out.points.begin() + out.count);
    rec.path_id = out.path_id;
    result.path_id = out.path_id;
    ch_.path.publish();
  }
  if (records_.size() < w_.max_tree_records) {
    for (int t = 0; t < 2; ++t) {
      const auto pts = planner_->tree_points(t);
      const auto par = planner_->tree_parents(t);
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
