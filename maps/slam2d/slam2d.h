#pragma once
// Online 2D laser SLAM in the manner of Karto: every scan is matched against a local map made
// of the recent nodes' scans (correlative matching with the odometry as prior); a scan that
// moved far enough from the last node becomes a node of the pose graph with an odometry edge
// and a scan-match edge to it; each new node looks for loop closures among older nodes near
// it, and every accepted closure is followed by Sparse Pose Adjustment.
//
// Wrong closures are kept out in three steps: (1) the match must be good, unique in its
// window and precise (score, ambiguity and covariance gates); (2) it must be consistent with
// the graph: its normalised innovation χ² against the graph's marginal covariance of the
// relative pose must be small; (3) after optimisation its residual χ² must be small, else it
// is switched off and the graph restored. Loop edges can also carry a Huber kernel.
//
// Work per scan is bounded: one local match (window, angular step and points bounded by the
// options), at most loop_max_attempts_per_node loop matches, and when a closure is accepted
// one SPA run of at most spa.max_iterations sparse factorisations.
//
// Threading: not thread-safe; one thread (the map/plan thread) owns an instance. Not
// real-time safe (allocates as the graph grows).

#include <cstdint>
#include <memory>
#include <optional>
#include <vector>

#include <Eigen/Core>

#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"
#include "maps/slam2d/correlation_grid.h"
#include "maps/slam2d/pose_graph.h"
#include "maps/slam2d/scan_matcher.h"
#include "maps/slam2d/scan_points.h"

namespace incline::maps::slam2d {

/// Standard deviations of the odometry between two nodes, growing with the motion.
struct OdometryNoise {
  double linear_std_m = 0.02;
  double linear_std_per_m = 0.10;
  double angular_std_rad = 0.01;
  double angular_std_per_rad = 0.10;
  double angular_std_per_m = 0.02;
};

struct Slam2DOptions {
  /// The laser's pose in the frame the odometry is given in (base_link). Identity for CARMEN
  /// logs, whose odometry is already of the laser.
  core::Pose2D laser_in_base;
  /// Height of the laser above the floor under the base, in the base frame (the mount's z).
  /// With add_scan's tilt, returns lower than points.min_hit_height_m above that floor are
  /// dropped; 0 (CARMEN logs: unknown) levels the scan by the tilt but drops nothing.
  double laser_height_m = 0.0;
  ScanPointsOptions points;
  CorrelationGridOptions grid;
  ScanMatcherOptions local_matcher;  ///< sequential matching against the recent nodes
  ScanMatcherOptions loop_matcher;   ///< loop closures (wide window, strict gates)
  OdometryNoise odometry;
  SpaOptions spa;

  // --- nodes ---
  double node_min_travel_m = 0.2;         ///< a scan becomes a node when it moved this far
  double node_min_rotation_rad = 0.1745;  ///< ... or turned this much (10°) since the last node

  // --- local map ---
  int local_map_nodes = 10;              ///< newest nodes whose scans form the local map
  double local_map_max_travel_m = 10.0;  ///< ... within this path length of the newest
  /// The local map covers where the scan can reach plus this slack, so the next scans that
  /// are not nodes reuse it.
  double local_map_slack_m = 1.0;

  // --- loop closure ---
  bool loop_closure = true;
  double loop_search_radius_m = 4.0;   ///< candidates within this distance of the new node
  double loop_min_travel_m = 8.0;      ///< ... and at least this far back along the path
  int loop_chain_half_nodes = 5;       ///< the candidate's map: nodes anchor ± this
  int loop_max_attempts_per_node = 2;  ///< bounds the work per node
  /// The loop search window is the graph's uncertainty of the relative pose times this
  /// (plus the minimum), capped by loop_matcher's window: a well-closed graph searches
  /// little, a long open loop searches wide.
  double loop_window_sigmas = 6.0;
  double loop_min_linear_window_m = 0.3;
  double loop_min_angular_window_rad = 0.1;
  double loop_max_linear_std_m = 0.05;  ///< covariance gate (largest axis)
  double loop_max_angular_std_rad = 0.02;
  /// Consistency with the graph (normalised innovation χ², 3 dof). 0 disables.
  double loop_max_innovation_chi2 = 50.0;
  /// After optimisation a closure whose residual χ² exceeds this is switched off. 0 disables.
  double loop_max_residual_chi2 = 25.0;
  /// Closures refused as inconsistent are kept for loop_group_window_nodes nodes; when
  /// loop_group_min_size of them agree with each other (each pair closes its cycle through
  /// the graph within the tolerances below), the graph was wrong, not they: they go in
  /// together. One bad sequential match (a round room, a corridor) can otherwise lock the
  /// map out of every later, correct closure. 0 disables.
  int loop_group_min_size = 3;
  int loop_group_window_nodes = 20;
  double loop_group_max_linear_m = 0.10;
  double loop_group_max_angular_rad = 0.035;

  Slam2DOptions();
};

/// The base's tilt at a scan (world ← base = Rz(yaw)·Ry(pitch)·Rx(roll), as the RMP100 and the
/// simulator report it: nose down is pitch > 0).
struct BaseTilt {
  double roll_rad = 0.0;
  double pitch_rad = 0.0;
};

/// A node's attachment for the 3D mapping pipeline: the caller's id for it and, optionally, a
/// downsampled cloud in the node's laser frame (x forward, z up, metres), so the octree can
/// be rebuilt when an optimisation moves the poses.
struct KeyframePayload {
  std::uint64_t id = 0;
  std::vector<Eigen::Vector3f> cloud_m;
};

/// Keeps one point per voxel of edge `voxel_m` (the first seen). Not real-time safe.
std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& cloud,
                                              double voxel_m);

enum class ScanStatus {
  kNodeAdded,     ///< matched (or first scan) and made a node
  kTracked,       ///< matched, not far enough from the last node to be one
  kOdometryOnly,  ///< the match failed: pose from odometry (a node if it moved enough)
  kBadOdometry,   ///< non-finite odometry: the scan was ignored
  kBadScan,       ///< beam count or angles invalid: the scan was ignored
};

[[nodiscard]] const char* to_string(ScanStatus s) noexcept;

struct ScanUpdate {
  ScanStatus status = ScanStatus::kBadScan;
  MatchStatus match_status = MatchStatus::kEmptyMap;
  core::Pose2D pose;    ///< the laser pose in the map frame after this scan
  int scan_index = -1;  ///< position of the scan in the trajectory (-1 when ignored)
  int node = -1;        ///< node made from this scan, or -1
  double match_score = 0.0;
  int loop_attempts = 0;
  int loops_accepted = 0;
  int loops_rejected = 0;
  bool optimized = false;  ///< SPA ran (poses of older nodes may have moved)
};

/// What happened to one loop-closure candidate.
enum class LoopDecision {
  kAccepted,
  kRejectedMatch,         ///< no acceptable match (score, ambiguity)
  kRejectedCovariance,    ///< the match is not precise enough
  kRejectedInconsistent,  ///< innovation χ² too large: contradicts the graph
  kRejectedResidual,      ///< after optimisation its residual stayed too large
  kInvalid,               ///< bad node indices or non-finite values
};

[[nodiscard]] const char* to_string(LoopDecision d) noexcept;

struct NodeInfo {
  int id = -1;
  std::int64_t stamp_ns = 0;
  int scan_index = -1;
  core::Pose2D pose;  ///< optimised laser pose in the map frame
  std::shared_ptr<const KeyframePayload> payload;
};

struct SlamStatistics {
  int scans = 0;
  int nodes = 0;
  int match_failures = 0;
  std::int64_t floor_hits = 0;  ///< returns dropped as drooping onto the floor (tilted base)
  int loop_attempts = 0;
  int loops_accepted = 0;
  int loops_rejected_match = 0;
  int loops_rejected_covariance = 0;
  int loops_rejected_inconsistent = 0;
  int loops_rejected_residual = 0;
  int loops_accepted_in_groups = 0;  ///< of loops_accepted: refused alone, accepted together
  int optimizations = 0;
  // CPU time of the calling thread per stage (s): where the work goes.
  double local_map_s = 0.0;
  double local_match_s = 0.0;
  double loop_map_s = 0.0;
  double loop_match_s = 0.0;
  double consistency_s = 0.0;
  double optimize_s = 0.0;
};

class Slam2D {
 public:
  explicit Slam2D(const Slam2DOptions& options = {});

  [[nodiscard]] const Slam2DOptions& options() const noexcept { return options_; }

  /// Processes one scan with the odometry pose of the base at the scan's time (any fixed
  /// odometry frame). Not real-time safe.
  ScanUpdate add_scan(const core::LaserScan& scan, const core::Pose2D& odom_base) {
    return add_scan(scan, odom_base, BaseTilt{});
  }
  /// The same for a tilted base (a ramp): the scan is levelled and the beams that droop to
  /// the floor are dropped (see laser_height_m). A non-finite tilt is kBadOdometry.
  ScanUpdate add_scan(const core::LaserScan& scan, const core::Pose2D& odom_base,
                      const BaseTilt& tilt);

  /// Adds a loop closure found elsewhere (place recognition, a test): the pose of node `to`
  /// in the frame of node `from` with its covariance, through the same consistency checks
  /// and optimisation as the closures found here.
  LoopDecision add_loop_closure(int from, int to, const core::Pose2D& measurement,
                                const Eigen::Matrix3d& covariance);

  /// The laser's tilt (levelling rotation and height, from the options' mount) for a base
  /// tilt: what add_scan levels with, for level_scan() on the scans kept for the laser map.
  [[nodiscard]] LaserTilt laser_tilt(const BaseTilt& tilt) const;

  // --- results ---
  [[nodiscard]] int node_count() const noexcept { return graph_.node_count(); }
  [[nodiscard]] int scan_count() const noexcept { return static_cast<int>(scans_.size()); }
  [[nodiscard]] NodeInfo node(int id) const;
  [[nodiscard]] std::vector<NodeInfo> nodes() const;
  /// The optimised laser pose of every scan given so far (scans that are not nodes ride on
  /// the node before them).
  [[nodiscard]] core::Pose2D scan_pose(int scan_index) const;
  [[nodiscard]] std::int64_t scan_stamp_ns(int scan_index) const;
  /// The optimised laser pose at any time between the first and the last scan, interpolated
  /// between the two scans around it (what a keyframe of another sensor, e.g. an RGB-D cloud
  /// for the octree, needs after a loop closure); nullopt outside that span or when no scan
  /// has been given. Assumes the scans came in time order, as add_scan's odometry prior does.
  [[nodiscard]] std::optional<core::Pose2D> laser_pose_at(std::int64_t stamp_ns) const;
  /// The same for the base (laser_pose_at composed with the inverse of laser_in_base).
  [[nodiscard]] std::optional<core::Pose2D> base_pose_at(std::int64_t stamp_ns) const;
  /// Incremented whenever an optimisation moved the nodes: consumers holding poses (the
  /// octree) rebuild when it changes.
  [[nodiscard]] std::uint64_t graph_version() const noexcept { return graph_version_; }
  [[nodiscard]] const PoseGraph& graph() const noexcept { return graph_; }
  [[nodiscard]] const SlamStatistics& statistics() const noexcept { return stats_; }
  /// The scan points of a node (sensor frame), e.g. to draw the map.
  [[nodiscard]] const ScanPoints& node_points(int id) const;

  /// Attaches a keyframe payload to a node (replacing any). False for a bad id.
  bool attach_payload(int node, std::shared_ptr<const KeyframePayload> payload);

 private:
  struct Node {
    std::int64_t stamp_ns = 0;
    int scan_index = -1;
    core::Pose2D odom;      // laser odometry pose at the node
    double travel_m = 0.0;  // path length from the first node
    ScanPoints points;
    std::shared_ptr<const KeyframePayload> payload;
  };
  struct ScanRef {
    std::int64_t stamp_ns = 0;
    int node = 0;
    core::Pose2D relative;  // pose of the scan in its node's frame
  };

  /// Rebuilds the local map over the region the current scan can reach from `prior`.
  void rebuild_local_map(const core::Pose2D& prior);
  void build_chain_map(int first, int last, const Eigen::Vector2d& lo, const Eigen::Vector2d& hi,
                       CorrelationGrid& grid, int levels);
  [[nodiscard]] Eigen::Matrix3d odometry_information(const core::Pose2D& delta) const;
  static Eigen::Matrix3d to_edge_information(const Eigen::Matrix3d& world_covariance,
                                             double yaw_rad);
  void find_loop_closures(int node, ScanUpdate& update);
  /// Consistency gate, then adds the edge; returns its index or -1 with the reason.
  int try_add_closure(const PoseGraphEdge& edge, const PoseGraphMarginals* marginals,
                      LoopDecision& decision);
  /// Optimises with the new closure edges, switching off those whose residual stays large.
  int optimize_with_check(const std::vector<int>& new_edges);
  void refresh_last_pose();
  /// Keeps a closure refused as inconsistent; returns the pending closures (itself
  /// included) that now form a mutually consistent group big enough to accept, else empty.
  std::vector<PoseGraphEdge> pend_inconsistent(const PoseGraphEdge& edge, int node);
  [[nodiscard]] bool pairwise_consistent(const PoseGraphEdge& a, const PoseGraphEdge& b) const;

  Slam2DOptions options_;
  ScanMatcher local_matcher_;
  ScanMatcher loop_matcher_;
  CorrelationGrid local_grid_;
  CorrelationGrid loop_grid_;
  bool local_map_dirty_ = true;
  Eigen::Vector2d local_region_min_ = Eigen::Vector2d::Zero();  // region asked of local_grid_
  Eigen::Vector2d local_region_max_ = Eigen::Vector2d::Zero();
  PoseGraph graph_;
  PoseGraphMarginals marginals_;
  std::vector<Node> nodes_;
  std::vector<ScanRef> scans_;
  ScanPoints points_;  // current scan
  std::vector<MapPoint> map_points_;
  struct PendingClosure {
    PoseGraphEdge edge;
    int node = 0;  // node whose search found it
  };
  std::vector<PendingClosure> pending_;
  core::Pose2D last_pose_;  // map pose of the previous scan
  core::Pose2D last_odom_;  // laser odometry of the previous scan
  std::uint64_t graph_version_ = 0;
  SlamStatistics stats_;
};

}  // namespace incline::maps::slam2d
