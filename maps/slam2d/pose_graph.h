#pragma once
// A 2D pose graph and Sparse Pose Adjustment (Konolige et al., "Efficient Sparse Pose
// Adjustment for 2D Mapping", IROS 2010): Levenberg-Marquardt on the node poses (x, y, yaw)
// with the sparse normal equations solved by Eigen's sparse Cholesky (SimplicialLDLT, AMD
// ordering). Node 0 (or any node marked fixed) holds the gauge.
//
// Edge error: e = t2v(Z⁻¹ · (Xi⁻¹ · Xj)), the residual of the measured pose Z of j in i's
// frame, expressed in the measurement's frame; cost Σ ρ(eᵀ Ω e). Loop-closure edges may use a
// Huber kernel ρ so that one bad edge pulls with bounded force.
//
// Not real-time safe (allocates; the map/plan thread runs it). An optimisation's work is
// bounded by max_iterations × one sparse factorisation (linear in the graph size for the
// banded graphs of a building).

#include <cstdint>
#include <memory>
#include <vector>

#include <Eigen/Core>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

#include "core/common/pose2d.h"

namespace incline::maps::slam2d {

enum class EdgeKind : std::uint8_t {
  kOdometry,     ///< wheel odometry between consecutive nodes
  kScanMatch,    ///< sequential scan match against the local map
  kLoopClosure,  ///< match against an older part of the map
};

[[nodiscard]] const char* to_string(EdgeKind k) noexcept;

struct PoseGraphEdge {
  int from = 0;
  int to = 0;
  core::Pose2D measurement;  ///< pose of `to` in the frame of `from`
  Eigen::Matrix3d information = Eigen::Matrix3d::Identity();  ///< inverse covariance (x, y, yaw)
  EdgeKind kind = EdgeKind::kOdometry;
  bool active = true;  ///< inactive edges are kept (for reports) but not optimised
};

struct SpaOptions {
  int max_iterations = 20;
  double initial_lambda = 1e-5;         ///< LM damping, relative to the diagonal of H
  double max_lambda = 1e8;              ///< give up raising the damping beyond this
  double min_relative_decrease = 1e-6;  ///< converged when the cost falls by less
  /// Huber width on √χ² of loop-closure edges (0 = plain least squares).
  double loop_huber_sigma = 0.0;
};

enum class SpaStatus {
  kConverged,
  kMaxIterations,
  kNothingToOptimize,  ///< no free node or no active edge
  kDisconnected,       ///< a free node is not joined to a fixed one by active edges
  kSolverFailed,       ///< the normal equations could not be solved
};

[[nodiscard]] const char* to_string(SpaStatus s) noexcept;

struct SpaResult {
  SpaStatus status = SpaStatus::kNothingToOptimize;
  int iterations = 0;
  double initial_cost = 0.0;
  double final_cost = 0.0;
};

class PoseGraph {
 public:
  /// Adds a node at `pose`; returns its index. The first node is fixed.
  int add_node(const core::Pose2D& pose);
  /// Adds an edge (indices must exist); returns its index.
  int add_edge(const PoseGraphEdge& edge);
  void set_fixed(int node, bool fixed);
  void set_edge_active(int edge, bool active) {
    edges_[static_cast<std::size_t>(edge)].active = active;
  }
  void set_pose(int node, const core::Pose2D& pose) {
    poses_[static_cast<std::size_t>(node)] = pose;
  }

  [[nodiscard]] int node_count() const noexcept { return static_cast<int>(poses_.size()); }
  [[nodiscard]] int edge_count() const noexcept { return static_cast<int>(edges_.size()); }
  [[nodiscard]] const core::Pose2D& pose(int node) const {
    return poses_[static_cast<std::size_t>(node)];
  }
  [[nodiscard]] const std::vector<core::Pose2D>& poses() const noexcept { return poses_; }
  void set_poses(const std::vector<core::Pose2D>& poses) { poses_ = poses; }
  [[nodiscard]] const PoseGraphEdge& edge(int e) const {
    return edges_[static_cast<std::size_t>(e)];
  }
  [[nodiscard]] const std::vector<PoseGraphEdge>& edges() const noexcept { return edges_; }

  /// Residual of an edge at the current poses.
  [[nodiscard]] Eigen::Vector3d edge_error(int e) const;
  /// eᵀ Ω e of an edge at the current poses (no kernel).
  [[nodiscard]] double edge_chi2(int e) const;
  /// Σ eᵀ Ω e over the active edges (no kernel).
  [[nodiscard]] double total_chi2() const;

  /// True when every free node is joined to a fixed node through active edges (else the
  /// optimisation has no unique solution).
  [[nodiscard]] bool connected() const;

  /// Runs SPA from the current poses (which it leaves untouched when the graph is not
  /// connected). Not real-time safe.
  SpaResult optimize(const SpaOptions& options = {});

  /// Residual of an edge at the current poses and its Jacobians with respect to the poses of
  /// `from` (a) and `to` (b), in the (x, y, yaw) parametrisation.
  void jacobians(const PoseGraphEdge& e, Eigen::Vector3d& err, Eigen::Matrix3d& a,
                 Eigen::Matrix3d& b) const;
  /// Variable index of each node in the normal equations (-1 for fixed nodes); returns the
  /// number of free nodes.
  int variable_map(std::vector<int>& var) const;

 private:
  [[nodiscard]] double cost(const SpaOptions& options) const;
  [[nodiscard]] double robust_weight(const PoseGraphEdge& e, double chi2,
                                     const SpaOptions& options) const noexcept;

  std::vector<core::Pose2D> poses_;
  std::vector<unsigned char> fixed_;
  std::vector<PoseGraphEdge> edges_;
};

/// Marginal covariances of a pose graph at its current poses, from one sparse Cholesky
/// factorisation of the information matrix (the inverse is never formed: each query solves
/// for the few columns it needs). Not real-time safe.
class PoseGraphMarginals {
 public:
  PoseGraphMarginals();
  ~PoseGraphMarginals();
  PoseGraphMarginals(const PoseGraphMarginals&) = delete;
  PoseGraphMarginals& operator=(const PoseGraphMarginals&) = delete;

  /// Factorises the graph's information matrix (active edges, no kernel) at its current
  /// poses. False when it is not positive definite. The graph must outlive the queries and
  /// not change between them.
  bool compute(const PoseGraph& graph);

  /// Covariance (3x3) of the residual of a candidate edge due to the uncertainty of the two
  /// poses it joins: J Σ Jᵀ with J its Jacobians. Excludes the edge's own covariance.
  [[nodiscard]] Eigen::Matrix3d edge_covariance(const PoseGraphEdge& candidate) const;

  /// Normalised innovation χ² of a candidate edge: its residual at the current poses weighed
  /// by the sum of its own covariance and edge_covariance(). Large values mean the graph is
  /// too sure of itself to believe the candidate. Negative when not computed.
  [[nodiscard]] double innovation_chi2(const PoseGraphEdge& candidate) const;

 private:
  const PoseGraph* graph_ = nullptr;
  std::vector<int> var_;
  int dim_ = 0;
  std::unique_ptr<Eigen::SimplicialLDLT<Eigen::SparseMatrix<double>>> solver_;
  bool ok_ = false;
};

}  // namespace incline::maps::slam2d
