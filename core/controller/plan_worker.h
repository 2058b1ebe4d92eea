#pragma once
// The planning half of the map/plan thread: answers the navigator's plan requests with the
// VSS-RRT (core/planning) on the traversable map, laying the local obstacles of a replan over
// it, and hands the path to the control thread (path mailbox first, then the result through
// the result queue, so a result always finds its path).
//
// Threading rule (lockstep determinism): in real time the worker runs on the map/plan thread
// and poll() is called in a loop; in lockstep the driver calls run_pending() after every
// control cycle, before simulated time moves on, so a request is answered at the same point of
// simulated time in every run (the next cycle sees the result). Plans draw their samples from
// seed ⊕ request id, so both modes plan the same path for the same request.
//
// Anytime improvement (PlanRequest::improve, sent by the navigator while it follows a replanned
// path): the fast replan stays as it was (latency first: no refinement, the old path's chains);
// the improvement is a fresh search with refinement (PlannerOptions::refine_rounds) from the
// robot's current pose, with the obstacles the costmap sees now, to the same goal. Its path is
// handed over only when it is clearly shorter than what is left of the current path
// (ImproveOptions::min_gain_m / min_gain_fraction), and not while a new obstacle is close to the
// robot (defer_radius_m: the band is manoeuvring round it). It runs on a second planner, so the
// replanning planner keeps the path the robot follows for its next replan; when an improvement
// is taken the two swap roles. It yields to any other request: none may be queued when it
// starts, and the control thread's Channels::plan_preempt cancels it mid-search.
//
// Rerouting round a person (PlanRequest::reroute, sent while a tracked mover holds the robot
// back): the same fresh search, with the movers' ways laid over the obstacles where the robot
// would meet them (core/planning/mover_way.h). Its path is handed over when the current path
// crosses those ways and the new one is at most RerouteOptions::max_detour_m longer than the
// rest of it (a long way round is slower than waiting for the person to pass); it is not
// deferred for the person close by (that is why it was asked for).
//
// Not real-time safe as a whole (it records statistics in growing vectors), though the planner
// itself does not allocate per query.

#include <cstdint>
#include <memory>
#include <vector>

#include "core/controller/channels.h"
#include "core/controller/options.h"
#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "core/planning/mover_way.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::controller {

/// What an improvement request came to.
enum class ImproveVerdict : std::uint8_t {
  kNone,        ///< not an improvement request
  kTaken,       ///< a clearly shorter path: handed over (PlanRecord::path_id)
  kNotShorter,  ///< found, but not shorter by the margin: the current path stays
  kNotFound,    ///< the search failed (invalid start, timeout, unreachable with the obstacles)
  kPreempted,   ///< another request was queued, or came in during the search
  kDeferred,    ///< a new obstacle is within defer_radius_m of the robot: not now
  kStalePath,   ///< the request named a path this worker did not hand out last
  kNotBlocked,  ///< a reroute: the current path keeps out of the movers' ways, it stays
  kTooLong,     ///< a reroute: found, but longer than the rest by more than max_detour_m
};
[[nodiscard]] const char* to_string(ImproveVerdict v) noexcept;

/// One answered request, for the run report and the picture.
struct PlanRecord {
  std::uint32_t request_id = 0;
  std::uint32_t path_id = 0;
  bool replan = false;  ///< a replan (the robot waits for it); improvements are not replans
  bool improve = false;
  ImproveVerdict verdict = ImproveVerdict::kNone;
  double remaining_m = 0.0;   ///< improvements: what is left of the current path from the robot
  std::int64_t stamp_ns = 0;  ///< the request's control-cycle time
  planning::PlanStatus status = planning::PlanStatus::kOk;
  double time_ms = 0.0;  ///< overlay + search + smoothing, wall time on this thread
  double cpu_ms = 0.0;   ///< the same interval in this thread's CPU time (load-independent)
  double solve_ms = 0.0;
  double smooth_ms = 0.0;
  double overlay_ms = 0.0;
  std::int64_t iterations = 0;
  double length_m = 0.0;
  double raw_length_m = 0.0;
  std::uint32_t obstacle_points = 0;
  bool reroute = false;          ///< an improvement asked for round a mover
  std::uint32_t way_points = 0;  ///< the movers' way marks laid with the obstacles
  bool start_snapped = false;
  bool goal_snapped = false;  ///< planned to a free cell near the goal (goal_snap_fraction)
  std::vector<Point2D> path;
  /// The two trees (start tree, goal tree) as segments child → parent, world frame. Kept for
  /// the first max_tree_records plans only.
  std::vector<std::pair<Point2D, Point2D>> tree_segments[2];
};

struct ImproveOptions {
  /// A path is taken only when it is shorter than the rest of the current one by at least the
  /// larger of these (hysteresis: a path a few centimetres shorter is not worth a switch).
  double min_gain_m = 0.5;
  double min_gain_fraction = 0.05;
  /// No switch while an obstacle the static map does not have (a person) is this close to
  /// the robot: the band is manoeuvring round it. 0: never deferred.
  double defer_radius_m = 0.8;
};

struct RerouteOptions {
  planning::MoverWayOptions way{};
  /// A reroute is taken only when at most this much longer than what is left of the path.
  double max_detour_m = 1.5;
};

struct PlanWorkerOptions {
  std::size_t max_tree_records = 16;
  ImproveOptions improve{};
  RerouteOptions reroute{};
};

/// The worker's options from the configuration (navigator.improve_min_gain_m,
/// improve_min_gain_fraction, improve_defer_radius_m, reroute_*; the way's robot from
/// robot.footprint_radius_m and limits.max_speed_mps / max_accel_mps2). Not real-time safe.
[[nodiscard]] PlanWorkerOptions plan_worker_options(const service::Config& config);

class PlanWorker {
 public:
  /// Builds the configuration space of `traversable` (distance field, components). Not
  /// real-time safe. Errors name the problem with the map.
  static Expected<std::unique_ptr<PlanWorker>> create(const ControllerOptions& options,
                                                      const maps::OccupancyGrid& traversable,
                                                      Channels& channels,
                                                      const PlanWorkerOptions& worker = {});

  /// Answers at most one pending request. True when it did.
  bool poll();
  /// Answers every pending request (lockstep).
  int run_pending();

  [[nodiscard]] const std::vector<PlanRecord>& records() const noexcept { return records_; }
  [[nodiscard]] const planning::FootprintMap& footprint_map() const noexcept { return map_; }
  [[nodiscard]] std::uint64_t unanswered() const noexcept { return results_dropped_; }

 private:
  PlanWorker(const ControllerOptions& options, const maps::OccupancyGrid& traversable,
             Channels& channels, const PlanWorkerOptions& worker);
  void answer(const PlanRequestMsg& msg);
  /// An improvement request: fills `rec`, publishes a path when one is taken.
  void improve(const PlanRequestMsg& msg, Point2D start, Point2D goal, std::uint64_t seed,
               PlanRecord& rec, navigator::PlanResult& result);
  /// Lays the request's obstacles (replans, improvements) or clears them (first plans).
  double apply_obstacles(const PlanRequestMsg& msg);
  /// Lays `points` over the static map (none: the static map alone); the time it took, ms.
  double lay_overlay(std::span<const Point2D> points);
  /// A reroute's overlay, built in overlay_: the costmap's points, then the movers' way marks
  /// (their number in rec.way_points: the span's last ones).
  std::span<const Point2D> reroute_overlay(const PlanRequestMsg& msg, PlanRecord& rec);
  /// Whether the current path, from the point on it nearest to `p` on, touches a blocked
  /// cell of the map as it is now (the overlay laid).
  [[nodiscard]] bool current_path_blocked(const Point2D& p) const noexcept;
  /// The point of the current path (two points or more) nearest to `p`.
  struct PathPoint {
    std::size_t segment = 0;  ///< from current_path_[segment] ...
    double t = 0.0;           ///< ... this fraction of the way to the next point
    double distance_m = 0.0;  ///< from `p`
    Point2D point;
  };
  [[nodiscard]] PathPoint nearest_on_current_path(const Point2D& p) const noexcept;
  /// The current path's length from the point on it nearest to `p` (plus the way there).
  [[nodiscard]] double remaining_length(const Point2D& p) const noexcept;
  /// Publishes `path` (after `lead` when given) in the path mailbox; returns its id.
  std::uint32_t publish(std::uint32_t request_id, const Point2D* lead,
                        std::span<const Point2D> path, PlanRecord& rec);
  [[nodiscard]] planning::GlobalPlanner& replanner() noexcept { return *planners_[current_]; }
  /// Moves a start in or too close to an obstacle, and a goal too close to one, to the nearest
  /// cell where the planning footprint fits (start_snap_radius_m, goal_snap_fraction of the
  /// goal's tolerance); records what moved.
  void snap_ends(const navigator::PlanRequest& req, Point2D& start, Point2D& goal,
                 PlanRecord& rec) const noexcept;
  /// The search's figures from the planner's statistics.
  static void record_search(const planning::PlanStats& st, PlanRecord& rec) noexcept;
  /// Moves `p` to the nearest cell where the planning footprint fits, within radius_m. False
  /// (and `p` unchanged) when there is none.
  bool snap_to_free(Point2D& p, double radius_m) const noexcept;

  ControllerOptions o_;
  PlanWorkerOptions w_;
  Channels& ch_;
  planning::FootprintMap map_;
  // Two planners with the same options: planners_[current_] made the path the robot follows
  // (its replans reuse that path), the other answers improvements; a taken improvement swaps.
  std::unique_ptr<planning::GlobalPlanner> planners_[2];
  int current_ = 0;
  std::vector<Point2D> current_path_;  // the last path handed out (kMaxPathPoints reserved)
  std::uint32_t current_path_id_ = 0;
  std::unique_ptr<PlanRequestMsg> msg_;
  std::vector<Point2D> overlay_;  // a reroute's obstacles and way marks (capacity reserved)
  bool overlay_set_ = false;
  std::uint32_t next_path_id_ = 1;
  std::uint64_t results_dropped_ = 0;
  std::vector<PlanRecord> records_;
};

}  // namespace incline::core::controller
