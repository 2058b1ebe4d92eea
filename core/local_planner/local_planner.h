#pragma once
// The local planner of the control loop: an elastic band on the local costmap and the
// velocity controller that drives along it, with the decisions the navigator needs —
// stop when the band breaks, ask for a new global path when the path is blocked. Inside the
// goal region the robot only brakes and turns in place to the goal heading: the band is then
// held (ElasticBand::hold()) and asks of the robot's own bubble only the distance it still
// rolls — not the margin it would need to drive on, which a tight goal and the localization's
// jitter would otherwise break, stopping the final turn and asking for new paths over and
// over. An obstacle inside the footprint still breaks it. One call per control cycle;
// everything is sized by init() and step() is real-time safe.
//
//   LocalPlanner lp;  lp.init(options);                       // start-up
//   lp.set_plan(path, goal_yaw, robot, clearance);             // when a global path arrives
//   auto out = lp.step(robot, velocity, clearance, pitch, dt); // every cycle
//   send(out.cmd); if (out.replan_requested) ask_for_a_path();

#include <array>
#include <optional>
#include <span>

#include "core/common/expected.h"
#include "core/common/pose2d.h"
#include "core/local_planner/band_controller.h"
#include "core/local_planner/clearance.h"
#include "core/local_planner/elastic_band.h"
#include "core/local_planner/free_way.h"
#include "core/local_planner/keep_clear.h"
#include "core/local_planner/mover_clearance.h"
#include "core/local_planner/obstacle_tracker.h"

namespace incline::core {

struct LocalPlannerOptions {
  ElasticBandOptions band;
  BandControllerOptions control;
  /// Its robot_radius_m, accel_mps2 and decel_mps2 are taken from `band` and `control` by
  /// init() (one footprint, one set of limits).
  KeepClearOptions keep_clear;
  /// The movers the keep-clear filter watches on the path ahead (observe_scan()).
  ObstacleTrackerOptions tracker;
  /// The band keeps out of the way each tracked mover walks in the next this many seconds
  /// (mover_clearance.h): it does not bend into a crossing person's way. 0: the band sees the
  /// movers only as the costmap does, where they are.
  double band_mover_sweep_s = 1.0;
  /// ... only from where the mover is keep_clear.mover_time_margin_s before the robot could
  /// first reach each point (mover_clearance.h): not where the person has walked past by then,
  /// which is where a path round behind them crosses. false: the whole way everywhere.
  bool band_mover_sweep_arrival = true;
};

enum class LocalPlannerStatus {
  kIdle,            ///< no plan
  kTurningInPlace,  ///< at the start of the plan, or where the band turns sharply
  kFollowing,
  kTurningAtGoal,
  kGoalReached,
  kPathBlocked,  ///< an obstacle sits on the global path ahead: driving on to the band's
                 ///< end and asking for a new path
  kBandBroken,   ///< the band cannot be kept collision-free: stopping, new path needed
  kInvalidPlan,  ///< the path given was empty, too long or not finite
};

struct LocalPlannerOutput {
  VelocityCommand cmd;
  LocalPlannerStatus status = LocalPlannerStatus::kIdle;
  bool replan_requested = false;
  BandStatus band = BandStatus::kNoPath;
  int bubbles = 0;
  double clearance_m = 0.0;  ///< free radius around the robot (its bubble)
  double heading_error_rad = 0.0;
  double speed_limit_mps = 0.0;
};

class LocalPlanner {
 public:
  /// Sizes the band. Not real-time safe. Errors name the bad option.
  Expected<void> init(const LocalPlannerOptions& options);

  /// A new global path (copied) ending at the goal, with an optional goal heading. Real-time
  /// safe. Returns the band's status for it.
  BandStatus set_plan(std::span<const Point2D> path, std::optional<double> goal_yaw_rad,
                      const Pose2D& robot, const ClearanceMap& clearance) noexcept;
  /// Drops the plan: the next steps decelerate to a stop. Real-time safe.
  void clear() noexcept;

  /// One control cycle. Real-time safe.
  LocalPlannerOutput step(const Pose2D& robot, const VelocityCommand& current,
                          const ClearanceMap& clearance, double pitch_rad, double dt_s) noexcept;

  /// The moving-obstacle filter (keep_clear.h) on whatever command the robot is about to
  /// send (the band's, or a stop while the navigator replans); it watches the band ahead
  /// while there is a plan, and the tracked `movers` on it. Real-time safe.
  KeepClearOutput keep_clear(double now_s, const Pose2D& robot, const VelocityCommand& requested,
                             const VelocityCommand& current, const ClearanceMap& clearance,
                             double dt_s) noexcept {
    return keep_clear_.step(now_s, robot, requested, current, clearance, dt_s,
                            has_plan_ ? band_.bubbles() : std::span<const Bubble>{},
                            std::span<const TrackedObstacle>(movers_.data(), mover_count_),
                            tracker_.tracks());
  }
  /// A new laser scan for the mover tracker, from a laser at `laser_in_map` at `t_s` (the
  /// clock of keep_clear()'s now_s). Real-time safe.
  void observe_scan(const LaserScan& scan, const Pose2D& laser_in_map, double t_s) noexcept {
    (void)tracker_.update(scan, laser_in_map, t_s);
    mover_count_ = tracker_.movers(movers_);
  }
  /// Forgets the filter's history and the tracks (after a relocalization the gap and the
  /// positions jump). Real-time safe.
  void reset_keep_clear() noexcept {
    keep_clear_.reset();
    tracker_.reset();
    mover_count_ = 0;
  }
  [[nodiscard]] const ObstacleTracker& tracker() const noexcept { return tracker_; }
  /// The moving tracks keep_clear() watches (as of the last scan). Real-time safe.
  [[nodiscard]] std::size_t mover_count() const noexcept { return mover_count_; }
  [[nodiscard]] std::span<const TrackedObstacle> movers() const noexcept {
    return {movers_.data(), mover_count_};
  }

  [[nodiscard]] const ElasticBand& band() const noexcept { return band_; }
  [[nodiscard]] const LocalPlannerOptions& options() const noexcept { return o_; }

 private:
  /// In the goal region: the controller turns to (or stopped at) the goal heading, or the
  /// robot is within the xy tolerance of the path's end. Real-time safe.
  [[nodiscard]] bool in_goal_region(const Pose2D& robot) const noexcept;

  LocalPlannerOptions o_;
  ElasticBand band_;
  BandController control_;
  FreeWayOptions free_way_;
  KeepClear keep_clear_;
  ObstacleTracker tracker_;
  std::array<TrackedObstacle, ObstacleTracker::kMaxTracks> movers_{};
  std::size_t mover_count_ = 0;
  std::optional<double> goal_yaw_;
  bool has_plan_ = false;
  bool plan_invalid_ = false;
};

}  // namespace incline::core
