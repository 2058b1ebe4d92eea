#pragma once
// Adaptive Monte Carlo localization as in ROS amcl (Fox 1999; Thrun et al., "Probabilistic
// Robotics" ch. 8): a particle filter over the robot's pose in the map with
//   - the differential odometry motion model (α1–α4, motion_model.h),
//   - the likelihood-field laser model on a precomputed distance field (likelihood_field.h),
//   - KLD-sampling of the particle count between min and max (kld_sampling.h),
//   - low-variance resampling every `resample_interval` filter updates, O(n + m),
//   - recovery by random particles drawn from free space when the short-term average of the
//     measurement likelihood falls below the long-term one (alpha_fast / alpha_slow),
//   - update gating: the filter runs only after update_min_d_m or update_min_a_rad of travel,
//   - global localization (particles uniform over free space),
//   - the pose estimate and covariance of the heaviest particle cluster, with a health verdict
//     (localized, uncertain, lost) that the navigator uses for its rotation recovery,
//   - a continuity gate on that estimate: once localized, a heaviest cluster far from where
//     odometry carries the previous estimate is followed only after it has stayed the heaviest
//     for several updates, or at once if the tracked estimate no longer explains the scan.
// All memory is sized by init() from the options; update() and everything else marked
// "Real-time safe" allocate nothing, take no lock, never throw and never log.

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "core/common/expected.h"
#include "core/common/laser_scan.h"
#include "core/common/pose2d.h"
#include "core/localization/kld_sampling.h"
#include "core/localization/likelihood_field.h"
#include "core/localization/motion_model.h"
#include "core/localization/rng.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::core {

/// How the likelihoods of the beams of one scan are combined into a particle weight.
enum class BeamCombination {
  /// ROS amcl: w = 1 + Σ p(z_j)³. Tolerant, but weak: particles a few cm apart weigh nearly
  /// the same, so the estimate wanders (kept for comparison with ROS).
  kSumOfCubes,
  /// The textbook Π p(z_j), tempered: when one scan would cut the effective sample size of
  /// the weighted set below min_effective_sample_fraction of what the prior weights had, the
  /// likelihoods are raised to the β < 1 that keeps it there (adaptive annealing). Beams are not
  /// independent (they
  /// share the map's and the pose's errors), so the raw product is overconfident: it would
  /// collapse a spread-out set (global localization, recovery) onto its luckiest particle.
  kProduct,
};

struct AmclOptions {
  int min_particles = 500;
  int max_particles = 2000;
  double kld_epsilon = 0.01;      ///< KLD error bound ε (ROS kld_err)
  double kld_probability = 0.99;  ///< 1 − δ (ROS kld_z, used here as a probability)
  PoseBinning kld_bins;           ///< histogram for KLD and for clustering: 0.5 m, 10°
  int resample_interval = 2;      ///< resample every n-th filter update (ROS default 2),
                                  ///< and after every tempered update (see kProduct)
  /// Augmented MCL (Thrun et al. table 8.3): random particles at the rate
  /// max(0, 1 − w_fast/w_slow). Off by default as in ROS amcl (0.001 / 0.1 turn it on): in a
  /// large map the averages also drop when the cloud merely widens, and the random particles
  /// then pull a tracking filter apart; the lost test below covers kidnapping without that.
  double recovery_alpha_slow = 0.0;
  double recovery_alpha_fast = 0.0;
  double update_min_d_m = 0.2;                   ///< translation that triggers a filter update
  double update_min_a_rad = 0.5235987755982988;  ///< rotation that triggers one (π/6)
  int max_beams = 60;                            ///< beams used per scan, evenly spaced
  double laser_range_min_m = 0.0;  ///< beams shorter than this (or the scan's min) are unused
  /// Beams at or beyond this (0: the scan's range_max_m) are unused; the z_rand term is
  /// normalized by laser.range_max_m.
  double laser_range_max_m = 0.0;
  BeamCombination combination = BeamCombination::kProduct;
  double min_effective_sample_fraction = 0.1;  ///< kProduct tempering target, (0, 1]
  MotionModelOptions motion;
  LikelihoodFieldOptions laser;  ///< its `table` is set by init() from `combination`
  Pose2D laser_in_base;          ///< the laser's pose in the base frame
  double laser_height_m = 0.30;  ///< its height above the ground contact (tilted updates)
  /// With pitch or roll given, beams ending lower than this above the base's ground plane
  /// (levelled) are taken as the floor or a ramp and not used.
  double min_hit_height_m = 0.05;
  std::uint64_t seed = 1;
  // Health of the estimate.
  double match_distance_m = 0.15;     ///< a beam "matches" when it ends this close to the map
  double lost_match_fraction = 0.35;  ///< fewer matching beams than this fraction: bad update
  int lost_after_updates = 3;         ///< consecutive bad updates before the verdict is kLost
  /// While lost, at least this share of each resampling is drawn at random (0 disables). The
  /// alpha_slow/alpha_fast test misses a filter that converged on a wrong place from the
  /// start (its long-term average never saw a good match); the match test does not.
  double lost_random_fraction = 0.2;
  double localized_max_sigma_xy_m = 0.5;      ///< larger position spread: kUncertain
  double localized_max_sigma_yaw_rad = 0.35;  ///< larger heading spread: kUncertain
  // Continuity gate. When a person hides part of the scan, other particles (random ones
  // spread over the map and joined into one wide cluster, or a mirrored hypothesis in a
  // symmetric room) can outweigh the tracked cluster for a few updates; the heaviest cluster
  // is then metres away, a pose the base cannot have reached. While tracking (since the last
  // kLocalized verdict), the reported pose is what lies within the gate of the odometry prediction
  // of the previous estimate; a far cluster replaces it only after jump_confirm_updates consecutive
  // updates as the heaviest with a pose that matches the scan better by jump_min_match_gain (a
  // relocalization, counted and flagged in the result), or at once when the tracked pose's match
  // fraction is below lost_match_fraction (a kidnap). While the two disagree the estimate is
  // kUncertain and each update resamples jump_keep_fraction of the set from the
  // tracked cluster (from the prediction if none is left) and the rest from all weights, with
  // no random particles: every disputed update is a fresh contest, not a compounded one.
  /// A cluster whose mean is farther than this from the prediction is a jump (0: gate off).
  double jump_gate_xy_m = 0.5;
  double jump_gate_yaw_rad = 0.5;  ///< ... or whose heading differs by more than this
  int jump_confirm_updates = 3;    ///< updates a far cluster must stay heaviest to be followed
  /// An update counts towards a jump only when the far pose matches at least this share of
  /// the used beams more than the tracked pose. A tie is no evidence for a pose odometry says
  /// the base cannot have reached: in the mapped café a cluster of random particles 4.5 m along
  /// the platform's wall matched 1 or 2 beams in 60 more, three updates running, and was
  /// followed (issue 9, task5_se10 seed 63). 0: at least as well.
  double jump_min_match_gain = 0.1;
  double jump_keep_fraction = 0.5;  ///< share of a disputed resampling kept on the tracked pose
};

/// Whether a disputed update counts towards a jump: the far pose matches at least
/// `min_gain` of the used beams more than the tracked one (AmclOptions::jump_min_match_gain).
/// Real-time safe.
[[nodiscard]] constexpr bool far_match_wins(double match_far, double match_tracked,
                                            double min_gain) noexcept {
  return match_far >= match_tracked + min_gain;
}

enum class LocalizationHealth {
  kUninitialized,  ///< no initial pose and no global localization yet
  kLocalized,      ///< one tight cluster that explains the scan
  kUncertain,      ///< the heaviest cluster is wide (converging, or after a recovery)
  kLost,           ///< the scan has not matched the map at the estimate for several updates
};

enum class AmclUpdateStatus {
  kUpdated,             ///< motion and sensor update ran
  kSkippedSmallMotion,  ///< travel below update_min_d_m and update_min_a_rad: nothing done
  kNotInitialized,      ///< set_pose() or global_localization() not called yet
  kInvalidOdometry,     ///< the odometry pose (or the attitude) is not finite
  kInvalidScan,         ///< the scan's beam count or angles are out of range
  kNoUsableBeams,       ///< no beam passed the range checks: motion applied, no weighting
};

struct AmclUpdateResult {
  AmclUpdateStatus status = AmclUpdateStatus::kNotInitialized;
  bool resampled = false;
  int particles = 0;  ///< particle count after the update
  int beams_used = 0;
  double random_fraction = 0;  ///< share of particles drawn at random at this resampling
  double temper = 1.0;         ///< kProduct: exponent β the likelihoods were raised to
  /// The heaviest cluster was far from the tracked estimate and was not followed (yet).
  bool jump_rejected = false;
  /// The estimate moved to a far cluster (confirmed, or the tracked pose stopped matching):
  /// a relocalization the consumer must treat as one.
  bool relocalized = false;
};

struct AmclEstimate {
  Pose2D pose;                                           ///< base in the map frame
  Eigen::Matrix3d covariance = Eigen::Matrix3d::Zero();  ///< x, y (m²), yaw (rad²)
  Pose2D odom;                  ///< the odometry pose the estimate belongs to
  double cluster_weight = 0.0;  ///< weight share of the cluster the pose is taken from
  int clusters = 0;
  double match_fraction = 0.0;  ///< share of beams ending within match_distance_m of the map
  LocalizationHealth health = LocalizationHealth::kUninitialized;
};

class Amcl {
 public:
  /// Sizes every buffer from `options` and builds the likelihood field of `map`. Not
  /// real-time safe. Errors name the bad option.
  Expected<void> init(const maps::OccupancyGrid& map, const AmclOptions& options);

  /// Particles drawn from a Gaussian around `pose` (covariance over x, y, yaw; a matrix that
  /// is not positive semi-definite is replaced by its diagonal). Real-time safe.
  void set_pose(const Pose2D& pose, const Eigen::Matrix3d& covariance) noexcept;
  /// max_particles particles uniform over the map's free cells. Real-time safe.
  void global_localization() noexcept;

  /// One filter step for the odometry pose `odom` (the base in the odom frame) and a scan
  /// taken at it. Runs the motion update from the odometry of the last filter update, then the
  /// sensor update, and resamples every resample_interval updates; skipped while the travel
  /// is below the gates unless `force`. Real-time safe.
  AmclUpdateResult update(const Pose2D& odom, const LaserScan& scan, bool force = false) noexcept;
  /// The same for a tilted base (on a ramp, or pitching as it brakes): `pitch_rad` and
  /// `roll_rad` (REP-103, pitch > 0 nose down) level the beams before they meet the 2D map,
  /// and beams that end on the ground are dropped. Real-time safe.
  AmclUpdateResult update(const Pose2D& odom, const LaserScan& scan, double pitch_rad,
                          double roll_rad, bool force = false) noexcept;

  /// The latest estimate (from the last filter update). Real-time safe.
  [[nodiscard]] const AmclEstimate& estimate() const noexcept { return estimate_; }
  /// The base pose in the map at odometry pose `odom_now`: the estimate moved by the odometry
  /// since it was made — what the 100 Hz loop uses between filter updates. Real-time safe.
  [[nodiscard]] Pose2D pose_at(const Pose2D& odom_now) const noexcept;
  /// map → odom transform: pose_at(o) == compose(map_to_odom(), o). Real-time safe.
  [[nodiscard]] Pose2D map_to_odom() const noexcept;

  /// Replaces the map with a field built elsewhere (LikelihoodField::build off the control
  /// thread); the old field is handed back in `field`. Real-time safe (O(1) swap).
  void swap_field(LikelihoodField& field) noexcept { field_.swap(field); }

  [[nodiscard]] int particle_count() const noexcept { return n_; }
  [[nodiscard]] const Pose2D* particles() const noexcept { return poses_.data(); }
  [[nodiscard]] const double* weights() const noexcept { return weights_.data(); }
  [[nodiscard]] const LikelihoodField& field() const noexcept { return field_; }
  [[nodiscard]] const AmclOptions& options() const noexcept { return o_; }
  /// ln of the slow and fast running averages of the measurement likelihood (kProduct: of
  /// its per-beam geometric mean, so that their sensitivity does not depend on the beam count).
  [[nodiscard]] double log_w_slow() const noexcept { return log_w_slow_; }
  [[nodiscard]] double log_w_fast() const noexcept { return log_w_fast_; }
  /// Filter updates since init.
  [[nodiscard]] std::int64_t updates() const noexcept { return updates_; }
  /// Updates whose heaviest cluster the continuity gate did not follow, and the jumps it
  /// accepted (AmclUpdateResult::jump_rejected, ::relocalized), since init.
  [[nodiscard]] std::int64_t jumps_rejected() const noexcept { return jumps_rejected_; }
  [[nodiscard]] std::int64_t relocalizations() const noexcept { return relocalizations_; }

 private:
  int prepare_beams(const LaserScan& scan, double pitch_rad, double roll_rad,
                    double& range_max_m) noexcept;
  void motion_update(const Pose2D& odom) noexcept;
  double sensor_update(int beams, double range_max_m, double& temper) noexcept;  // ln w_avg
  double choose_temper(double target_ess_fraction) const noexcept;
  void update_recovery_averages(double log_w_avg) noexcept;
  double random_fraction() const noexcept;
  int resample(double p_random) noexcept;
  void resample_disputed() noexcept;
  /// Appends counts_[i] copies of each particle i to poses_next_ from index `j`; returns the
  /// index after the last.
  int append_counted(int j) noexcept;
  /// The continuity gate's verdict on an update's heaviest cluster.
  enum class JumpVerdict : std::uint8_t {
    kFollowed,  ///< near the prediction (or the gate is not armed): the estimate
    kRejected,  ///< a jump, not followed (yet): the estimate stays on the tracked pose
    kTaken,     ///< a jump followed: confirmed, or the tracked pose stopped matching
  };
  JumpVerdict compute_estimate(int beams, const Pose2D& odom) noexcept;
  bool cluster_stats(int root, const Pose2D* predicted, Pose2D& mean,
                     Eigen::Matrix3d& cov) const noexcept;
  [[nodiscard]] bool near_prediction(const Pose2D& p, const Pose2D& predicted) const noexcept;
  double match_fraction(const Pose2D& pose, int beams) const noexcept;
  void reset_filter_state() noexcept;

  AmclOptions o_;
  DiffDriveMotionModel motion_;
  LikelihoodField field_;
  Rng rng_;
  double kld_z_ = 0.0;

  int n_ = 0;
  std::vector<Pose2D> poses_;
  std::vector<Pose2D> poses_next_;
  std::vector<double> weights_;
  std::vector<double> loglik_;
  std::vector<int> counts_;

  // Beam end points of the current scan in the laser frame, in map cells.
  std::vector<float> beam_x_;
  std::vector<float> beam_y_;
  std::vector<std::int32_t> beam_cell_;  // per beam: cell index of the end point, −1 off-map

  // Clustering (per bin): indices, weight sums, union-find parents.
  BinSet bins_;
  std::vector<std::int32_t> bin_of_;
  std::vector<std::int32_t> bin_ix_;
  std::vector<std::int32_t> bin_iy_;
  std::vector<std::int32_t> bin_iyaw_;
  std::vector<double> bin_weight_;
  std::vector<std::int32_t> parent_;

  bool initialized_ = false;
  bool have_odom_ = false;
  bool force_next_ = false;
  bool have_averages_ = false;
  Pose2D last_odom_;
  int updates_since_resample_ = 0;
  std::int64_t updates_ = 0;
  double log_w_slow_ = 0.0;
  double log_w_fast_ = 0.0;
  int bad_updates_ = 0;
  bool tracking_ = false;  // the gate is armed: localized since the last reset or loss
  int far_streak_ = 0;     // consecutive updates a far cluster was the heaviest
  Pose2D disputed_pred_;   // the prediction a rejected update was gated against
  int disputed_kept_ = 0;  // ... and how many particles were within the gate of it
  std::int64_t jumps_rejected_ = 0;
  std::int64_t relocalizations_ = 0;
  AmclEstimate estimate_;
};

}  // namespace incline::core
