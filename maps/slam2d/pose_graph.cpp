#include "maps/slam2d/pose_graph.h"

#include <cmath>
#include <stdexcept>

#include <Eigen/Dense>
#include <Eigen/SparseCholesky>
#include <Eigen/SparseCore>

namespace incline::maps::slam2d {

const char* to_string(EdgeKind k) noexcept {
  switch (k) {
    case EdgeKind::kOdometry:
      return "odometry";
    case EdgeKind::kScanMatch:
      return "scan_match";
    case EdgeKind::kLoopClosure:
      return "loop_closure";
  }
  return "unknown";
}

const char* to_string(SpaStatus s) noexcept {
  switch (s) {
    case SpaStatus::kConverged:
      return "converged";
    case SpaStatus::kMaxIterations:
      return "max_iterations";
    case SpaStatus::kNothingToOptimize:
      return "nothing_to_optimize";
    case SpaStatus::kDisconnected:
      return "disconnected";
    case SpaStatus::kSolverFailed:
      return "solver_failed";
  }
  return "unknown";
}

namespace {

using SparseMatrix = Eigen::SparseMatrix<double>;
using Triplet = Eigen::Triplet<double>;

Eigen::Matrix2d rot(double yaw) {
  const double c = std::cos(yaw);
  const double s = std::sin(yaw);
  Eigen::Matrix2d r;
  r << c, -s, s, c;
  return r;
}

void add_block(std::vector<Triplet>& t, int r, int c, const Eigen::Matrix3d& m) {
  for (int i = 0; i < 3; ++i) {
    for (int j = 0; j < 3; ++j) t.emplace_back(3 * r + i, 3 * c + j, m(i, j));
  }
}

}  // namespace

int PoseGraph::variable_map(std::vector<int>& var) const {
  var.assign(fixed_.size(), -1);
  int n = 0;
  for (std::size_t i = 0; i < fixed_.size(); ++i) {
    if (fixed_[i] == 0) var[i] = n++;
  }
  return n;
}

int PoseGraph::add_node(const core::Pose2D& pose) {
  poses_.push_back(pose);
  fixed_.push_back(poses_.size() == 1 ? 1 : 0);
  return static_cast<int>(poses_.size()) - 1;
}

int PoseGraph::add_edge(const PoseGraphEdge& edge) {
  if (edge.from < 0 || edge.to < 0 || edge.from >= node_count() || edge.to >= node_count() ||
      edge.from == edge.to) {
    throw std::out_of_range("PoseGraph::add_edge: bad node index");
  }
  edges_.push_back(edge);
  return static_cast<int>(edges_.size()) - 1;
}

void PoseGraph::set_fixed(int node, bool fixed) {
  fixed_[static_cast<std::size_t>(node)] = fixed ? 1 : 0;
}

void PoseGraph::jacobians(const PoseGraphEdge& e, Eigen::Vector3d& err, Eigen::Matrix3d& a,
                          Eigen::Matrix3d& b) const {
  const core::Pose2D& xi = poses_[static_cast<std::size_t>(e.from)];
  const core::Pose2D& xj = poses_[static_cast<std::size_t>(e.to)];
  const Eigen::Matrix2d rz_t = rot(e.measurement.yaw_rad).transpose();
  const Eigen::Matrix2d ri_t = rot(xi.yaw_rad).transpose();
  const double c = std::cos(xi.yaw_rad);
  const double s = std::sin(xi.yaw_rad);
  Eigen::Matrix2d dri_t;  // d(Ri^T)/dyaw_i
  dri_t << -s, c, -c, -s;
  const Eigen::Vector2d dt(xj.x_m - xi.x_m, xj.y_m - xi.y_m);
  const Eigen::Vector2d tz(e.measurement.x_m, e.measurement.y_m);
  err.head<2>() = rz_t * (ri_t * dt - tz);
  err.z() = core::normalize_angle(xj.yaw_rad - xi.yaw_rad - e.measurement.yaw_rad);
  const Eigen::Matrix2d m = rz_t * ri_t;
  a.setZero();
  b.setZero();
  a.topLeftCorner<2, 2>() = -m;
  a.block<2, 1>(0, 2) = rz_t * dri_t * dt;
  a(2, 2) = -1.0;
  b.topLeftCorner<2, 2>() = m;
  b(2, 2) = 1.0;
}

Eigen::Vector3d PoseGraph::edge_error(int e) const {
  Eigen::Vector3d err;
  Eigen::Matrix3d a;
  Eigen::Matrix3d b;
  jacobians(edges_[static_cast<std::size_t>(e)], err, a, b);
  return err;
}

double PoseGraph::edge_chi2(int e) const {
  const Eigen::Vector3d err = edge_error(e);
  return err.dot(edges_[static_cast<std::size_t>(e)].information * err);
}

double PoseGraph::total_chi2() const {
  double sum = 0.0;
  for (int e = 0; e < edge_count(); ++e) {
    if (edges_[static_cast<std::size_t>(e)].active) sum += edge_chi2(e);
  }
  return sum;
}

double PoseGraph::robust_weight(const PoseGraphEdge& e, double chi2,
                                const SpaOptions& options) const noexcept {
  if (e.kind != EdgeKind::kLoopClosure || options.loop_huber_sigma <= 0.0) return 1.0;
  const double r = std::sqrt(chi2);
  return r <= options.loop_huber_sigma ? 1.0 : options.loop_huber_sigma / r;
}

double PoseGraph::cost(const SpaOptions& options) const {
  double sum = 0.0;
  const double k = options.loop_huber_sigma;
  for (int i = 0; i < edge_count(); ++i) {
    const auto& e = edges_[static_cast<std::size_t>(i)];
    if (!e.active) continue;
    const double chi2 = edge_chi2(i);
    if (e.kind == EdgeKind::kLoopClosure && k > 0.0 && chi2 > k * k) {
      sum += 2.0 * k * std::sqrt(chi2) - k * k;
    } else {
      sum += chi2;
    }
  }
  return sum;
}

bool PoseGraph::connected() const {
  const auto n = poses_.size();
  std::vector<std::vector<int>> adj(n);
  for (const auto& e : edges_) {
    if (!e.active) continue;
    adj[static_cast<std::size_t>(e.from)].push_back(e.to);
    adj[static_cast<std::size_t>(e.to)].push_back(e.from);
  }
  std::vector<unsigned char> seen(n, 0);
  std::vector<int> stack;
  for (std::size_t i = 0; i < n; ++i) {
    if (fixed_[i] != 0) {
      seen[i] = 1;
      stack.push_back(static_cast<int>(i));
    }
  }
  while (!stack.empty()) {
    const int v = stack.back();
    stack.pop_back();
    for (int w : adj[static_cast<std::size_t>(v)]) {
      if (seen[static_cast<std::size_t>(w)] == 0) {
        seen[static_cast<std::size_t>(w)] = 1;
        stack.push_back(w);
      }
    }
  }
  for (unsigned char s : seen) {
    if (s == 0) return false;
  }
  return true;
}

SpaResult PoseGraph::optimize(const SpaOptions& options) {
  SpaResult result;
  std::vector<int> var;
  const int n = variable_map(var);
  int active = 0;
  for (const auto& e : edges_) active += e.active ? 1 : 0;
  if (n == 0 || active == 0) return result;
  if (!connected()) {
    result.status = SpaStatus::kDisconnected;
    return result;
  }
  const int dim = 3 * n;

  double current = cost(options);
  result.initial_cost = current;
  result.final_cost = current;
  double lambda = options.initial_lambda;
  Eigen::SimplicialLDLT<SparseMatrix> solver;
  bool analyzed = false;
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(active) * 36 + static_cast<std::size_t>(dim));
  result.status = SpaStatus::kMaxIterations;

  for (int iter = 0; iter < options.max_iterations; ++iter) {
    triplets.clear();
    // Explicit zeros keep every diagonal entry in the pattern (the damping writes there).
    for (int k = 0; k < dim; ++k) triplets.emplace_back(k, k, 0.0);
    Eigen::VectorXd g = Eigen::VectorXd::Zero(dim);
    for (const auto& e : edges_) {
      if (!e.active) continue;
      Eigen::Vector3d err;
      Eigen::Matrix3d a;
      Eigen::Matrix3d b;
      jacobians(e, err, a, b);
      const double w = robust_weight(e, err.dot(e.information * err), options);
      const Eigen::Matrix3d info = w * e.information;
      const int vi = var[static_cast<std::size_t>(e.from)];
      const int vj = var[static_cast<std::size_t>(e.to)];
      if (vi >= 0) {
        add_block(triplets, vi, vi, a.transpose() * info * a);
        g.segment<3>(3 * vi) += a.transpose() * info * err;
      }
      if (vj >= 0) {
        add_block(triplets, vj, vj, b.transpose() * info * b);
        g.segment<3>(3 * vj) += b.transpose() * info * err;
      }
      if (vi >= 0 && vj >= 0) {
        const Eigen::Matrix3d ab = a.transpose() * info * b;
        add_block(triplets, vi, vj, ab);
        add_block(triplets, vj, vi, ab.transpose());
      }
    }
    SparseMatrix h(dim, dim);
    h.setFromTriplets(triplets.begin(), triplets.end());
    const Eigen::VectorXd diag = h.diagonal();
    const std::vector<core::Pose2D> saved = poses_;
    bool improved = false;
    while (lambda <= options.max_lambda) {
      SparseMatrix hl = h;
      for (int k = 0; k < dim; ++k) hl.coeffRef(k, k) += lambda * std::max(diag(k), 1e-9);
      if (!analyzed) {
        solver.analyzePattern(hl);
        analyzed = true;
      }
      solver.factorize(hl);
      if (solver.info() != Eigen::Success) {
        lambda *= 10.0;
        continue;
      }
      const Eigen::VectorXd delta = -solver.solve(g);
      if (!delta.allFinite()) {
        lambda *= 10.0;
        continue;
      }
      for (std::size_t i = 0; i < poses_.size(); ++i) {
        const int v = var[i];
        if (v < 0) continue;
        auto& p = poses_[i];
        p.x_m = saved[i].x_m + delta(3 * v);
        p.y_m = saved[i].y_m + delta(3 * v + 1);
        p.yaw_rad = core::normalize_angle(saved[i].yaw_rad + delta(3 * v + 2));
      }
      const double next = cost(options);
      if (next < current) {
        const double decrease = (current - next) / std::max(current, 1e-12);
        current = next;
        lambda = std::max(lambda / 10.0, 1e-12);
        improved = true;
        result.iterations = iter + 1;
        if (decrease < options.min_relative_decrease) result.status = SpaStatus::kConverged;
        break;
      }
      poses_ = saved;
      lambda *= 10.0;
    }
    if (!improved) {
      // No step lowers the cost: at a minimum (or the system cannot be solved at all).
      result.status = analyzed && solver.info() == Eigen::Success ? SpaStatus::kConverged
                                                                  : SpaStatus::kSolverFailed;
      break;
    }
    if (result.status == SpaStatus::kConverged) break;
  }
  result.final_cost = current;
  return result;
}

PoseGraphMarginals::PoseGraphMarginals() = default;
PoseGraphMarginals::~PoseGraphMarginals() = default;

bool PoseGraphMarginals::compute(const PoseGraph& graph) {
  graph_ = &graph;
  ok_ = false;
  const int n = graph.variable_map(var_);
  dim_ = 3 * n;
  if (n == 0) {
    ok_ = true;  // everything fixed: zero covariance
    return true;
  }
  std::vector<Triplet> triplets;
  triplets.reserve(static_cast<std::size_t>(graph.edge_count()) * 36 +
                   static_cast<std::size_t>(dim_));
  for (int k = 0; k < dim_; ++k) triplets.emplace_back(k, k, 0.0);
  for (const auto& e : graph.edges()) {
    if (!e.active) continue;
    Eigen::Vector3d err;
    Eigen::Matrix3d a;
    Eigen::Matrix3d b;
    graph.jacobians(e, err, a, b);
    const int vi = var_[static_cast<std::size_t>(e.from)];
    const int vj = var_[static_cast<std::size_t>(e.to)];
    if (vi >= 0) add_block(triplets, vi, vi, a.transpose() * e.information * a);
    if (vj >= 0) add_block(triplets, vj, vj, b.transpose() * e.information * b);
    if (vi >= 0 && vj >= 0) {
      const Eigen::Matrix3d ab = a.transpose() * e.information * b;
      add_block(triplets, vi, vj, ab);
      add_block(triplets, vj, vi, ab.transpose());
    }
  }
  SparseMatrix h(dim_, dim_);
  h.setFromTriplets(triplets.begin(), triplets.end());
  if (!solver_) solver_ = std::make_unique<Eigen::SimplicialLDLT<SparseMatrix>>();
  solver_->compute(h);
  if (solver_->info() != Eigen::Success) return false;
  // LDLT succeeds on semi-definite matrices too: a zero pivot means a disconnected node.
  if ((solver_->vectorD().array() <= 0.0).any()) return false;
  ok_ = true;
  return true;
}

Eigen::Matrix3d PoseGraphMarginals::edge_covariance(const PoseGraphEdge& candidate) const {
  Eigen::Vector3d err;
  Eigen::Matrix3d a;
  Eigen::Matrix3d b;
  graph_->jacobians(candidate, err, a, b);
  const int vi = var_[static_cast<std::size_t>(candidate.from)];
  const int vj = var_[static_cast<std::size_t>(candidate.to)];
  if (dim_ == 0 || (vi < 0 && vj < 0)) return Eigen::Matrix3d::Zero();
  Eigen::MatrixXd rhs = Eigen::MatrixXd::Zero(dim_, 6);
  if (vi >= 0) rhs.block<3, 3>(3 * vi, 0).setIdentity();
  if (vj >= 0) rhs.block<3, 3>(3 * vj, 3).setIdentity();
  const Eigen::MatrixXd cols = solver_->solve(rhs);
  Eigen::Matrix<double, 6, 6> cov = Eigen::Matrix<double, 6, 6>::Zero();
  if (vi >= 0) {
    cov.block<3, 3>(0, 0) = cols.block<3, 3>(3 * vi, 0);
    if (vj >= 0) cov.block<3, 3>(0, 3) = cols.block<3, 3>(3 * vi, 3);
  }
  if (vj >= 0) {
    cov.block<3, 3>(3, 3) = cols.block<3, 3>(3 * vj, 3);
    if (vi >= 0) cov.block<3, 3>(3, 0) = cols.block<3, 3>(3 * vj, 0);
  }
  Eigen::Matrix<double, 3, 6> j;
  j << a, b;
  const Eigen::Matrix3d s = j * cov * j.transpose();
  return 0.5 * (s + s.transpose());
}

double PoseGraphMarginals::innovation_chi2(const PoseGraphEdge& candidate) const {
  if (!ok_ || graph_ == nullptr) return -1.0;
  Eigen::Vector3d err;
  Eigen::Matrix3d a;
  Eigen::Matrix3d b;
  graph_->jacobians(candidate, err, a, b);
  const Eigen::Matrix3d s = edge_covariance(candidate) + candidate.information.inverse();
  if (!s.allFinite()) return -1.0;
  return err.dot((0.5 * (s + s.transpose())).ldlt().solve(err));
}

}  // namespace incline::maps::slam2d
