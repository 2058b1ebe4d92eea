#pragma once
// Elastic bands (Quinlan & Khatib, ICRA 1993), as eband_local_planner does them: the part of
// the global path ahead of the robot becomes a chain of bubbles — discs of free space whose
// radius is the clearance at their centre minus the robot's radius — that overlap pairwise,
// so the robot can move from any bubble into the next. Each cycle the band
//   - starts at the robot and drops the bubbles it has passed,
//   - connects the next global-path points while it is shorter than `lookahead_m` and the
//     points lie inside the clearance map (the local costmap window),
//   - is deformed by an internal contraction force (towards its neighbours: the band gets
//     short and smooth) and an external repulsion force (away from obstacles, growing as the
//     clearance falls below `influence_m`), with the component along the band removed and
//     the step bounded by the bubble's size so that a bubble never leaves its free space,
//   - is refined: a bubble whose neighbours already overlap is removed, a gap between two
//     bubbles gets a new one in the middle.
// A path point or a gap's middle in collision is moved sideways (across the band, up to
// `max_detour_m`) into free space: a coarse global path that grazes a new obstacle bends
// around it. When no such point exists the band is broken (a gap) or the path is blocked (the
// band stops before the obstacle and says so). A robot that only turns where it stands (at the
// goal) keeps a band of itself and the path's end (hold()): a circular footprint turning in
// place sweeps nothing but its own disc, so only an obstacle inside that disc matters — not
// the margin a bubble needs for the robot to move on. Bubbles live in arrays sized by init();
// set_path(), update() and hold() are real-time safe.

#include <cstdint>
#include <span>
#include <vector>

#include "core/common/expected.h"
#include "core/common/pose2d.h"
#include "core/local_planner/clearance.h"

namespace incline::core {

struct Bubble {
  Point2D center;
  double radius_m = 0.0;  ///< free radius for the robot's centre: clearance − robot radius
};

/// The length of a band's polyline (its bubbles' centres, first to last). Real-time safe.
[[nodiscard]] double band_length_m(std::span<const Bubble> band) noexcept;

struct ElasticBandOptions {
  int max_bubbles = 256;
  int max_path_points = 8192;         ///< longest global path accepted
  double robot_radius_m = 0.32;       ///< circular footprint (world.md robot defaults)
  double min_bubble_radius_m = 0.02;  ///< smaller: the robot would touch an obstacle there
  double max_bubble_radius_m = 1.0;   ///< bubbles in open space are capped here
  double lookahead_m = 3.0;           ///< band length to keep ahead of the robot
  double overlap = 0.7;            ///< neighbours farther apart than overlap·(r_i + r_j): insert
  double remove_overlap = 0.5;     ///< remove i when i−1 and i+1 are within this·(r + r)
  double contraction_gain = 0.6;   ///< internal force (Quinlan's k_c)
  double repulsion_gain = 1.5;     ///< external force (k_r) per metre of clearance deficit
  double influence_m = 0.6;        ///< clearance (of the robot's edge) below which obstacles push
  double max_step_fraction = 0.5;  ///< a bubble moves at most this fraction of its radius
  int iterations = 3;              ///< deformation passes per update
  double gradient_step_m = 0.05;   ///< finite differences of the clearance
  double max_detour_m = 0.6;       ///< sideways search for free space around a blocked point
  double max_skip_m = 2.0;         ///< path length in collision a detour may skip
  /// The robot's own bubble while it turns in place (hold(), not rolling): smaller, an
  /// obstacle is inside the footprint. 0: the footprint's edge may touch an obstacle's, not
  /// overlap it. At most min_bubble_radius_m.
  double min_turn_in_place_radius_m = 0.0;
};

enum class BandStatus {
  kOk,
  kNoPath,            ///< no path set, or it is empty
  kPathTooLong,       ///< more points than max_path_points
  kStartInCollision,  ///< the robot's own bubble is below min_bubble_radius_m (in hold():
                      ///< below min_turn_in_place_radius_m)
  kBroken,            ///< a gap between two bubbles cannot be bridged (an obstacle on the band)
  kFull,              ///< max_bubbles reached while refining
  kInvalidInput,      ///< a non-finite pose or path point
};

class ElasticBand {
 public:
  /// Sizes the bubble and path arrays. Not real-time safe.
  Expected<void> init(const ElasticBandOptions& options);

  /// Takes a new global path (copied) and builds the band from the robot along it. Real-time
  /// safe.
  BandStatus set_path(std::span<const Point2D> path, const Pose2D& robot,
                      const ClearanceMap& clearance) noexcept;
  /// One cycle: follow the robot, connect the path, deform and refine. Real-time safe.
  BandStatus update(const Pose2D& robot, const ClearanceMap& clearance) noexcept;
  /// One cycle of a robot that only brakes and turns in place (inside the goal region): the
  /// band becomes two bubbles, the robot's and the path's last point's, the path counts as
  /// connected and not blocked, and the status is kOk while the robot's bubble is at least
  /// min_turn_in_place_radius_m + `roll_m` (the distance it still rolls while it brakes),
  /// else kStartInCollision. No deformation: the robot does not move along the band. update()
  /// takes over again from this band. Real-time safe.
  BandStatus hold(const Pose2D& robot, const ClearanceMap& clearance, double roll_m) noexcept;
  /// Drops the path and the band. Real-time safe.
  void clear() noexcept;

  [[nodiscard]] std::span<const Bubble> bubbles() const noexcept {
    return {bubbles_.data(), static_cast<std::size_t>(count_)};
  }
  [[nodiscard]] int size() const noexcept { return count_; }
  [[nodiscard]] BandStatus status() const noexcept { return status_; }
  /// True when the band ends at the last point of the global path.
  [[nodiscard]] bool reaches_path_end() const noexcept;
  /// Length of the band's polyline.
  [[nodiscard]] double length_m() const noexcept;
  /// Index of the next global-path point the band has not connected yet.
  [[nodiscard]] int next_path_index() const noexcept { return next_path_; }
  /// True when connecting stopped at a path point in collision (the path is blocked there).
  [[nodiscard]] bool path_blocked() const noexcept { return blocked_; }
  [[nodiscard]] std::span<const Point2D> path() const noexcept {
    return {path_.data(), static_cast<std::size_t>(path_count_)};
  }
  [[nodiscard]] const ElasticBandOptions& options() const noexcept { return o_; }

  /// Bubble radius at a point: clearance − robot radius, capped. Real-time safe.
  [[nodiscard]] double bubble_radius(const ClearanceMap& c, Point2D p) const noexcept;

 private:
  BandStatus connect(const ClearanceMap& c) noexcept;
  /// Lays the band anew from the robot, joining the path at path_[join_index].
  BandStatus rebuild(const Pose2D& robot, const ClearanceMap& c, int join_index) noexcept;
  [[nodiscard]] int nearest_vertex_join(Point2D r) const noexcept;  ///< for a new path
  [[nodiscard]] int band_segment_join(Point2D r) const noexcept;    ///< for a trapped band
  void follow_robot(const Pose2D& robot, const ClearanceMap& c) noexcept;
  void deform(const ClearanceMap& c) noexcept;
  BandStatus refine(const ClearanceMap& c) noexcept;
  bool insert(int at, const Bubble& b) noexcept;
  /// A free point across the direction (dx, dy) from `q`, nearest first; false if none.
  bool detour(const ClearanceMap& c, Point2D q, double dx, double dy, Point2D& out) const noexcept;
  void erase(int at) noexcept;

  ElasticBandOptions o_;
  std::vector<Bubble> bubbles_;
  int count_ = 0;
  std::vector<Point2D> path_;
  int path_count_ = 0;
  int next_path_ = 0;
  bool blocked_ = false;
  BandStatus status_ = BandStatus::kNoPath;
};

}  // namespace incline::core
