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
// Not real-time safe as a whole (it records statistics in growing vectors), though the planner
// itself does not allocate per query.

#include <cstdint>
#include <memory>
#include <vector>

#include "core/controller/channels.h"
#include "core/controller/options.h"
#include "core/planning/footprint_map.h"
#include "core/planning/global_planner.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core::controller {

/// One answered request, for the run report and the picture.
struct PlanRecord {
  std::uint32_t request_id = 0;
  std::uint32_t path_id = 0;
  bool replan = false;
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
  bool start_snapped = false;
  bool goal_snapped = false;  ///< planned to a free cell near the goal (goal_snap_fraction)
  std::vector<Point2D> path;
  /// The two trees (start tree, goal tree) as segments child → parent, world frame. Kept for
  /// the first max_tree_records plans only.
  std::vector<std::pair<Point2D, Point2D>> tree_segments[2];
};

struct PlanWorkerOptions {
  std::size_t max_tree_records = 16;
};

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
  /// Moves `p` to the nearest cell where the planning footprint fits, within radius_m. False
  /// (and `p` unchanged) when there is none.
  bool snap_to_free(Point2D& p, double radius_m) const noexcept;

  ControllerOptions o_;
  PlanWorkerOptions w_;
  Channels& ch_;
  planning::FootprintMap map_;
  std::unique_ptr<planning::GlobalPlanner> planner_;
  std::unique_ptr<PlanRequestMsg> msg_;
  bool overlay_set_ = false;
  std::uint32_t next_path_id_ = 1;
  std::uint64_t results_dropped_ = 0;
  std::vector<PlanRecord> records_;
};

}  // namespace incline::core::controller
