#include "core/localization/amcl.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>

#include <Eigen/Cholesky>

#include "core/localization/low_variance_resampler.h"

namespace incline::core {
namespace {

bool finite(const Pose2D& p) noexcept {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m) && std::isfinite(p.yaw_rad);
}

// a − b wrapped to (−π, π] for a, b already in (−π, π] (no libm call).
double yaw_diff(double a, double b) noexcept {
  double d = a - b;
  if (d > std::numbers::pi) {
    d -= 2.0 * std::numbers::pi;
  } else if (d <= -std::numbers::pi) {
    d += 2.0 * std::numbers::pi;
  }
  return d;
}

// ln(e^a + e^b) without overflow.
double log_add(double a, double b) noexcept {
  if (a < b) std::swap(a, b);
  if (b == -std::numeric_limits<double>::infinity()) return a;
  return a + std::log1p(std::exp(b - a));
}

// Tempering search: subsample size, bisection steps (β to 1/2^12) and the smallest β.
constexpr int kTemperSample = 256;

// Beyond this many cells from the grid origin a particle is treated as off the map.
constexpr float kFarCells = 1.0e7f;
constexpr int kTemperIterations = 12;
constexpr double kMinTemper = 1e-4;

}  // namespace

Expected<void> Amcl::init(const maps::OccupancyGrid& map, const AmclOptions& o) {
  auto bad = [](const std::string& what) { return Error{"amcl: " + what}; };
  if (o.min_particles < 1) return bad("min_particles must be at least 1");
  if (o.max_particles < o.min_particles) return bad("max_particles must be >= min_particles");
  if (o.max_particles > 1000000) return bad("max_particles must be at most 1000000");
  if (!(o.kld_epsilon > 0.0)) return bad("kld_epsilon must be positive");
  if (!(o.kld_probability > 0.5 && o.kld_probability < 1.0)) {
    return bad("kld_probability must be in (0.5, 1)");
  }
  if (!(o.kld_bins.bin_xy_m > 0.0) || !(o.kld_bins.bin_yaw_rad > 0.0)) {
    return bad("kld_bins sizes must be positive");
  }
  if (o.resample_interval < 1) return bad("resample_interval must be at least 1");
  if (!(o.recovery_alpha_slow >= 0.0 && o.recovery_alpha_slow < 1.0) ||
      !(o.recovery_alpha_fast >= 0.0 && o.recovery_alpha_fast < 1.0)) {
    return bad("recovery alphas must be in [0, 1)");
  }
  if (o.recovery_alpha_slow > 0.0 && o.recovery_alpha_fast <= o.recovery_alpha_slow) {
    return bad("recovery_alpha_fast must be larger than recovery_alpha_slow");
  }
  if (!(o.update_min_d_m >= 0.0) || !(o.update_min_a_rad >= 0.0)) {
    return bad("update_min_d_m and update_min_a_rad must be >= 0");
  }
  if (o.max_beams < 1 || o.max_beams > LaserScan::kMaxBeams) {
    return bad("max_beams must be in [1, " + std::to_string(LaserScan::kMaxBeams) + "]");
  }
  if (!(o.laser_range_min_m >= 0.0) || !(o.laser_range_max_m >= 0.0)) {
    return bad("laser ranges must be >= 0");
  }
  for (double a : {o.motion.alpha1, o.motion.alpha2, o.motion.alpha3, o.motion.alpha4}) {
    if (!(a >= 0.0) || !std::isfinite(a)) return bad("motion alphas must be finite and >= 0");
  }
  if (!finite(o.laser_in_base)) return bad("laser_in_base must be finite");
  if (!std::isfinite(o.laser_height_m) || !std::isfinite(o.min_hit_height_m)) {
    return bad("laser_height_m and min_hit_height_m must be finite");
  }
  if (o.lost_after_updates < 1) return bad("lost_after_updates must be at least 1");
  if (!(o.lost_random_fraction >= 0.0 && o.lost_random_fraction <= 1.0)) {
    return bad("lost_random_fraction must be in [0, 1]");
  }
  if (!(o.min_effective_sample_fraction > 0.0 && o.min_effective_sample_fraction <= 1.0)) {
    return bad("min_effective_sample_fraction must be in (0, 1]");
  }
  if (!(o.jump_gate_xy_m >= 0.0) || !std::isfinite(o.jump_gate_xy_m) ||
      !(o.jump_gate_yaw_rad > 0.0) || !std::isfinite(o.jump_gate_yaw_rad)) {
    return bad("jump_gate_xy_m must be finite and >= 0, jump_gate_yaw_rad finite and > 0");
  }
  if (o.jump_confirm_updates < 1) return bad("jump_confirm_updates must be at least 1");
  if (!(o.jump_min_match_gain >= 0.0 && o.jump_min_match_gain <= 1.0)) {
    return bad("jump_min_match_gain must be in [0, 1]");
  }
  if (!(o.jump_keep_fraction >= 0.0 && o.jump_keep_fraction <= 1.0)) {
    return bad("jump_keep_fraction must be in [0, 1]");
  }
  LikelihoodFieldOptions lo = o.laser;
  lo.table =
      o.combination == BeamCombination::kProduct ? LikelihoodTable::kLog : LikelihoodTable::kLinear;
  if (auto r = field_.build(map, lo); !r) return bad(r.error());

  o_ = o;
  motion_ = DiffDriveMotionModel(o.motion);
  rng_.reseed(o.seed);
  kld_z_ = standard_normal_quantile(o.kld_probability);
  const auto m = static_cast<std::size_t>(o.max_particles);
  poses_.assign(m, Pose2D{});
  poses_next_.assign(m, Pose2D{});
  weights_.assign(m, 0.0);
  loglik_.assign(m, 0.0);
  counts_.assign(m, 0);
  beam_x_.assign(static_cast<std::size_t>(o.max_beams), 0.0f);
  beam_y_.assign(static_cast<std::size_t>(o.max_beams), 0.0f);
  beam_cell_.assign(static_cast<std::size_t>(o.max_beams), 0);
  bins_.reserve(o.max_particles);
  bin_of_.assign(m, 0);
  bin_ix_.assign(m, 0);
  bin_iy_.assign(m, 0);
  bin_iyaw_.assign(m, 0);
  bin_weight_.assign(m, 0.0);
  parent_.assign(m, 0);
  n_ = 0;
  initialized_ = false;
  estimate_ = AmclEstimate{};
  updates_ = 0;
  jumps_rejected_ = 0;
  relocalizations_ = 0;
  return {};
}

void Amcl::reset_filter_state() noexcept {
  initialized_ = true;
  have_odom_ = false;
  force_next_ = true;
  have_averages_ = false;
  updates_since_resample_ = 0;
  bad_updates_ = 0;
  tracking_ = false;  // a new prior: nothing to be continuous with until it converges
  far_streak_ = 0;
}

void Amcl::set_pose(const Pose2D& pose, const Eigen::Matrix3d& covariance) noexcept {
  if (poses_.empty()) return;
  Eigen::Matrix3d l = Eigen::Matrix3d::Zero();
  Eigen::LLT<Eigen::Matrix3d> llt(covariance);
  if (llt.info() == Eigen::Success && covariance.allFinite()) {
    l = llt.matrixL();
  } else {
    for (int i = 0; i < 3; ++i) l(i, i) = std::sqrt(std::max(0.0, covariance(i, i)));
    if (!l.allFinite()) l.setZero();
  }
  n_ = o_.max_particles;
  for (int i = 0; i < n_; ++i) {
    // One draw per statement: the order in which function arguments are evaluated is
    // unspecified (gcc goes right to left, clang left to right), and a seeded run must be the
    // same in every build. Yaw first, as the gcc builds drew it, so recorded seeds replay.
    const double g_yaw = rng_.gaussian(1.0);
    const double g_y = rng_.gaussian(1.0);
    const double g_x = rng_.gaussian(1.0);
    const Eigen::Vector3d g(g_x, g_y, g_yaw);
    const Eigen::Vector3d d = l * g;
    auto& p = poses_[static_cast<std::size_t>(i)];
    p = {pose.x_m + d.x(), pose.y_m + d.y(), normalize_angle(pose.yaw_rad + d.z())};
    weights_[static_cast<std::size_t>(i)] = 1.0 / n_;
  }
  reset_filter_state();
  estimate_ = AmclEstimate{};
  estimate_.pose = pose;
  estimate_.covariance = covariance;
  estimate_.clusters = 1;
  estimate_.cluster_weight = 1.0;
  estimate_.health = LocalizationHealth::kUncertain;
}

void Amcl::global_localization() noexcept {
  if (poses_.empty()) return;
  n_ = o_.max_particles;
  for (int i = 0; i < n_; ++i) {
    poses_[static_cast<std::size_t>(i)] = field_.random_free_pose(rng_);
    weights_[static_cast<std::size_t>(i)] = 1.0 / n_;
  }
  reset_filter_state();
  estimate_ = AmclEstimate{};
  estimate_.health = LocalizationHealth::kUncertain;
}

int Amcl::prepare_beams(const LaserScan& scan, double pitch_rad, double roll_rad,
                        double& range_max_m) noexcept {
  if (scan.count < 1 || scan.count > LaserScan::kMaxBeams || !std::isfinite(scan.angle_min_rad) ||
      !std::isfinite(scan.angle_increment_rad) || !std::isfinite(scan.range_max_m) ||
      !(scan.range_max_m > 0.0f)) {
    return -1;
  }
  double rmax = static_cast<double>(scan.range_max_m);
  if (o_.laser_range_max_m > 0.0) rmax = std::min(rmax, o_.laser_range_max_m);
  const double rmin = std::max(o_.laser_range_min_m, static_cast<double>(scan.range_min_m));
  range_max_m = rmax;
  const double inv_res = 1.0 / field_.geometry().resolution_m;
  const int take = std::min(scan.count, o_.max_beams);
  const double step =
      take > 1 ? static_cast<double>(scan.count - 1) / static_cast<double>(take - 1) : 0.0;
  // End points in the base frame, levelled: the laser's mount and the base's pitch and roll
  // turn each beam into 3D, the horizontal part is what the 2D map can explain, and a beam
  // ending near the ground (a tilted laser seeing the floor or a ramp) explains nothing.
  const double cp = std::cos(pitch_rad);
  const double sp = std::sin(pitch_rad);
  const double cr = std::cos(roll_rad);
  const double sr = std::sin(roll_rad);
  const bool tilted = pitch_rad != 0.0 || roll_rad != 0.0;
  const double cm = std::cos(o_.laser_in_base.yaw_rad);
  const double sm = std::sin(o_.laser_in_base.yaw_rad);
  int used = 0;
  for (int j = 0; j < take; ++j) {
    const int i = std::min(scan.count - 1, static_cast<int>(std::lround(j * step)));
    const double r = static_cast<double>(scan.ranges_m[static_cast<std::size_t>(i)]);
    // NaN fails every comparison, so invalid beams drop out here.
    if (!(r >= rmin && r < rmax)) continue;
    const double a = static_cast<double>(scan.angle(i));
    // Base frame (x forward, y left, z up), before levelling.
    const double bx = o_.laser_in_base.x_m + r * (cm * std::cos(a) - sm * std::sin(a));
    const double by = o_.laser_in_base.y_m + r * (sm * std::cos(a) + cm * std::sin(a));
    const double bz = o_.laser_height_m;
    double x = bx;
    double y = by;
    if (tilted) {
      // R = Ry(pitch) · Rx(roll) (REP-103: pitch > 0 nose down).
      const double y1 = cr * by - sr * bz;
      const double z1 = sr * by + cr * bz;
      x = cp * bx + sp * z1;
      y = y1;
      const double z = -sp * bx + cp * z1;
      if (z < o_.min_hit_height_m) continue;
    }
    beam_x_[static_cast<std::size_t>(used)] = static_cast<float>(x * inv_res);
    beam_y_[static_cast<std::size_t>(used)] = static_cast<float>(y * inv_res);
    ++used;
  }
  return used;
}

void Amcl::motion_update(const Pose2D& odom) noexcept {
  const OdometryStep step = DiffDriveMotionModel::decompose(last_odom_, odom);
  double sd1 = 0.0;
  double sdt = 0.0;
  double sd2 = 0.0;
  motion_.stddevs(step, sd1, sdt, sd2);
  for (int i = 0; i < n_; ++i) {
    OdometryStep s = step;
    s.rot1_rad -= rng_.gaussian(sd1);
    s.trans_m -= rng_.gaussian(sdt);
    s.rot2_rad -= rng_.gaussian(sd2);
    DiffDriveMotionModel::apply(s, poses_[static_cast<std::size_t>(i)]);
  }
}

double Amcl::sensor_update(int beams, double range_max_m, double& temper) noexcept {
  (void)range_max_m;  // z_rand is normalized by options().laser.range_max_m in the table
  const auto& g = field_.geometry();
  const float* table = field_.data();
  const float far = field_.far_value();
  const double inv_res = 1.0 / g.resolution_m;
  const auto w = static_cast<unsigned>(g.width);
  const auto h = static_cast<unsigned>(g.height);
  const int iw = g.width;
  const int sentinel = static_cast<int>(g.size());  // table[size] holds the far value
  std::int32_t* cell = beam_cell_.data();
  const double co = std::cos(g.origin.yaw_rad);
  const double so = std::sin(g.origin.yaw_rad);
  const float* bx = beam_x_.data();
  const float* by = beam_y_.data();
  const bool product = o_.combination == BeamCombination::kProduct;

  // Σ over the beams of f(table value at the end point) for one particle.
  auto score = [&](const Pose2D& p, auto f) {
    const double c0 = std::cos(p.yaw_rad);
    const double s0 = std::sin(p.yaw_rad);
    // The base in the grid frame (origin removed), in cells; end points are in the base frame.
    const double lx = p.x_m - g.origin.x_m;
    const double ly = p.y_m - g.origin.y_m;
    const double cyaw = c0;
    const double syaw = s0;
    const auto gx = static_cast<float>((co * lx + so * ly) * inv_res);
    const auto gy = static_cast<float>((-so * lx + co * ly) * inv_res);
    const auto c = static_cast<float>(cyaw * co + syaw * so);
    const auto s = static_cast<float>(syaw * co - cyaw * so);
    float acc = 0.0f;
    // A particle driven absurdly far off the map (garbage odometry) sees nothing; this also
    // keeps the float → int conversions below in range.
    if (!(std::fabs(gx) < kFarCells && std::fabs(gy) < kFarCells)) {
      return static_cast<double>(f(far)) * beams;
    }
    // Two passes so the first (arithmetic only) vectorizes: end-point cells, then the loads.
    for (int j = 0; j < beams; ++j) {
      const float fx = gx + c * bx[j] - s * by[j];
      const float fy = gy + s * bx[j] + c * by[j];
      // +1 −1: truncation towards zero would fold (−1, 0) into cell 0.
      const int ix = static_cast<int>(fx + 1.0f) - 1;
      const int iy = static_cast<int>(fy + 1.0f) - 1;
      // Branch-free so that it vectorizes: off-map end points read the sentinel entry.
      const int inside = static_cast<int>(static_cast<unsigned>(ix) < w) &
                         static_cast<int>(static_cast<unsigned>(iy) < h);
      const int mask = -inside;
      cell[j] = ((iy * iw + ix) & mask) | (sentinel & ~mask);
    }
    // Four partial sums: one chain of dependent float adds would bound the loop by latency.
    float a0 = 0.0f;
    float a1 = 0.0f;
    float a2 = 0.0f;
    float a3 = 0.0f;
    int j = 0;
    for (; j + 4 <= beams; j += 4) {
      a0 += f(table[cell[j]]);
      a1 += f(table[cell[j + 1]]);
      a2 += f(table[cell[j + 2]]);
      a3 += f(table[cell[j + 3]]);
    }
    for (; j < beams; ++j) a0 += f(table[cell[j]]);
    acc = (a0 + a1) + (a2 + a3);
    return static_cast<double>(acc);
  };
  if (product) {
    // ln Π p(z_j) = Σ ln p(z_j): the table holds the logarithms.
    for (int i = 0; i < n_; ++i) {
      loglik_[static_cast<std::size_t>(i)] =
          score(poses_[static_cast<std::size_t>(i)], [](float v) { return v; });
    }
  } else {
    // ROS amcl: 1 + Σ p(z_j)³ (the likelihood itself, ≥ 1).
    for (int i = 0; i < n_; ++i) {
      loglik_[static_cast<std::size_t>(i)] =
          1.0 + score(poses_[static_cast<std::size_t>(i)], [](float v) { return v * v * v; });
    }
  }

  temper = 1.0;
  if (!product) {
    double total = 0.0;
    for (int i = 0; i < n_; ++i) {
      auto& wi = weights_[static_cast<std::size_t>(i)];
      wi *= loglik_[static_cast<std::size_t>(i)];
      total += wi;
    }
    if (!(total > 0.0) || !std::isfinite(total)) {
      for (int i = 0; i < n_; ++i) weights_[static_cast<std::size_t>(i)] = 1.0 / n_;
      return -std::numeric_limits<double>::infinity();
    }
    for (int i = 0; i < n_; ++i) weights_[static_cast<std::size_t>(i)] /= total;
    // The prior weights summed to 1, so `total` is the expected measurement likelihood.
    return std::log(total);
  }

  // Product: logs relative to the best particle, tempered (see BeamCombination::kProduct).
  double lmax = -std::numeric_limits<double>::infinity();
  for (int i = 0; i < n_; ++i) lmax = std::max(lmax, loglik_[static_cast<std::size_t>(i)]);
  if (!std::isfinite(lmax)) {
    for (int i = 0; i < n_; ++i) weights_[static_cast<std::size_t>(i)] = 1.0 / n_;
    return -std::numeric_limits<double>::infinity();
  }
  const double inv_beams = 1.0 / beams;
  double avg = 0.0;  // Σ w_i · exp((l_i − l_max) / beams): per-beam geometric mean
  double s1 = 0.0;
  double s2 = 0.0;
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    const double d = loglik_[ui] - lmax;
    avg += weights_[ui] * std::exp(d * inv_beams);
    const double wi = weights_[ui] * std::exp(d);
    loglik_[ui] = d;
    s1 += wi;
    s2 += wi * wi;
  }
  // The measurement may cut the effective sample size to min_effective_sample_fraction of
  // what the prior weights had (they are not uniform between resamplings).
  double p2 = 0.0;
  for (int i = 0; i < n_; ++i)
    p2 += weights_[static_cast<std::size_t>(i)] * weights_[static_cast<std::size_t>(i)];
  const double prior_ess = 1.0 / p2;  // the prior weights sum to 1
  const double target = o_.min_effective_sample_fraction * prior_ess / n_;
  if (s1 * s1 < target * n_ * s2) temper = choose_temper(target);
  double total = 0.0;
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    auto& wi = weights_[ui];
    wi *= std::exp(temper * loglik_[ui]);
    total += wi;
  }
  for (int i = 0; i < n_; ++i) weights_[static_cast<std::size_t>(i)] /= total;
  return std::log(avg) + lmax * inv_beams;
}

double Amcl::choose_temper(double target) const noexcept {
  // Bisection on β for ESS(β)/n = target, on an evenly strided
  // subsample (the ESS fraction of a random-order subset estimates that of the whole set).
  const int stride = std::max(1, n_ / kTemperSample);
  auto ess_fraction = [&](double beta) {
    double s1 = 0.0;
    double s2 = 0.0;
    int m = 0;
    for (int i = 0; i < n_; i += stride, ++m) {
      const auto ui = static_cast<std::size_t>(i);
      const double w = weights_[ui] * std::exp(beta * loglik_[ui]);
      s1 += w;
      s2 += w * w;
    }
    return s2 > 0.0 ? s1 * s1 / (s2 * m) : 1.0;
  };
  double lo = 0.0;
  double hi = 1.0;
  for (int it = 0; it < kTemperIterations; ++it) {
    const double mid = 0.5 * (lo + hi);
    (ess_fraction(mid) < target ? hi : lo) = mid;
  }
  return std::max(lo, kMinTemper);
}

void Amcl::update_recovery_averages(double log_w_avg) noexcept {
  if (!std::isfinite(log_w_avg)) return;
  if (!have_averages_) {
    log_w_slow_ = log_w_avg;
    log_w_fast_ = log_w_avg;
    have_averages_ = true;
    return;
  }
  auto blend = [log_w_avg](double avg, double alpha) {
    if (alpha <= 0.0) return avg;
    return log_add(std::log1p(-alpha) + avg, std::log(alpha) + log_w_avg);
  };
  log_w_slow_ = blend(log_w_slow_, o_.recovery_alpha_slow);
  log_w_fast_ = blend(log_w_fast_, o_.recovery_alpha_fast);
}

double Amcl::random_fraction() const noexcept {
  if (!have_averages_ || o_.recovery_alpha_slow <= 0.0 || o_.recovery_alpha_fast <= 0.0) {
    return 0.0;
  }
  return std::max(0.0, 1.0 - std::exp(log_w_fast_ - log_w_slow_));
}

int Amcl::resample(double p_random) noexcept {
  // k: the bins the resampled set would occupy at max_particles draws (an upper bound on what
  // sequential KLD-sampling sees, so the count is never below its choice), plus one new bin
  // per random particle.
  systematic_counts(weights_.data(), n_, o_.max_particles, rng_.uniform(), counts_.data());
  bins_.clear();
  for (int i = 0; i < n_; ++i) {
    if (counts_[static_cast<std::size_t>(i)] > 0) {
      (void)bins_.insert(o_.kld_bins.key(poses_[static_cast<std::size_t>(i)]));
    }
  }
  const int k = bins_.size();
  auto clamp_n = [this](int n) { return std::clamp(n, o_.min_particles, o_.max_particles); };
  int n_out = clamp_n(kld_sample_bound(k, o_.kld_epsilon, kld_z_));
  for (int it = 0; it < 3 && p_random > 0.0; ++it) {
    const int extra = static_cast<int>(std::ceil(p_random * n_out));
    n_out = clamp_n(kld_sample_bound(k + extra, o_.kld_epsilon, kld_z_));
  }

  systematic_counts(weights_.data(), n_, n_out, rng_.uniform(), counts_.data());
  int j = 0;
  for (int i = 0; i < n_; ++i) {
    const Pose2D& src = poses_[static_cast<std::size_t>(i)];
    for (int c = counts_[static_cast<std::size_t>(i)]; c > 0; --c) {
      auto& dst = poses_next_[static_cast<std::size_t>(j++)];
      dst = (p_random > 0.0 && rng_.uniform() < p_random) ? field_.random_free_pose(rng_) : src;
    }
  }
  poses_.swap(poses_next_);
  n_ = n_out;
  for (int i = 0; i < n_; ++i) weights_[static_cast<std::size_t>(i)] = 1.0 / n_;
  return n_out;
}

int Amcl::append_counted(int j) noexcept {
  for (int i = 0; i < n_; ++i) {
    for (int c = counts_[static_cast<std::size_t>(i)]; c > 0; --c) {
      poses_next_[static_cast<std::size_t>(j++)] = poses_[static_cast<std::size_t>(i)];
    }
  }
  return j;
}

void Amcl::resample_disputed() noexcept {
  // The kept share from the particles within the gate of the prediction (by their weights, or
  // evenly if the scan left them none), loglik_ serving as scratch for those weights.
  const int n_keep = static_cast<int>(std::lround(o_.jump_keep_fraction * n_));
  int j = 0;
  if (n_keep > 0 && disputed_kept_ > 0) {
    double sum = 0.0;
    for (int i = 0; i < n_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      loglik_[ui] = near_prediction(poses_[ui], disputed_pred_) ? weights_[ui] : 0.0;
      sum += loglik_[ui];
    }
    for (int i = 0; i < n_; ++i) {
      const auto ui = static_cast<std::size_t>(i);
      if (sum > 0.0) {
        loglik_[ui] /= sum;
      } else {
        loglik_[ui] = near_prediction(poses_[ui], disputed_pred_) ? 1.0 / disputed_kept_ : 0.0;
      }
    }
    systematic_counts(loglik_.data(), n_, n_keep, rng_.uniform(), counts_.data());
    j = append_counted(j);
  } else if (n_keep > 0) {
    // No particle is left there: re-seed the tracked pose around the prediction, with the
    // spread the estimate had.
    const auto& c = estimate_.covariance;
    const double sx = std::sqrt(std::max(0.0, c(0, 0)));
    const double sy = std::sqrt(std::max(0.0, c(1, 1)));
    const double st = std::sqrt(std::max(0.0, c(2, 2)));
    for (; j < n_keep; ++j) {
      const double gx = rng_.gaussian(sx);
      const double gy = rng_.gaussian(sy);
      const double gt = rng_.gaussian(st);
      poses_next_[static_cast<std::size_t>(j)] = {disputed_pred_.x_m + gx, disputed_pred_.y_m + gy,
                                                  normalize_angle(disputed_pred_.yaw_rad + gt)};
    }
  }
  systematic_counts(weights_.data(), n_, n_ - j, rng_.uniform(), counts_.data());
  (void)append_counted(j);
  poses_.swap(poses_next_);
  for (int i = 0; i < n_; ++i) weights_[static_cast<std::size_t>(i)] = 1.0 / n_;
}

double Amcl::match_fraction(const Pose2D& pose, int beams) const noexcept {
  if (beams <= 0) return 0.0;
  const float threshold = field_.value_for_distance(o_.match_distance_m);
  const Pose2D& laser = pose;  // end points are in the base frame
  const double res = field_.geometry().resolution_m;
  const double c = std::cos(laser.yaw_rad);
  const double s = std::sin(laser.yaw_rad);
  int hits = 0;
  for (int j = 0; j < beams; ++j) {
    const double ex = static_cast<double>(beam_x_[static_cast<std::size_t>(j)]) * res;
    const double ey = static_cast<double>(beam_y_[static_cast<std::size_t>(j)]) * res;
    const double wx = laser.x_m + c * ex - s * ey;
    const double wy = laser.y_m + s * ex + c * ey;
    if (field_.value_at_world(wx, wy) >= threshold) ++hits;
  }
  return static_cast<double>(hits) / beams;
}

bool Amcl::near_prediction(const Pose2D& p, const Pose2D& predicted) const noexcept {
  const double dx = p.x_m - predicted.x_m;
  const double dy = p.y_m - predicted.y_m;
  return dx * dx + dy * dy <= o_.jump_gate_xy_m * o_.jump_gate_xy_m &&
         std::fabs(yaw_diff(p.yaw_rad, predicted.yaw_rad)) <= o_.jump_gate_yaw_rad;
}

bool Amcl::cluster_stats(int root, const Pose2D* predicted, Pose2D& mean,
                         Eigen::Matrix3d& cov) const noexcept {
  // The particles of cluster `root` (bin_of_ holds each particle's root), or with root < 0
  // those within the gate of `predicted`.
  auto member = [&](int i) {
    const auto ui = static_cast<std::size_t>(i);
    return root >= 0 ? bin_of_[ui] == root : near_prediction(poses_[ui], *predicted);
  };
  // Weighted mean; the yaw as the mean offset from the set's heaviest particle (exact while
  // the set spans less than half a turn, and free of a sin/cos per particle).
  int ref = -1;
  for (int i = 0; i < n_; ++i) {
    if (member(i) && (ref < 0 || weights_[static_cast<std::size_t>(i)] >
                                     weights_[static_cast<std::size_t>(ref)])) {
      ref = i;
    }
  }
  if (ref < 0) return false;
  const double ref_yaw = poses_[static_cast<std::size_t>(ref)].yaw_rad;
  double sw = 0.0;
  double sx = 0.0;
  double sy = 0.0;
  double st = 0.0;
  for (int i = 0; i < n_; ++i) {
    if (!member(i)) continue;
    const auto& p = poses_[static_cast<std::size_t>(i)];
    const double wi = weights_[static_cast<std::size_t>(i)];
    sw += wi;
    sx += wi * p.x_m;
    sy += wi * p.y_m;
    st += wi * yaw_diff(p.yaw_rad, ref_yaw);
  }
  if (!(sw > 0.0)) return false;
  mean = {sx / sw, sy / sw, normalize_angle(ref_yaw + st / sw)};
  cov = Eigen::Matrix3d::Zero();
  for (int i = 0; i < n_; ++i) {
    if (!member(i)) continue;
    const auto& p = poses_[static_cast<std::size_t>(i)];
    const Eigen::Vector3d d(p.x_m - mean.x_m, p.y_m - mean.y_m, yaw_diff(p.yaw_rad, mean.yaw_rad));
    cov += weights_[static_cast<std::size_t>(i)] * (d * d.transpose());
  }
  cov /= sw;
  return true;
}

Amcl::JumpVerdict Amcl::compute_estimate(int beams, const Pose2D& odom) noexcept {
  // Bins of the particles, then connected components of adjacent occupied bins.
  bins_.clear();
  for (int i = 0; i < n_; ++i) {
    const auto& p = poses_[static_cast<std::size_t>(i)];
    int ix = 0;
    int iy = 0;
    int it = 0;
    o_.kld_bins.indices(p, ix, iy, it);
    const int before = bins_.size();
    const int id = bins_.insert(o_.kld_bins.key(ix, iy, it));
    const auto uid = static_cast<std::size_t>(id);
    if (bins_.size() != before) {
      bin_ix_[uid] = ix;
      bin_iy_[uid] = iy;
      bin_iyaw_[uid] = it;
      bin_weight_[uid] = 0.0;
      parent_[uid] = id;
    }
    bin_of_[static_cast<std::size_t>(i)] = id;
    bin_weight_[uid] += weights_[static_cast<std::size_t>(i)];
  }
  const int k = bins_.size();
  auto root = [this](int b) {
    while (parent_[static_cast<std::size_t>(b)] != b) {
      auto& pb = parent_[static_cast<std::size_t>(b)];
      pb = parent_[static_cast<std::size_t>(pb)];  // path halving
      b = pb;
    }
    return b;
  };
  for (int b = 0; b < k; ++b) {
    const auto ub = static_cast<std::size_t>(b);
    for (int dx = -1; dx <= 1; ++dx) {
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dt = -1; dt <= 1; ++dt) {
          if (dx == 0 && dy == 0 && dt == 0) continue;
          const int nb =
              bins_.find(o_.kld_bins.key(bin_ix_[ub] + dx, bin_iy_[ub] + dy, bin_iyaw_[ub] + dt));
          if (nb < 0) continue;
          const int ra = root(b);
          const int rb = root(nb);
          if (ra != rb) parent_[static_cast<std::size_t>(std::max(ra, rb))] = std::min(ra, rb);
        }
      }
    }
  }
  // Cluster weights gathered at the roots.
  int clusters = 0;
  for (int b = 0; b < k; ++b) {
    const int r = root(b);
    if (r == b) {
      ++clusters;
    } else {
      bin_weight_[static_cast<std::size_t>(r)] += bin_weight_[static_cast<std::size_t>(b)];
    }
  }
  int best = -1;
  double best_w = -1.0;
  for (int b = 0; b < k; ++b) {
    if (parent_[static_cast<std::size_t>(b)] == b &&
        bin_weight_[static_cast<std::size_t>(b)] > best_w) {
      best_w = bin_weight_[static_cast<std::size_t>(b)];
      best = b;
    }
  }
  if (best < 0) return JumpVerdict::kFollowed;
  for (int i = 0; i < n_; ++i) {
    const auto ui = static_cast<std::size_t>(i);
    bin_of_[ui] = root(bin_of_[ui]);
  }
  Pose2D mean;
  Eigen::Matrix3d cov;
  if (!cluster_stats(best, nullptr, mean, cov)) return JumpVerdict::kFollowed;

  // Continuity gate (see AmclOptions::jump_gate_xy_m).
  JumpVerdict verdict = JumpVerdict::kFollowed;
  double chosen_w = best_w;
  if (tracking_ && beams > 0 && o_.jump_gate_xy_m > 0.0) {
    const Pose2D predicted = compose(estimate_.pose, between(estimate_.odom, odom));
    if (!near_prediction(mean, predicted)) {
      // The tracked hypothesis: the particles within the gate of the prediction, whichever
      // clusters they belong to (the far weight may sit in the same connected cluster).
      Pose2D t_mean = predicted;
      Eigen::Matrix3d t_cov = estimate_.covariance;  // none left there: dead reckoning
      double t_w = 0.0;
      disputed_kept_ = 0;
      for (int i = 0; i < n_; ++i) {
        const auto ui = static_cast<std::size_t>(i);
        if (near_prediction(poses_[ui], predicted)) {
          t_w += weights_[ui];
          ++disputed_kept_;
        }
      }
      if (t_w > 0.0) (void)cluster_stats(-1, &predicted, t_mean, t_cov);
      const double match_tracked = match_fraction(t_mean, beams);
      // A far cluster counts towards a jump only while its pose explains the scan clearly
      // better than the tracked one (jump_min_match_gain). The heavier one may be no place at
      // all: random particles spread over the map join into one cluster whose mean lies
      // between them (the café, issue 9: 0.68 of the weight, a mean matching 0.33 of the beams
      // against 0.60 at the tracked pose).
      far_streak_ =
          far_match_wins(match_fraction(mean, beams), match_tracked, o_.jump_min_match_gain)
              ? far_streak_ + 1
              : 0;
      if (match_tracked < o_.lost_match_fraction || far_streak_ >= o_.jump_confirm_updates) {
        verdict = JumpVerdict::kTaken;  // a kidnap, or a far hypothesis that has held: follow it
        far_streak_ = 0;
        ++relocalizations_;
      } else {
        verdict = JumpVerdict::kRejected;
        ++jumps_rejected_;
        disputed_pred_ = predicted;
        mean = t_mean;
        cov = t_cov;
        chosen_w = t_w;
      }
    } else {
      far_streak_ = 0;
    }
  }

  estimate_.pose = mean;
  estimate_.covariance = cov;
  estimate_.cluster_weight = chosen_w;
  estimate_.clusters = clusters;
  if (beams > 0) {
    estimate_.match_fraction = match_fraction(mean, beams);
    bad_updates_ = estimate_.match_fraction < o_.lost_match_fraction ? bad_updates_ + 1 : 0;
  }
  const double sigma_xy = std::sqrt(std::max(cov(0, 0), cov(1, 1)));
  const double sigma_yaw = std::sqrt(cov(2, 2));
  if (bad_updates_ >= o_.lost_after_updates) {
    estimate_.health = LocalizationHealth::kLost;
    tracking_ = false;  // nothing left to be continuous with: let the recovery take any cluster
    far_streak_ = 0;
  } else if (verdict == JumpVerdict::kRejected || sigma_xy > o_.localized_max_sigma_xy_m ||
             sigma_yaw > o_.localized_max_sigma_yaw_rad || chosen_w < 0.5) {
    estimate_.health = LocalizationHealth::kUncertain;
  } else {
    estimate_.health = LocalizationHealth::kLocalized;
    tracking_ = true;
  }
  return verdict;
}

AmclUpdateResult Amcl::update(const Pose2D& odom, const LaserScan& scan, bool force) noexcept {
  return update(odom, scan, 0.0, 0.0, force);
}

AmclUpdateResult Amcl::update(const Pose2D& odom, const LaserScan& scan, double pitch_rad,
                              double roll_rad, bool force) noexcept {
  AmclUpdateResult r;
  r.particles = n_;
  if (!initialized_) return r;
  if (!finite(odom)) {
    r.status = AmclUpdateStatus::kInvalidOdometry;
    return r;
  }
  double range_max = 0.0;
  if (!std::isfinite(pitch_rad) || !std::isfinite(roll_rad)) {
    r.status = AmclUpdateStatus::kInvalidOdometry;
    return r;
  }
  const int beams = prepare_beams(scan, pitch_rad, roll_rad, range_max);
  if (beams < 0) {
    r.status = AmclUpdateStatus::kInvalidScan;
    return r;
  }
  if (!have_odom_) {
    last_odom_ = odom;
    have_odom_ = true;
  }
  const double moved = std::hypot(odom.x_m - last_odom_.x_m, odom.y_m - last_odom_.y_m);
  const double turned = std::fabs(angle_diff(odom.yaw_rad, last_odom_.yaw_rad));
  if (!force && !force_next_ && moved < o_.update_min_d_m && turned < o_.update_min_a_rad) {
    r.status = AmclUpdateStatus::kSkippedSmallMotion;
    return r;
  }
  force_next_ = false;
  motion_update(odom);
  last_odom_ = odom;
  ++updates_;
  r.beams_used = beams;
  if (beams == 0) {
    compute_estimate(0, odom);
    estimate_.odom = odom;
    r.status = AmclUpdateStatus::kNoUsableBeams;
    return r;
  }
  update_recovery_averages(sensor_update(beams, range_max, r.temper));
  const JumpVerdict verdict = compute_estimate(beams, odom);
  r.jump_rejected = verdict == JumpVerdict::kRejected;
  r.relocalized = verdict == JumpVerdict::kTaken;
  estimate_.odom = odom;
  // Resample on schedule, and right after a tempered update: the scan said much more than
  // the cloud's spread allows, and waiting would compound the weights below the ESS target.
  // While a far cluster disputes the tracked one, a plain resampling would hand most of the
  // tracked cluster's particles to a hypothesis the gate has not accepted (and draw random
  // ones): see AmclOptions::jump_keep_fraction.
  ++updates_since_resample_;
  if (r.jump_rejected) {
    resample_disputed();
    updates_since_resample_ = 0;
    r.resampled = true;
  } else if (updates_since_resample_ >= o_.resample_interval || r.temper < 1.0) {
    r.random_fraction = random_fraction();
    if (estimate_.health == LocalizationHealth::kLost) {
      r.random_fraction = std::max(r.random_fraction, o_.lost_random_fraction);
    }
    resample(r.random_fraction);
    updates_since_resample_ = 0;
    r.resampled = true;
  }
  r.particles = n_;
  r.status = AmclUpdateStatus::kUpdated;
  return r;
}

Pose2D Amcl::pose_at(const Pose2D& odom_now) const noexcept {
  return compose(estimate_.pose, between(estimate_.odom, odom_now));
}

Pose2D Amcl::map_to_odom() const noexcept {
  return compose(estimate_.pose, inverse(estimate_.odom));
}

}  // namespace incline::core
