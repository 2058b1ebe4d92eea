#include "maps/slam2d/scan_matcher.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <Eigen/Cholesky>
#include <Eigen/LU>

namespace incline::maps::slam2d {

const char* to_string(MatchStatus s) noexcept {
  switch (s) {
    case MatchStatus::kOk:
      return "ok";
    case MatchStatus::kTooFewPoints:
      return "too_few_points";
    case MatchStatus::kEmptyMap:
      return "empty_map";
    case MatchStatus::kBelowMinScore:
      return "below_min_score";
    case MatchStatus::kAmbiguous:
      return "ambiguous";
  }
  return "unknown";
}

namespace {

// The lattice search starts with this fraction of min_score as the bar to beat, so windows
// with no acceptable pose are pruned at the top levels (the refined score decides after).
constexpr double kLatticeBarFraction = 0.75;
constexpr int kMaxLevels = 12;

int ceil_log2(int v) {
  int h = 0;
  while ((1 << h) < v) ++h;
  return h;
}

}  // namespace

ScanMatcher::ScanMatcher(const ScanMatcherOptions& options) : options_(options) {}

int ScanMatcher::levels_needed(double resolution_m, const SearchWindow& window) noexcept {
  const int w = static_cast<int>(std::ceil(std::max(0.0, window.linear_m) / resolution_m));
  return std::min(kMaxLevels, ceil_log2(2 * w + 1) + 1);
}

double ScanMatcher::score(const ScanPoints& scan, const core::Pose2D& pose,
                          const CorrelationGrid& map) noexcept {
  if (scan.size() == 0) return 0.0;
  const double c = std::cos(pose.yaw_rad);
  const double s = std::sin(pose.yaw_rad);
  double sum = 0.0;
  for (const auto& p : scan.points) {
    sum += map.likelihood({pose.x_m + c * p.x() - s * p.y(), pose.y_m + s * p.x() + c * p.y()});
  }
  return sum / scan.size();
}

void ScanMatcher::query_region(const ScanPoints& scan, const core::Pose2D& prior,
                               const SearchWindow& window, Eigen::Vector2d& lo,
                               Eigen::Vector2d& hi) noexcept {
  lo = Eigen::Vector2d::Constant(std::numeric_limits<double>::max());
  hi = -lo;
  // Five headings across the window; between them a point strays from the chord by at most
  // r(1 - cos(w/8)), covered by the margin below for the windows in use.
  constexpr int kSamples = 5;
  for (int k = 0; k < kSamples; ++k) {
    const double yaw = prior.yaw_rad + window.angular_rad * (2.0 * k / (kSamples - 1) - 1.0);
    const double c = std::cos(yaw);
    const double s = std::sin(yaw);
    for (const auto& p : scan.points) {
      const Eigen::Vector2d q(prior.x_m + c * p.x() - s * p.y(), prior.y_m + s * p.x() + c * p.y());
      lo = lo.cwiseMin(q);
      hi = hi.cwiseMax(q);
    }
  }
  // An empty scan queries nothing but the robot's own position (and never an infinite box).
  if (scan.points.empty()) lo = hi = Eigen::Vector2d(prior.x_m, prior.y_m);
  const double w = window.angular_rad / (kSamples - 1);
  const double margin = window.linear_m + scan.max_point_range_m * (1.0 - std::cos(w)) + 0.1;
  lo.array() -= margin;
  hi.array() += margin;
}

void ScanMatcher::discretize(const ScanPoints& scan, const core::Pose2D& prior,
                             const CorrelationGrid& map, const SearchWindow& window) {
  resolution_ = map.resolution_m();
  window_cells_ = std::max(0, static_cast<int>(std::ceil(window.linear_m / resolution_)));
  const double reach = std::max(1.0, scan.max_point_range_m);
  // The rotation that moves the farthest point by one cell.
  double step =
      std::acos(std::clamp(1.0 - resolution_ * resolution_ / (2.0 * reach * reach), -1.0, 1.0));
  step = std::clamp(step, options_.min_angular_step_rad, options_.max_angular_step_rad);
  const int half =
      window.angular_rad > 0.0 ? static_cast<int>(std::ceil(window.angular_rad / step)) : 0;
  angular_step_ = half > 0 ? window.angular_rad / half : 0.0;
  angles_ = 2 * half + 1;
  points_ = scan.size();
  inv_norm_ = 1.0f / (255.0f * static_cast<float>(std::max(1, points_)));
  cells_.resize(static_cast<std::size_t>(angles_) * static_cast<std::size_t>(points_) * 2);
  for (int a = 0; a < angles_; ++a) {
    const double yaw = prior.yaw_rad + (a - half) * angular_step_;
    const double c = std::cos(yaw);
    const double s = std::sin(yaw);
    int* out = cells_.data() + static_cast<std::size_t>(a) * static_cast<std::size_t>(points_) * 2;
    for (int i = 0; i < points_; ++i) {
      const Eigen::Vector2d& p = scan.points[static_cast<std::size_t>(i)];
      out[2 * i] = map.cell_x(prior.x_m + c * p.x() - s * p.y());
      out[2 * i + 1] = map.cell_y(prior.y_m + s * p.x() + c * p.y());
    }
  }
}

float ScanMatcher::bound(const CorrelationGrid& map, int level, const Candidate& c) const noexcept {
  const std::uint8_t* table = map.level_data(level);
  const auto w = static_cast<unsigned>(map.width());
  const auto h = static_cast<unsigned>(map.height());
  const int* cell =
      cells_.data() + static_cast<std::size_t>(c.angle) * static_cast<std::size_t>(points_) * 2;
  std::uint32_t sum = 0;
  for (int i = 0; i < points_; ++i) {
    const auto x = static_cast<unsigned>(cell[2 * i] + c.dx);
    const auto y = static_cast<unsigned>(cell[2 * i + 1] + c.dy);
    if (x < w && y < h) sum += table[static_cast<std::size_t>(y) * w + x];
  }
  // Smallest prior penalty over the translations this candidate covers.
  const int span = (1 << level) - 1;
  auto closest = [&](int lo) {
    const int hi = std::min(lo + span, window_cells_);
    return (lo <= 0 && hi >= 0) ? 0 : std::min(std::abs(lo), std::abs(hi));
  };
  const double mx = closest(c.dx) * resolution_;
  const double my = closest(c.dy) * resolution_;
  const double yaw = (c.angle - (angles_ - 1) / 2) * angular_step_;
  const double penalty = options_.prior_linear_weight_per_m2 * (mx * mx + my * my) +
                         options_.prior_angular_weight_per_rad2 * yaw * yaw;
  return static_cast<float>(sum) * inv_norm_ - static_cast<float>(penalty);
}

bool ScanMatcher::excluded(const Candidate& c, int level) const noexcept {
  const double dyaw = std::abs(c.angle - exclusion_centre_.angle) * angular_step_;
  if (dyaw >= options_.ambiguity_exclusion_rad) return false;
  // Every translation of the candidate lies within the exclusion radius.
  const int span = (1 << level) - 1;
  const double fx = std::max(std::abs(c.dx - exclusion_centre_.dx),
                             std::abs(std::min(c.dx + span, window_cells_) - exclusion_centre_.dx));
  const double fy = std::max(std::abs(c.dy - exclusion_centre_.dy),
                             std::abs(std::min(c.dy + span, window_cells_) - exclusion_centre_.dy));
  const double r = options_.ambiguity_exclusion_m / resolution_;
  return fx * fx + fy * fy < r * r;
}

void ScanMatcher::search(const CorrelationGrid& map, int level, std::vector<Candidate>& candidates,
                         float& best, Candidate& best_candidate, bool exclude, bool stop_at_first) {
  for (const Candidate& c : candidates) {
    if (c.score <= best) break;  // sorted: nothing below can win
    if (exclude && excluded(c, level)) continue;
    if (level == 0) {
      best = c.score;
      best_candidate = c;
      if (stop_at_first) return;
      continue;
    }
    auto& children = level_buffers_[static_cast<std::size_t>(level - 1)];
    children.clear();
    const int half = 1 << (level - 1);
    for (int ox = 0; ox <= half; ox += half) {
      for (int oy = 0; oy <= half; oy += half) {
        Candidate child{c.angle, c.dx + ox, c.dy + oy, 0.0f};
        if (child.dx > window_cells_ || child.dy > window_cells_) continue;
        child.score = bound(map, level - 1, child);
        ++evaluations_;
        if (child.score > best) children.push_back(child);
      }
    }
    std::sort(children.begin(), children.end(),
              [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
    const float before = best;
    search(map, level - 1, children, best, best_candidate, exclude, stop_at_first);
    if (stop_at_first && best > before) return;
  }
}

MatchResult ScanMatcher::match(const ScanPoints& scan, const core::Pose2D& prior,
                               const CorrelationGrid& map, const SearchWindow& window) {
  MatchResult result;
  result.pose = prior;
  result.points = scan.size();
  if (scan.size() < options_.min_points) {
    result.status = MatchStatus::kTooFewPoints;
    return result;
  }
  if (map.empty()) {
    result.status = MatchStatus::kEmptyMap;
    return result;
  }
  discretize(scan, prior, map, window);
  evaluations_ = 0;
  const int top = options_.exhaustive_search
                      ? 0
                      : std::max(0, std::min(map.levels(), levels_needed(resolution_, window)) - 1);
  if (level_buffers_.size() < static_cast<std::size_t>(top + 1)) {
    level_buffers_.resize(static_cast<std::size_t>(top + 1));
  }
  auto& roots = level_buffers_[static_cast<std::size_t>(top)];
  roots.clear();
  const int stride = 1 << top;
  for (int a = 0; a < angles_; ++a) {
    for (int dx = -window_cells_; dx <= window_cells_; dx += stride) {
      for (int dy = -window_cells_; dy <= window_cells_; dy += stride) {
        Candidate c{a, dx, dy, 0.0f};
        c.score = bound(map, top, c);
        ++evaluations_;
        roots.push_back(c);
      }
    }
  }
  std::sort(roots.begin(), roots.end(),
            [](const Candidate& a, const Candidate& b) { return a.score > b.score; });
  float best = static_cast<float>(kLatticeBarFraction * options_.min_score);
  const float bar = best;
  Candidate winner;
  search(map, top, roots, best, winner, false, false);
  result.lattice_evaluations = evaluations_;
  if (best <= bar) {
    result.status = MatchStatus::kBelowMinScore;
    result.score = score(scan, prior, map);
    return result;
  }
  result.lattice_score = static_cast<double>(best);
  const int half = (angles_ - 1) / 2;
  result.pose = {prior.x_m + winner.dx * resolution_, prior.y_m + winner.dy * resolution_,
                 core::normalize_angle(prior.yaw_rad + (winner.angle - half) * angular_step_)};

  if (options_.ambiguity_ratio > 0.0) {
    // Re-sort the roots is not needed: they are still sorted; only the bar changes.
    exclusion_centre_ = winner;
    float rival = static_cast<float>(options_.ambiguity_ratio) * best;
    const float rival_bar = rival;
    Candidate other;
    search(map, top, roots, rival, other, true, true);
    if (rival > rival_bar) result.runner_up_score = static_cast<double>(rival);
    result.lattice_evaluations = evaluations_;
  }

  refine(scan, prior, map, result);
  result.score = score(scan, result.pose, map);
  if (result.runner_up_score > 0.0) {
    result.status = MatchStatus::kAmbiguous;
  } else {
    result.status =
        result.score >= options_.min_score ? MatchStatus::kOk : MatchStatus::kBelowMinScore;
  }
  return result;
}

void ScanMatcher::refine(const ScanPoints& scan, const core::Pose2D& prior,
                         const CorrelationGrid& map, MatchResult& result) const {
  const auto& mp = map.points();
  const double dmax2 = options_.refine_max_correspondence_m * options_.refine_max_correspondence_m;
  const double huber = options_.refine_huber_m;
  const double cos_normal = std::cos(options_.refine_max_normal_angle_rad);
  const double inv_var = 1.0 / (options_.point_std_m * options_.point_std_m);
  Eigen::Matrix3d prior_info = Eigen::Matrix3d::Zero();
  prior_info(0, 0) = prior_info(1, 1) =
      1.0 / (options_.refine_prior_linear_std_m * options_.refine_prior_linear_std_m);
  prior_info(2, 2) =
      1.0 / (options_.refine_prior_angular_std_rad * options_.refine_prior_angular_std_rad);
  const Eigen::Vector3d start(result.pose.x_m, result.pose.y_m, result.pose.yaw_rad);
  Eigen::Vector3d x = start;
  const Eigen::Vector3d xp(prior.x_m, prior.y_m, prior.yaw_rad);

  Eigen::Matrix3d h_scan = Eigen::Matrix3d::Zero();
  double wr2 = 0.0;
  double wsum = 0.0;
  int inliers = 0;
  // One pass: correspondences and normal equations at x.
  auto linearize = [&](const Eigen::Vector3d& at, Eigen::Vector3d& g) {
    h_scan.setZero();
    g.setZero();
    wr2 = 0.0;
    wsum = 0.0;
    inliers = 0;
    const double c = std::cos(at.z());
    const double s = std::sin(at.z());
    for (int i = 0; i < scan.size(); ++i) {
      const auto k = static_cast<std::size_t>(i);
      const Eigen::Vector2d& p = scan.points[k];
      const Eigen::Vector2d q(at.x() + c * p.x() - s * p.y(), at.y() + s * p.x() + c * p.y());
      const int j = map.nearest_point(map.cell_x(q.x()), map.cell_y(q.y()));
      if (j < 0) continue;
      const MapPoint& m = mp[static_cast<std::size_t>(j)];
      const Eigen::Vector2d d = q - m.point;
      if (d.squaredNorm() > dmax2 || !m.has_normal) continue;
      if (scan.has_normal[k] != 0) {
        const Eigen::Vector2d& ns = scan.normals[k];
        const Eigen::Vector2d nw(c * ns.x() - s * ns.y(), s * ns.x() + c * ns.y());
        if (nw.dot(m.normal) < cos_normal) continue;
      }
      ++inliers;
      const double r = m.normal.dot(d);
      const Eigen::Vector3d jac(
          m.normal.x(), m.normal.y(),
          m.normal.dot(Eigen::Vector2d(-s * p.x() - c * p.y(), c * p.x() - s * p.y())));
      const double ar = std::abs(r);
      const double w = ar <= huber ? 1.0 : huber / ar;
      h_scan.noalias() += w * jac * jac.transpose();
      g.noalias() += w * r * jac;
      wr2 += w * r * r;
      wsum += w;
    }
  };

  Eigen::Vector3d g;
  int it = 0;
  const int iterations = options_.refine ? options_.refine_max_iterations : 0;
  for (; it < iterations; ++it) {
    linearize(x, g);
    if (inliers < 3) break;
    Eigen::Vector3d dprior = x - xp;
    dprior.z() = core::normalize_angle(dprior.z());
    const Eigen::Matrix3d h = h_scan * inv_var + prior_info;
    const Eigen::Vector3d b = g * inv_var + prior_info * dprior;
    const Eigen::Vector3d step = -h.ldlt().solve(b);
    if (!step.allFinite()) break;
    x += step;
    if (step.head<2>().norm() < 1e-5 && std::abs(step.z()) < 1e-6) {
      ++it;
      break;
    }
  }
  result.refine_iterations = it;
  const Eigen::Vector3d shift = x - start;
  const bool usable =
      it > 0 && inliers >= 3 && x.allFinite() &&
      shift.head<2>().norm() <= options_.refine_max_shift_m &&
      std::abs(core::normalize_angle(shift.z())) <= options_.refine_max_rotation_rad;
  if (usable) {
    result.pose = {x.x(), x.y(), core::normalize_angle(x.z())};
    result.refined = true;
  }
  // Statistics and covariance at the reported pose.
  linearize(Eigen::Vector3d(result.pose.x_m, result.pose.y_m, result.pose.yaw_rad), g);
  result.inlier_fraction = scan.size() > 0 ? static_cast<double>(inliers) / scan.size() : 0.0;
  result.residual_rms_m = wsum > 0.0 ? std::sqrt(wr2 / wsum) : 0.0;
  const double var = std::max(result.residual_rms_m * result.residual_rms_m,
                              options_.point_std_m * options_.point_std_m);
  Eigen::Matrix3d info = h_scan / (options_.covariance_scale * var);
  info(0, 0) += 1.0 / (options_.max_linear_std_m * options_.max_linear_std_m);
  info(1, 1) += 1.0 / (options_.max_linear_std_m * options_.max_linear_std_m);
  info(2, 2) += 1.0 / (options_.max_angular_std_rad * options_.max_angular_std_rad);
  Eigen::Matrix3d cov = info.inverse();
  cov(0, 0) += options_.min_linear_std_m * options_.min_linear_std_m;
  cov(1, 1) += options_.min_linear_std_m * options_.min_linear_std_m;
  cov(2, 2) += options_.min_angular_std_rad * options_.min_angular_std_rad;
  result.covariance = cov;
}

}  // namespace incline::maps::slam2d
