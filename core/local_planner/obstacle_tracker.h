#pragma once
// Tracking moving obstacles (people) on the laser scan, for the keep-clear path watch. The
// clearance of the local costmap says how near the nearest obstacle is, so a person walking
// towards the path behind a nearer table is hidden until it is nearly there; the scan itself
// shows the person's legs (a 0.25 m disc in the simulator) as a small foreground cluster.
//   - segmentation: consecutive valid beams whose ranges differ by less than jump_m form a
//     cluster; clusters narrower than max_width_m with at least min_points beams, both ends
//     in front of their neighbours (an end next to a nearer beam is occluded: its visible
//     part, and so its centre, slides as the view changes), are candidates. The centre is
//     the points' mean pushed away from the laser by half the cluster's width (the visible
//     arc is the near half of the disc);
//   - association: gated nearest neighbour against each track's constant-velocity
//     prediction, closest pairs first;
//   - velocity: least squares of the positions over the last history_s;
//   - a track is a mover only when it has been seen for min_age_s, moves faster than
//     min_speed_mps, has moved min_displacement_m over its history and fits a straight
//     line within max_residual_m: static table legs never move (their centres jitter by the
//     laser's noise only), and a centre that jumps (a mis-association) is not a walk;
//   - tracks unseen for expire_s are dropped; when all kMaxTracks slots are in use, a new
//     cluster takes the slot of the farthest non-moving track (movers are never evicted).
// Memory is fixed arrays; update() is real-time safe.

#include <array>
#include <cstdint>
#include <span>

#include "core/common/expected.h"
#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"

namespace incline::core {

struct ObstacleTrackerOptions {
  double max_range_m = 7.0;          ///< beams farther than this are ignored
  double jump_m = 0.15;              ///< range jump between neighbouring beams: a new cluster
  int min_points = 3;                ///< fewer beams: noise, not an obstacle
  double max_width_m = 0.7;          ///< wider clusters are walls and furniture
  double gate_m = 0.4;               ///< association gate around the predicted position
  double expire_s = 0.35;            ///< a track unseen this long is dropped
  double history_s = 0.5;            ///< the velocity is fitted over this window
  double min_age_s = 0.3;            ///< a mover has been tracked at least this long ...
  double min_speed_mps = 0.3;        ///< ... moves at least this fast ...
  double min_displacement_m = 0.12;  ///< ... has moved this far over its history ...
  double max_residual_m = 0.06;      ///< ... along a line within this (RMS)
  double max_speed_mps = 2.5;        ///< faster fits are mis-associations
  double mover_radius_m = 0.25;      ///< the disc a mover is assumed to be (a person)
};

struct TrackedObstacle {
  std::uint32_t id = 0;
  Point2D position;     ///< map frame, at last_seen_s
  Point2D velocity;     ///< m/s, map frame (least squares over the history)
  double radius_m = 0;  ///< mover_radius_m
  double first_seen_s = 0.0;
  double last_seen_s = 0.0;
  bool moving = false;  ///< see the file comment
};

class ObstacleTracker {
 public:
  static constexpr std::size_t kMaxTracks = 16;
  static constexpr std::size_t kMaxClusters = 64;
  static constexpr std::size_t kHistory = 32;  ///< positions kept per track (40 Hz · 0.8 s)

  /// Checks the options. Not real-time safe (the error text). Errors name the option.
  Expected<void> init(const ObstacleTrackerOptions& options);
  /// Forgets every track (a relocalization: positions jump). Real-time safe.
  void reset() noexcept;

  /// One scan, taken at `t_s` (monotonic) by a laser at `laser_in_map` (the map frame).
  /// Returns the number of candidate clusters found. Real-time safe.
  int update(const LaserScan& scan, const Pose2D& laser_in_map, double t_s) noexcept;

  /// The live tracks (movers and static candidates), valid until the next update.
  [[nodiscard]] std::span<const TrackedObstacle> tracks() const noexcept {
    return {out_.data(), out_count_};
  }
  /// The movers among them, written into `out` (at most its size). Real-time safe.
  std::size_t movers(std::span<TrackedObstacle> out) const noexcept;

  [[nodiscard]] const ObstacleTrackerOptions& options() const noexcept { return o_; }

 private:
  struct Cluster {
    Point2D centre;
    bool used = false;
  };
  struct Track {
    bool live = false;
    std::uint32_t id = 0;
    double first_seen_s = 0.0;
    std::array<double, kHistory> t_s{};
    std::array<Point2D, kHistory> p{};
    std::size_t head = 0;  // next slot
    std::size_t count = 0;
    Point2D velocity;
    bool moving = false;
    [[nodiscard]] const Point2D& last() const noexcept {
      return p[(head + kHistory - 1) % kHistory];
    }
    [[nodiscard]] double last_t() const noexcept { return t_s[(head + kHistory - 1) % kHistory]; }
  };

  std::size_t segment(const LaserScan& scan, const Pose2D& laser) noexcept;
  void fit(Track& tr, double now_s) const noexcept;
  void start_track(const Point2D& c, double t_s, const Pose2D& laser) noexcept;

  ObstacleTrackerOptions o_;
  std::array<Cluster, kMaxClusters> clusters_{};
  std::array<Track, kMaxTracks> tracks_{};
  std::array<TrackedObstacle, kMaxTracks> out_{};
  std::size_t out_count_ = 0;
  std::uint32_t next_id_ = 1;
  double last_t_s_ = 0.0;
};

}  // namespace incline::core
