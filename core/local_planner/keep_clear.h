#pragma once
// Keeping clear of moving obstacles (a person walking into the robot's way or into the robot).
// The elastic band and its controller see the costmap as it is now: a person crossing the
// path is an obstacle that the band bends around or breaks on, and the robot stops — but a
// stopped robot is still hit by a person who keeps walking. This filter sits after the band
// (or the navigator's stop) and watches the gap between the footprint and the nearest
// obstacle:
//   - it estimates how fast the obstacle itself closes in: the fall of the gap over a short
//     window less the part the robot's own motion explains (its speed along the clearance
//     gradient), so static obstacles the robot drives past do not count;
//   - an obstacle closing faster than approach_speed_mps within watch_gap_m is approaching;
//     while it is (and hold_s after), the robot yields: when the time to contact is below
//     yield_time_s it no longer drives towards the obstacle (decelerating at decel_mps2);
//   - when the gap is below back_off_gap_m, or the time to contact below back_off_time_s, it
//     backs away along its heading (forwards or in reverse, whichever opens the gap) at
//     back_off_speed_mps — or keeps the faster speed it already drives away at, as long as
//     a stop from it straight on stays in free space — if the heading points away
//     from the obstacle well enough (min_alignment) and there is room to do so;
//   - held (zero command) with the footprint on an obstacle of the costmap, it creeps out the
//     same way (escape_gap_m): the band cannot start from inside an obstacle;
//   - the path ahead (the band, or the heading when there is none) is watched too, because
//     the nearest obstacle hides a person walking towards the path behind a nearer table: the
//     clearance of world-fixed points along the path is sampled every cycle, so its fall
//     over the window is the obstacles' own motion towards that point (a static obstacle
//     leaves it unchanged whatever the robot does). Where an obstacle closes on a point
//     faster than approach_speed_mps and, extrapolated to the time the robot gets there, would
//     leave a robot standing there less than conflict_gap_m, the robot's forward speed is
//     capped so that it can stop standoff_m short of the point: v·reaction_s + v²/(2·
//     stop_decel_mps2) ≤ distance − standoff_m (the stopping distance at the braking limit
//     against the gap and the closing speed). A conflict first seen too late for that (the
//     cap already commit_margin_mps below the speed) is crossed instead of stopped in.
//   - tracked movers (obstacle_tracker.h: people seen moving on the laser scan, with their
//     velocity) are watched on the path ahead too, because a clearance only falls once the
//     person is the nearest obstacle of a point: each mover's disc, moved along its velocity
//     for mover_horizon_s, against the robot's passage along the band (at its speed, and at
//     min_arrival_speed_mps, the band's slowest). The first overlap — the stretch of band
//     where the robot's footprint would touch the mover's line plus mover_margin_m, while the
//     mover is there within mover_time_margin_s — is a conflict, decided once, when first
//     seen: the robot crosses if, at the band's speed (reached from its present one at
//     accel_mps2), it leaves the stretch mover_time_margin_s before the mover enters it — or
//     before it at all, when a stop at brake_decel_mps2 can no longer end standoff_m short
//     (standing in the mover's way is worse); otherwise it is capped to stop standoff_m short
//     of the stretch (stopping_speed()). The decision holds until no conflict has been seen
//     for hold_s. A mover's decision overrides the clearance watch's.
//   - a tracked mover's path is also the line it walks on, farther than the conflict check's
//     horizon: the strip of half-width robot_radius_m + its radius + mover_path_margin_m ahead
//     of it, as far as it walks in mover_path_horizon_s. The robot never stands, waits or
//     turns in place in it: inside it (and not driving out of it mover_time_margin_s before
//     the mover arrives) it leaves the strip sideways by the quicker of forwards (at up to
//     leave_speed_mps) and in reverse (leave_reverse_speed_mps), through free space, turning
//     towards the strip's normal on the way (leave_turn_rate_radps) when it heads along the
//     line; outside it, where the mover check above stops the robot, the stop is moved to
//     leave_standoff_m short of the strip's edge unless the robot crosses the strip that
//     early (closest approach: the strip's half-width from the mover and from where it is
//     mover_time_margin_s later). Too late to stop short of the strip (a stop from the
//     present speed would end inside it), the robot drives on across it when that clears
//     the mover by the half-width, or — predicted to pass it without contact — closer to it
//     than the half-width but less deep in its way than braking and then leaving the strip
//     from where the brakes end (either way out, at the base's limits); else it stops as
//     short as it can and leaves from there. The same holds for a stop asked for under way
//     (the navigator's, replanning when the band breaks on the mover): it may not end in
//     the strip either. Crossing inside it, the robot keeps its speed instead of braking
//     to leave by the way back under that rule. A lost mover is watched mover_memory_s, moved on;
//     found again standing (turning round), it is watched both ways. The strip spans the line on
//     both sides of the mover's way (a person turning round at the end of its walk comes
//     back along it), but only ahead of the mover, where the constant-velocity prediction
//     can reach the robot.
// Memory is fixed arrays; step() is real-time safe.

#include <array>
#include <cstdint>
#include <limits>
#include <span>

#include "core/common/expected.h"
#include "core/common/pose2d.h"
#include "core/local_planner/band_controller.h"
#include "core/local_planner/clearance.h"
#include "core/local_planner/obstacle_tracker.h"

namespace incline::core {

struct KeepClearOptions {
  bool enabled = true;
  double robot_radius_m = 0.32;      ///< circular footprint
  double watch_gap_m = 0.8;          ///< obstacles farther than this (edge to edge) are ignored
  double approach_speed_mps = 0.3;   ///< obstacle's own closing speed that counts as approaching
  double rate_window_s = 0.3;        ///< the closing speed is measured over this window
  double yield_time_s = 1.2;         ///< time to contact below which the robot stops closing in
  double back_off_gap_m = 0.2;       ///< gap below which the robot backs away
  double back_off_speed_mps = 0.25;  ///< backing-off speed (within the base's reverse limit)
  /// ... and when the time to contact is below this (a fast walker: at a gap of
  /// back_off_gap_m it would be too late to get out of its way at the base's acceleration).
  double back_off_time_s = 0.8;
  /// Driving the way out already, the robot keeps its speed while a stop from it straight
  /// on leaves at least this gap (see stop_path_free()).
  double stop_path_gap_m = 0.02;
  double hold_s = 0.6;         ///< the yield lasts this long after the last approach seen
  double min_alignment = 0.3;  ///< |cos(heading, escape direction)| needed to back off
  double room_m = 0.15;        ///< backing off needs this much more gap at this distance
  /// Held (a zero command) with a gap below this — the costmap puts the footprint on an
  /// obstacle, so the band cannot start (after a relocalization, or pushed by a person) — the
  /// robot creeps out along its heading at escape_speed_mps, whatever approaches or not.
  double escape_gap_m = 0.03;
  double escape_speed_mps = 0.1;
  /// ... turning in place first (a circular footprint turns freely) while the heading is too
  /// far across the way out (below min_alignment either way).
  double escape_turn_rate_radps = 0.4;
  double accel_mps2 = 0.5;
  double decel_mps2 = 2.0;
  double gradient_step_m = 0.05;  ///< finite differences of the clearance
  // The path ahead (see the file comment).
  bool watch_path = true;
  double path_watch_m = 2.5;            ///< points up to this far along the path ahead ...
  double path_step_m = 0.1;             ///< ... this far apart (at most kMaxProbes)
  double conflict_gap_m = 0.15;         ///< predicted gap below this at arrival: a conflict
  double standoff_m = 0.5;              ///< the robot stops this far short of a conflict
  double prediction_horizon_s = 2.0;    ///< the closing is extrapolated at most this long
  double stop_decel_mps2 = 0.7;         ///< braking assumed for the stop (the band's profile)
  double reaction_s = 0.15;             ///< latency: half the window plus a cycle or so
  double min_arrival_speed_mps = 0.35;  ///< passing times assume this speed (the band's slowest)
  double max_obstacle_speed_mps = 2.0;  ///< faster falls (new marks) count as this
  /// A conflict first seen with the cap this far below the speed: too late to stop short of
  /// it (the robot would stop inside the obstacle's way), so it drives on through it, until
  /// no conflict has been seen for hold_s.
  double commit_margin_mps = 0.1;
  /// ... unless the obstacle comes towards the robot along its heading with more than this
  /// fraction of its speed (head-on: driving on closes in).
  double max_oncoming_fraction = 0.5;
  /// Emergency braking: when the command brakes and the gap is inside the distance a brake
  /// at brake_decel_mps2 (the base's normal braking limit) needs — v·reaction_s + v²/(2·
  /// brake_decel_mps2) — plus emergency_margin_m, the output asks the safety supervisor not
  /// to ramp the braking (a person appearing close: every centimetre of stopping counts).
  double brake_decel_mps2 = 1.0;
  double emergency_margin_m = 0.1;
  // Tracked movers on the path ahead (see the file comment).
  bool watch_movers = true;
  double mover_watch_m = 4.0;        ///< the band is checked this far ahead, path_step_m apart
  double mover_margin_m = 0.1;       ///< clearance kept between the footprint and the mover
  double mover_horizon_s = 2.0;      ///< movers are predicted this far ahead
  double mover_time_margin_s = 0.6;  ///< time kept between the robot's and the mover's passage
  // A mover's path, the line it walks (see the file comment).
  bool leave_mover_paths = true;
  double mover_path_horizon_s = 6.0;      ///< the strip reaches this far ahead in time
  double mover_path_margin_m = 0.15;      ///< half-width beyond contact
  double leave_speed_mps = 0.6;           ///< forwards out of the strip at up to this
  double leave_reverse_speed_mps = 0.28;  ///< in reverse (limits.max_reverse_speed_mps)
  double leave_turn_rate_radps = 0.8;     ///< turning towards the strip's normal on the way
  double leave_standoff_m = 0.05;         ///< stops this short of the strip's edge
  double leave_switch_s = 0.5;  ///< the other way out must spare this much more time to switch
  /// The way out must be free (stop_path_gap_m) this far, or to the strip's edge plus the stop.
  double leave_check_max_m = 2.0;
  /// A mover the tracker loses (hidden behind a table's legs, another person) is still
  /// watched this long, moved on at its last velocity (0: not at all) — its track gone, not
  /// merely slowed below a mover's speed (a person turning round keeps its track) ...
  double mover_memory_s = 2.0;
  /// ... until a track comes up within this of where it is predicted or was last seen.
  double mover_reacquire_m = 0.5;
};

enum class KeepClearState : std::uint8_t {
  kClear,        ///< nothing approaching: the command passes unchanged
  kYielding,     ///< an obstacle approaches: no motion towards it
  kBackingOff,   ///< an obstacle approaches and is close: moving away from it
  kEscaping,     ///< held on an obstacle: creeping out of it
  kCrossing,     ///< a conflict ahead seen too late to stop short of it: driving on through
  kLeavingPath,  ///< standing in a mover's path: driving out of it sideways
};

struct KeepClearOutput {
  VelocityCommand cmd;
  KeepClearState state = KeepClearState::kClear;
  double gap_m = 0.0;              ///< footprint to the nearest obstacle
  double closing_speed_mps = 0.0;  ///< the obstacle's own closing speed (window estimate)
  double time_to_contact_s = 0.0;  ///< gap / total closing speed (inf when not closing)
  /// The path watch's forward speed cap (inf without a conflict ahead).
  double path_speed_cap_mps = 0.0;
  /// Distance to the nearest conflict on the path ahead (inf without one).
  double conflict_distance_m = 0.0;
  /// The approaching obstacles' velocity (m/s, map frame) estimated on the path ahead.
  Point2D obstacle_velocity;
  /// Distance to the nearest mover conflict on the path ahead (inf without one).
  double mover_conflict_m = 0.0;
  /// The id of the mover in conflict (0: none).
  std::uint32_t mover_id = 0;
  /// The id of the mover whose path (see the file comment) the robot leaves or is kept out
  /// of (0: none).
  std::uint32_t path_mover_id = 0;
  /// The command brakes with an obstacle inside the normal stopping distance (see
  /// KeepClearOptions::brake_decel_mps2): brake at the base's limit, unramped.
  bool emergency_brake = false;
};

class KeepClear {
 public:
  /// Checks the options. Not real-time safe (the error text). Errors name the option.
  Expected<void> init(const KeepClearOptions& options);
  /// Forgets the history (a new mission, a relocalization: the gap jumps). Real-time safe.
  void reset() noexcept;

  /// One cycle: `requested` is what the band (or the navigator) wants, `current` the velocity
  /// now, `now_s` a monotonic time, `dt_s` the cycle period, `path_ahead` the band from the
  /// robot onwards (empty: the heading is the path), `movers` the tracked moving obstacles
  /// (ObstacleTracker::movers(), map frame), `tracks` all the live tracks (tracks(): a mover
  /// that stops being one while its track lives, turning round, is not lost). Real-time safe.
  KeepClearOutput step(double now_s, const Pose2D& robot, const VelocityCommand& requested,
                       const VelocityCommand& current, const ClearanceMap& clearance, double dt_s,
                       std::span<const Bubble> path_ahead = {},
                       std::span<const TrackedObstacle> movers = {},
                       std::span<const TrackedObstacle> tracks = {}) noexcept;

  /// Whether braking from `current` to `command` with `gap_m` of free space left is an
  /// emergency (see KeepClearOptions::brake_decel_mps2). Real-time safe.
  [[nodiscard]] bool emergency_brake(double gap_m, const VelocityCommand& current,
                                     const VelocityCommand& command) const noexcept;

  /// The forward speed from which the robot stops `distance_m` ahead (reaction_s, then
  /// stop_decel_mps2). Real-time safe.
  [[nodiscard]] double stopping_speed(double distance_m) const noexcept;

  [[nodiscard]] const KeepClearOptions& options() const noexcept { return o_; }

  static constexpr std::size_t kHistory = 128;      ///< samples kept (window / period must fit)
  static constexpr std::size_t kMaxProbes = 32;     ///< points watched on the path ahead
  static constexpr std::size_t kProbeHistory = 48;  ///< probe sets kept (window / period)
  static constexpr int kMaxMoverProbes = 64;        ///< mover_watch_m / path_step_m at most

 private:
  struct Sample {
    double t_s = 0.0;
    double gap_m = 0.0;
    double own_closed_m = 0.0;  // cumulative closing explained by the robot's own motion
  };

  /// The distance a stop from `v_mps` needs: reaction_s, then brake_decel_mps2.
  double normal_stop_m(double v_mps) const noexcept;

  struct ProbeSet {
    double t_s = 0.0;
    int count = 0;
    std::array<Point2D, kMaxProbes> point{};
    std::array<double, kMaxProbes> clearance_m{};
  };
  /// The path watch: records this cycle's probes, returns the speed cap (inf: none).
  double watch_path(double now_s, const Pose2D& robot, const VelocityCommand& requested,
                    const ClearanceMap& c, std::span<const Bubble> path_ahead, double& conflict_m,
                    Point2D& obstacle_v) noexcept;

  /// Whether a stop from `v_mps` straight along `dir` (±1: forwards or in reverse) — the
  /// reaction and a brake at brake_decel_mps2 — keeps the footprint stop_path_gap_m clear.
  bool stop_path_free(const ClearanceMap& c, const Pose2D& robot, double dir,
                      double v_mps) const noexcept;
  /// Whether the robot may keep `v_mps` along `dir` over a slower request: a stop from it
  /// straight on stays free (stop_path_free()) and, forwards, within the band ahead (its end
  /// is the goal, or where the plan stops: braking for it is not slowing for an obstacle).
  bool speed_holds(const ClearanceMap& c, const Pose2D& robot, double dir, double v_mps,
                   std::span<const Bubble> path_ahead) const noexcept;
  /// The filter itself; `want_stop` says whether the command it wants has zero forward
  /// speed or the other way (what step() may drop at once in an emergency).
  KeepClearOutput step_filter(double now_s, const Pose2D& robot, const VelocityCommand& requested,
                              const VelocityCommand& current, const ClearanceMap& clearance,
                              double dt_s, std::span<const Bubble> path_ahead,
                              std::span<const TrackedObstacle> movers,
                              std::span<const TrackedObstacle> tracks, bool& want_stop) noexcept;
  void apply_path_cap(KeepClearOutput& out, const VelocityCommand& current,
                      double dt_s) const noexcept;
  /// The nearest mover conflict on the path ahead: whether there is one, its distance along
  /// the path, and whether the robot at its present speed clears it in time.
  bool mover_conflict(double now_s, const Pose2D& robot, const VelocityCommand& requested,
                      const VelocityCommand& current, std::span<const Bubble> path_ahead,
                      std::span<const TrackedObstacle> movers, double& conflict_m, bool& clears,
                      std::uint32_t& id) const noexcept;

  /// A mover's path (the strip of the file comment) in the robot's terms.
  struct MoverPath {
    std::uint32_t id = 0;
    Point2D u;             // the mover's walking direction (unit)
    Point2D n;             // its left normal
    double speed_mps = 0;  // the mover's speed
    double along_m = 0;    // robot's centre ahead of the mover's, along u
    double lat_m = 0;      // ... left of its line, along n
    double half_m = 0;     // the strip's half-width
    Point2D mover;         // the mover's centre now
    double mover_radius_m = 0;
  };
  /// `m` in the robot's terms, for the robot at `robot`; false when it does not move.
  bool mover_path(double now_s, const Pose2D& robot, const TrackedObstacle& m,
                  MoverPath& p) const noexcept;
  /// When the mover reaches a robot whose centre is `along_m` ahead of it (inf: never within
  /// mover_path_horizon_s; 0: there already).
  double arrival_s(const MoverPath& p, double along_m) const noexcept;
  /// When the mover reaches a robot driving from `along_a_m` to `along_b_m` ahead of it.
  double crossing_arrival_s(const MoverPath& p, double along_a_m, double along_b_m) const noexcept;
  /// Distance driven in `t_s` from `v0_mps` (>= 0) accelerating at accel_mps2 up to `v_mps`
  /// (>= v0_mps).
  double accelerated_m(double t_s, double v0_mps, double v_mps) const noexcept;
  /// Time to drive `s_m` from `v0_mps` (>= 0) accelerating at accel_mps2 up to `v_mps`.
  double travel_s(double s_m, double v0_mps, double v_mps) const noexcept;
  /// Whether driving `dir` (±1) out `s_m` along the heading stays free of static obstacles
  /// (the mover itself, nearest to a point, does not count), as far as the clearance map
  /// reaches (the rolling costmap's window: beyond it nothing is known, and the way is
  /// checked again as the window rolls on).
  bool way_out_free(const ClearanceMap& c, const Pose2D& robot, double dir, double s_m,
                    const MoverPath& p) const noexcept;
  /// What the movers' paths (see the file comment) make of the request.
  struct MoverPaths {
    bool leaving = false;  ///< standing in one: `leave` drives out of it
    VelocityCommand leave;
    /// The forward speed cap that keeps the robot out of them (inf: none).
    double cap_mps = std::numeric_limits<double>::infinity();
    std::uint32_t id = 0;  ///< the mover concerned (0: none)
    /// In one, the requested motion leaves it in time, or, too late to stop short of one or
    /// under way across one, driving on keeps clearer of the mover than a stop (no stop may
    /// hold it in) ...
    bool driving_out = false;
    /// ... at this forward speed at least where the decision counted on it (0: the request's).
    double keep_mps = 0.0;
    /// The nearest strip ahead the requested motion crosses in time (inf: none).
    double cross_s_in_m = std::numeric_limits<double>::infinity();
  };
  /// `prev_dir`: the way out chosen last cycle (±1, 0: none).
  MoverPaths mover_paths(double now_s, const Pose2D& robot, const VelocityCommand& requested,
                         const VelocityCommand& current, const ClearanceMap& c,
                         std::span<const TrackedObstacle> movers, double prev_dir) const noexcept;

  /// The movers watched this cycle: `movers` and the remembered ones it lost (moved on to
  /// `now_s`), in merged_; the memory updated. Returns merged_'s span.
  std::span<const TrackedObstacle> watched_movers(double now_s,
                                                  std::span<const TrackedObstacle> movers,
                                                  std::span<const TrackedObstacle> tracks) noexcept;

  KeepClearOptions o_;
  static constexpr std::size_t kMaxMovers = ObstacleTracker::kMaxTracks;
  std::array<TrackedObstacle, kMaxMovers> memory_{};  // as last seen
  std::size_t memory_count_ = 0;
  double leave_dir_ = 0.0;  // the way out chosen last cycle (±1, 0: none)
  std::array<TrackedObstacle, kMaxMovers> merged_{};
  std::array<ProbeSet, kProbeHistory> probes_{};
  enum class PathMode : std::uint8_t { kNone, kStopping, kCrossing };
  PathMode path_mode_ = PathMode::kNone;
  double last_conflict_s_ = 0.0;
  PathMode mover_mode_ = PathMode::kNone;
  double last_mover_conflict_s_ = 0.0;
  double mover_conflict_m_ = 0.0;  // the last conflict's distance (held for hold_s)
  double mover_travel_m_ = 0.0;    // distance driven since (the held conflict comes nearer)
  std::size_t probe_head_ = 0;
  std::size_t probe_count_ = 0;
  std::array<Sample, kHistory> hist_{};
  std::size_t head_ = 0;  // next slot
  std::size_t count_ = 0;
  double own_closed_m_ = 0.0;
  bool approached_ = false;
  double last_approach_s_ = 0.0;
};

[[nodiscard]] const char* to_string(KeepClearState s) noexcept;

}  // namespace incline::core
