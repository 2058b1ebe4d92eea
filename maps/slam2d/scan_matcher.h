#pragma once
// Correlative scan matching (Olson, "Real-time correlative scan matching", ICRA 2009), the
// approach of Karto: a scan is matched against the lookup table of a local map over a window
// of poses around a prior (the odometry prediction). The window is searched exhaustively but
// coarse to fine by branch and bound over max-pooled tables (exact: the best lattice pose is
// found, not an approximation of it), with a penalty for leaving the prior. The lattice pose
// is then refined off the lattice by Gauss-Newton on point-to-line distances to the map
// points, and the covariance is the Laplace approximation of the match at its peak (the
// curvature of the fit, scaled by the residuals), so a corridor reports its long axis as
// uncertain. A second, optional search looks for a rival peak elsewhere in the window:
// loop closures in repetitive buildings are rejected when the best match is not unique.
//
// Not real-time safe (the map/plan thread runs it): buffers are reused across calls, so after
// warm-up a match with windows and scans no larger than before allocates nothing. Work is
// bounded by the window, the angular step and the number of points.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/common/pose2d.h"
#include "maps/slam2d/correlation_grid.h"
#include "maps/slam2d/scan_points.h"

namespace incline::maps::slam2d {

struct ScanMatcherOptions {
  // --- search window around the prior ---
  double linear_window_m = 0.3;      ///< ± along x and y
  double angular_window_rad = 0.26;  ///< ± (15°)
  /// The angular step is the one that moves the farthest point by one cell, kept within
  /// these bounds.
  double min_angular_step_rad = 0.001;
  double max_angular_step_rad = 0.0175;
  /// Penalty on leaving the prior, in score units (score ∈ [0, 1]) per m² and per rad².
  double prior_linear_weight_per_m2 = 0.1;
  double prior_angular_weight_per_rad2 = 0.1;
  /// Accepted when the mean likelihood of the points at the refined pose reaches this.
  double min_score = 0.30;
  int min_points = 20;  ///< fewer usable points than this → kTooFewPoints
  /// Scores every lattice pose at the finest level instead of branch and bound: the
  /// reference the fast search is tested against (same result, far more work).
  bool exhaustive_search = false;

  // --- refinement (Gauss-Newton on point-to-line distances) ---
  bool refine = true;
  int refine_max_iterations = 15;
  double refine_max_correspondence_m = 0.15;  ///< farther pairs are outliers
  double refine_huber_m = 0.02;               ///< residuals beyond this are down-weighted
  /// Pairs whose normals differ by more than this are not the same surface (e.g. two sides
  /// of a thin wall).
  double refine_max_normal_angle_rad = 0.8;
  /// The refinement may not leave the lattice pose by more than this (else it is not used).
  double refine_max_shift_m = 0.15;
  double refine_max_rotation_rad = 0.05;
  /// Prior on the refined pose (odometry), as standard deviations; keeps degenerate scenes
  /// (a corridor) at the prediction along their free direction.
  double refine_prior_linear_std_m = 0.3;
  double refine_prior_angular_std_rad = 0.2;

  // --- covariance ---
  double point_std_m = 0.01;  ///< floor of the per-point residual std
  /// Neighbouring beams' errors are correlated (shared surface, shared pose of the map
  /// scans): the Laplace covariance is multiplied by this.
  double covariance_scale = 20.0;
  double min_linear_std_m = 0.01;      ///< added in quadrature
  double min_angular_std_rad = 0.003;  ///< added in quadrature
  double max_linear_std_m = 1.0;       ///< unobservable directions saturate here
  double max_angular_std_rad = 0.3;

  // --- uniqueness (0 disables) ---
  /// A match is kAmbiguous when a lattice pose farther than the exclusion distance (or angle)
  /// from the best scores at least this fraction of the best coarse score.
  double ambiguity_ratio = 0.0;
  double ambiguity_exclusion_m = 0.4;
  double ambiguity_exclusion_rad = 0.1;
};

/// Half-widths of a search window around the prior.
struct SearchWindow {
  double linear_m = 0.3;
  double angular_rad = 0.26;
};

enum class MatchStatus {
  kOk,
  kTooFewPoints,   ///< the scan has fewer usable points than min_points
  kEmptyMap,       ///< the local map has no points
  kBelowMinScore,  ///< best pose scores below min_score (pose still reported)
  kAmbiguous,      ///< another peak in the window scores nearly as well
};

[[nodiscard]] const char* to_string(MatchStatus s) noexcept;

struct MatchResult {
  MatchStatus status = MatchStatus::kEmptyMap;
  core::Pose2D pose;  ///< the sensor pose in the map frame
  /// Covariance of (x, y, yaw) in the map frame (m², m·rad, rad²).
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Identity();
  double score = 0.0;            ///< mean likelihood of the points at `pose`, 0..1
  double lattice_score = 0.0;    ///< best score of the lattice search (with the prior penalty)
  double runner_up_score = 0.0;  ///< best rival peak found (when the check ran)
  double inlier_fraction = 0.0;  ///< points with a correspondence within the max distance
  double residual_rms_m = 0.0;   ///< point-to-line RMS of the inliers
  int points = 0;
  int refine_iterations = 0;
  bool refined = false;
  std::int64_t lattice_evaluations = 0;  ///< scored candidates (work done)
};

class ScanMatcher {
 public:
  explicit ScanMatcher(const ScanMatcherOptions& options = {});

  [[nodiscard]] const ScanMatcherOptions& options() const noexcept { return options_; }

  /// The window of the options.
  [[nodiscard]] SearchWindow window() const noexcept {
    return {options_.linear_window_m, options_.angular_window_rad};
  }

  /// Levels the correlation grid needs for a window (pass to build()).
  [[nodiscard]] static int levels_needed(double resolution_m, const SearchWindow& window) noexcept;
  [[nodiscard]] int levels_needed(double resolution_m) const noexcept {
    return levels_needed(resolution_m, window());
  }

  /// World box the scan's points can reach from `prior` within the window (a map grid needs
  /// to cover only this). Allocates nothing.
  static void query_region(const ScanPoints& scan, const core::Pose2D& prior,
                           const SearchWindow& window, Eigen::Vector2d& lo,
                           Eigen::Vector2d& hi) noexcept;

  /// Matches `scan` (sensor frame) against `map` around `prior` within the options' window.
  /// Not real-time safe.
  MatchResult match(const ScanPoints& scan, const core::Pose2D& prior, const CorrelationGrid& map) {
    return match(scan, prior, map, window());
  }
  /// Same within another window (e.g. one sized from the pose graph's uncertainty).
  MatchResult match(const ScanPoints& scan, const core::Pose2D& prior, const CorrelationGrid& map,
                    const SearchWindow& window);

  /// Mean likelihood of the scan's points at `pose` (0..1). Not real-time safe only because
  /// it is a member of this class; it allocates nothing.
  [[nodiscard]] static double score(const ScanPoints& scan, const core::Pose2D& pose,
                                    const CorrelationGrid& map) noexcept;

 private:
  struct Candidate {
    int angle = 0;
    int dx = 0;
    int dy = 0;
    float score = 0.0f;
  };

  void discretize(const ScanPoints& scan, const core::Pose2D& prior, const CorrelationGrid& map,
                  const SearchWindow& window);
  float bound(const CorrelationGrid& map, int level, const Candidate& c) const noexcept;
  void search(const CorrelationGrid& map, int level, std::vector<Candidate>& candidates,
              float& best, Candidate& best_candidate, bool exclude, bool stop_at_first);
  [[nodiscard]] bool excluded(const Candidate& c, int level) const noexcept;
  /// Gauss-Newton refinement (when enabled) and the statistics and covariance at the result.
  void refine(const ScanPoints& scan, const core::Pose2D& prior, const CorrelationGrid& map,
              MatchResult& result) const;

  ScanMatcherOptions options_;
  // Per-search state.
  int window_cells_ = 0;
  int angles_ = 0;
  double angular_step_ = 0.0;
  double resolution_ = 0.05;
  int points_ = 0;
  float inv_norm_ = 0.0f;
  std::vector<int> cells_;  // angle-major: angles × points × (x, y)
  std::vector<std::vector<Candidate>> level_buffers_;
  Candidate exclusion_centre_;
  std::int64_t evaluations_ = 0;
};

}  // namespace incline::maps::slam2d
