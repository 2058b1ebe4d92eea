#include "maps/slam2d/slam2d.h"

#include <algorithm>
#include <cmath>
#include <ctime>
#include <stdexcept>
#include <unordered_set>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <Eigen/Geometry>
#include <Eigen/LU>

namespace incline::maps::slam2d {

namespace {
// Adds the CPU time of this thread over its scope to a statistics field (CPU time, not wall
// time: the figures stay meaningful on a loaded machine).
double thread_cpu_s() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}
class StageTimer {
 public:
  explicit StageTimer(double& sink) : sink_(sink), start_(thread_cpu_s()) {}
  ~StageTimer() { sink_ += thread_cpu_s() - start_; }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  double& sink_;
  double start_;
};
}  // namespace

const char* to_string(ScanStatus s) noexcept {
  switch (s) {
    case ScanStatus::kNodeAdded:
      return "node_added";
    case ScanStatus::kTracked:
      return "tracked";
    case ScanStatus::kOdometryOnly:
      return "odometry_only";
    case ScanStatus::kBadOdometry:
      return "bad_odometry";
    case ScanStatus::kBadScan:
      return "bad_scan";
  }
  return "unknown";
}

const char* to_string(LoopDecision d) noexcept {
  switch (d) {
    case LoopDecision::kAccepted:
      return "accepted";
    case LoopDecision::kRejectedMatch:
      return "rejected_match";
    case LoopDecision::kRejectedCovariance:
      return "rejected_covariance";
    case LoopDecision::kRejectedInconsistent:
      return "rejected_inconsistent";
    case LoopDecision::kRejectedResidual:
      return "rejected_residual";
    case LoopDecision::kInvalid:
      return "invalid";
  }
  return "unknown";
}

Slam2DOptions::Slam2DOptions() {
  // Sequential matching: windows wide enough for the worst odometry steps of the CSAIL log
  // (0.46 m, 24° between scans), with a prior that settles ambiguous scenes.
  local_matcher.linear_window_m = 0.5;
  local_matcher.angular_window_rad = 0.45;
  local_matcher.prior_linear_weight_per_m2 = 0.5;
  local_matcher.prior_angular_weight_per_rad2 = 0.5;
  // Loop closures: the window shrinks with the graph's certainty (see loop_window_sigmas);
  // these are its largest half-widths.
  loop_matcher.linear_window_m = 2.0;
  loop_matcher.angular_window_rad = 0.5;
  loop_matcher.min_score = 0.55;
  loop_matcher.prior_linear_weight_per_m2 = 0.0;
  loop_matcher.prior_angular_weight_per_rad2 = 0.0;
  loop_matcher.ambiguity_ratio = 0.9;
  loop_matcher.refine_prior_linear_std_m = 10.0;
  loop_matcher.refine_prior_angular_std_rad = 1.0;
}

std::vector<Eigen::Vector3f> voxel_downsample(const std::vector<Eigen::Vector3f>& cloud,
                                              double voxel_m) {
  if (voxel_m <= 0.0) return cloud;
  std::vector<Eigen::Vector3f> out;
  std::unordered_set<std::uint64_t> seen;
  seen.reserve(cloud.size());
  const double inv = 1.0 / voxel_m;
  for (const auto& p : cloud) {
    if (!p.allFinite()) continue;
    // 21 bits per axis: ±52 km at 5 cm voxels, far beyond a building.
    auto key = [&](float v) {
      return static_cast<std::uint64_t>(
                 static_cast<std::int64_t>(std::floor(static_cast<double>(v) * inv)) + (1 << 20)) &
             0x1FFFFFu;
    };
    const std::uint64_t k = (key(p.x()) << 42) | (key(p.y()) << 21) | key(p.z());
    if (seen.insert(k).second) out.push_back(p);
  }
  return out;
}

Slam2D::Slam2D(const Slam2DOptions& options)
    : options_(options),
      local_matcher_(options.local_matcher),
      loop_matcher_(options.loop_matcher),
      local_grid_(options.grid),
      loop_grid_(options.grid) {}

NodeInfo Slam2D::node(int id) const {
  if (id < 0 || id >= node_count()) throw std::out_of_range("Slam2D::node: bad id");
  const Node& n = nodes_[static_cast<std::size_t>(id)];
  return {id, n.stamp_ns, n.scan_index, graph_.pose(id), n.payload};
}

std::vector<NodeInfo> Slam2D::nodes() const {
  std::vector<NodeInfo> out;
  out.reserve(nodes_.size());
  for (int i = 0; i < node_count(); ++i) out.push_back(node(i));
  return out;
}

core::Pose2D Slam2D::scan_pose(int scan_index) const {
  const ScanRef& s = scans_.at(static_cast<std::size_t>(scan_index));
  return core::compose(graph_.pose(s.node), s.relative);
}

std::int64_t Slam2D::scan_stamp_ns(int scan_index) const {
  return scans_.at(static_cast<std::size_t>(scan_index)).stamp_ns;
}

std::optional<core::Pose2D> Slam2D::laser_pose_at(std::int64_t stamp_ns) const {
  if (scans_.empty() || stamp_ns < scans_.front().stamp_ns || stamp_ns > scans_.back().stamp_ns) {
    return std::nullopt;
  }
  const auto it = std::lower_bound(scans_.begin(), scans_.end(), stamp_ns,
                                   [](const ScanRef& s, std::int64_t t) { return s.stamp_ns < t; });
  const int hi = static_cast<int>(it - scans_.begin());
  if (it->stamp_ns == stamp_ns || hi == 0) return scan_pose(hi);
  const core::Pose2D a = scan_pose(hi - 1);
  const core::Pose2D b = scan_pose(hi);
  const double f =
      static_cast<double>(stamp_ns - scans_[static_cast<std::size_t>(hi - 1)].stamp_ns) /
      static_cast<double>(it->stamp_ns - scans_[static_cast<std::size_t>(hi - 1)].stamp_ns);
  // Along the relative motion, so the heading interpolates the short way round.
  const core::Pose2D d = core::between(a, b);
  return core::compose(a, {f * d.x_m, f * d.y_m, f * d.yaw_rad});
}

std::optional<core::Pose2D> Slam2D::base_pose_at(std::int64_t stamp_ns) const {
  const auto laser = laser_pose_at(stamp_ns);
  if (!laser) return std::nullopt;
  return core::compose(*laser, core::inverse(options_.laser_in_base));
}

const ScanPoints& Slam2D::node_points(int id) const {
  return nodes_.at(static_cast<std::size_t>(id)).points;
}

bool Slam2D::attach_payload(int node, std::shared_ptr<const KeyframePayload> payload) {
  if (node < 0 || node >= node_count()) return false;
  nodes_[static_cast<std::size_t>(node)].payload = std::move(payload);
  return true;
}

Eigen::Matrix3d Slam2D::odometry_information(const core::Pose2D& delta) const {
  const auto& o = options_.odometry;
  const double d = std::hypot(delta.x_m, delta.y_m);
  const double lin = o.linear_std_m + o.linear_std_per_m * d;
  const double ang =
      o.angular_std_rad + o.angular_std_per_rad * std::abs(delta.yaw_rad) + o.angular_std_per_m * d;
  Eigen::Matrix3d info = Eigen::Matrix3d::Zero();
  info(0, 0) = info(1, 1) = 1.0 / (lin * lin);
  info(2, 2) = 1.0 / (ang * ang);
  return info;
}

Eigen::Matrix3d Slam2D::to_edge_information(const Eigen::Matrix3d& world_covariance,
                                            double yaw_rad) {
  // The edge residual lives in the frame of the measured pose: rotate the translation block.
  Eigen::Matrix3d g = Eigen::Matrix3d::Identity();
  const double c = std::cos(yaw_rad);
  const double s = std::sin(yaw_rad);
  g.topLeftCorner<2, 2>() << c, s, -s, c;
  const Eigen::Matrix3d cov = g * world_covariance * g.transpose();
  return (0.5 * (cov + cov.transpose())).inverse();
}

void Slam2D::build_chain_map(int first, int last, const Eigen::Vector2d& lo,
                             const Eigen::Vector2d& hi, CorrelationGrid& grid, int levels) {
  map_points_.clear();
  for (int i = first; i <= last; ++i) {
    append_map_points(graph_.pose(i), nodes_[static_cast<std::size_t>(i)].points, map_points_);
  }
  grid.build(map_points_, lo, hi, levels);
}

void Slam2D::rebuild_local_map(const core::Pose2D& prior) {
  const int last = node_count() - 1;
  int first = last;
  const double newest = nodes_[static_cast<std::size_t>(last)].travel_m;
  while (first > 0 && last - (first - 1) < options_.local_map_nodes &&
         newest - nodes_[static_cast<std::size_t>(first - 1)].travel_m <=
             options_.local_map_max_travel_m) {
    --first;
  }
  Eigen::Vector2d lo;
  Eigen::Vector2d hi;
  ScanMatcher::query_region(points_, prior, local_matcher_.window(), lo, hi);
  lo.array() -= options_.local_map_slack_m;
  hi.array() += options_.local_map_slack_m;
  local_region_min_ = lo;
  local_region_max_ = hi;
  build_chain_map(first, last, lo, hi, local_grid_,
                  local_matcher_.levels_needed(options_.grid.resolution_m));
  local_map_dirty_ = false;
}

void Slam2D::refresh_last_pose() {
  if (!scans_.empty()) last_pose_ = scan_pose(scan_count() - 1);
}

LaserTilt Slam2D::laser_tilt(const BaseTilt& tilt) const {
  LaserTilt t;
  const double yl = options_.laser_in_base.yaw_rad;
  const Eigen::Matrix3d level_R_base =
      (Eigen::AngleAxisd(tilt.pitch_rad, Eigen::Vector3d::UnitY()) *
       Eigen::AngleAxisd(tilt.roll_rad, Eigen::Vector3d::UnitX()))
          .toRotationMatrix();
  const Eigen::Matrix3d base_R_laser = Eigen::AngleAxisd(yl, Eigen::Vector3d::UnitZ()).matrix();
  t.level_R_laser = base_R_laser.transpose() * level_R_base * base_R_laser;
  if (options_.laser_height_m > 0.0) {
    const Eigen::Vector3d mount(options_.laser_in_base.x_m, options_.laser_in_base.y_m,
                                options_.laser_height_m);
    // Stays > 0 for any tilt a base survives (the mount is above its wheels).
    t.origin_height_m = std::max(1e-3, (level_R_base * mount).z());
  }
  return t;
}

ScanUpdate Slam2D::add_scan(const core::LaserScan& scan, const core::Pose2D& odom_base,
                            const BaseTilt& tilt) {
  ScanUpdate up;
  if (!std::isfinite(odom_base.x_m) || !std::isfinite(odom_base.y_m) ||
      !std::isfinite(odom_base.yaw_rad) || !std::isfinite(tilt.roll_rad) ||
      !std::isfinite(tilt.pitch_rad)) {
    up.status = ScanStatus::kBadOdometry;
    return up;
  }
  const bool tilted = tilt.roll_rad != 0.0 || tilt.pitch_rad != 0.0;
  const LaserTilt lt = tilted || options_.laser_height_m > 0.0 ? laser_tilt(tilt) : LaserTilt{};
  if (extract_scan_points(scan, options_.points, points_, lt) != ScanPointsStatus::kOk) {
    up.status = ScanStatus::kBadScan;
    return up;
  }
  stats_.floor_hits += points_.floor_hits;
  const core::Pose2D odom = core::compose(odom_base, options_.laser_in_base);
  ++stats_.scans;
  up.scan_index = scan_count();

  if (nodes_.empty()) {
    // The map frame starts at the first odometry pose, so unmatched output stays comparable
    // with the odometry.
    Node n;
    n.stamp_ns = scan.stamp_ns;
    n.scan_index = up.scan_index;
    n.odom = odom;
    n.points = points_;
    nodes_.push_back(std::move(n));
    graph_.add_node(odom);
    scans_.push_back({scan.stamp_ns, 0, {}});
    last_pose_ = odom;
    last_odom_ = odom;
    local_map_dirty_ = true;
    ++stats_.nodes;
    up.status = ScanStatus::kNodeAdded;
    up.node = 0;
    up.pose = odom;
    return up;
  }

  const core::Pose2D prior = core::compose(last_pose_, core::between(last_odom_, odom));
  if (!local_map_dirty_) {
    // A scan that reaches beyond the region the map was built for needs a new one (the
    // grid itself may be smaller: it stops where the map points stop).
    Eigen::Vector2d lo;
    Eigen::Vector2d hi;
    ScanMatcher::query_region(points_, prior, local_matcher_.window(), lo, hi);
    local_map_dirty_ = (lo.array() < local_region_min_.array()).any() ||
                       (hi.array() > local_region_max_.array()).any();
  }
  if (local_map_dirty_) {
    StageTimer t(stats_.local_map_s);
    rebuild_local_map(prior);
  }
  MatchResult m;
  {
    StageTimer t(stats_.local_match_s);
    m = local_matcher_.match(points_, prior, local_grid_);
  }
  up.match_status = m.status;
  up.match_score = m.score;
  const bool matched = m.status == MatchStatus::kOk;
  if (!matched) ++stats_.match_failures;
  const core::Pose2D pose = matched ? m.pose : prior;

  const int last = node_count() - 1;
  const core::Pose2D rel = core::between(graph_.pose(last), pose);
  const bool moved = std::hypot(rel.x_m, rel.y_m) >= options_.node_min_travel_m ||
                     std::abs(rel.yaw_rad) >= options_.node_min_rotation_rad;
  if (!moved) {
    scans_.push_back({scan.stamp_ns, last, rel});
    up.status = matched ? ScanStatus::kTracked : ScanStatus::kOdometryOnly;
    up.pose = pose;
    last_pose_ = pose;
    last_odom_ = odom;
    return up;
  }

  Node n;
  n.stamp_ns = scan.stamp_ns;
  n.scan_index = up.scan_index;
  n.odom = odom;
  n.travel_m = nodes_.back().travel_m +
               std::hypot(pose.x_m - graph_.pose(last).x_m, pose.y_m - graph_.pose(last).y_m);
  n.points = points_;
  const core::Pose2D odom_delta = core::between(nodes_.back().odom, odom);
  nodes_.push_back(std::move(n));
  const int id = graph_.add_node(pose);
  PoseGraphEdge oe;
  oe.from = last;
  oe.to = id;
  oe.measurement = odom_delta;
  oe.information = odometry_information(odom_delta);
  oe.kind = EdgeKind::kOdometry;
  graph_.add_edge(oe);
  if (matched) {
    PoseGraphEdge me;
    me.from = last;
    me.to = id;
    me.measurement = rel;
    me.information = to_edge_information(m.covariance, pose.yaw_rad);
    me.kind = EdgeKind::kScanMatch;
    graph_.add_edge(me);
  }
  scans_.push_back({scan.stamp_ns, id, {}});
  ++stats_.nodes;
  local_map_dirty_ = true;
  last_pose_ = pose;
  last_odom_ = odom;
  up.status = matched ? ScanStatus::kNodeAdded : ScanStatus::kOdometryOnly;
  up.node = id;
  if (options_.loop_closure) find_loop_closures(id, up);
  up.pose = scan_pose(up.scan_index);
  return up;
}

void Slam2D::find_loop_closures(int node, ScanUpdate& update) {
  const Node& cur = nodes_[static_cast<std::size_t>(node)];
  const core::Pose2D& here = graph_.pose(node);
  const double r2 = options_.loop_search_radius_m * options_.loop_search_radius_m;
  // Runs of consecutive candidate nodes; each run's closest node anchors a loop map.
  struct Run {
    int anchor = -1;
    double d2 = 0.0;
  };
  std::vector<Run> runs;
  int prev = -2;
  for (int i = 0; i < node; ++i) {
    if (cur.travel_m - nodes_[static_cast<std::size_t>(i)].travel_m < options_.loop_min_travel_m) {
      break;  // travel grows with the index: the rest are too recent
    }
    const core::Pose2D& p = graph_.pose(i);
    const double d2 =
        (p.x_m - here.x_m) * (p.x_m - here.x_m) + (p.y_m - here.y_m) * (p.y_m - here.y_m);
    if (d2 > r2) continue;
    if (i != prev + 1 || runs.empty()) {
      runs.push_back({i, d2});
    } else if (d2 < runs.back().d2) {
      runs.back() = {i, d2};
    }
    prev = i;
  }
  if (runs.empty()) return;
  std::sort(runs.begin(), runs.end(), [](const Run& a, const Run& b) { return a.d2 < b.d2; });
  const int attempts =
      std::min(static_cast<int>(runs.size()), std::max(0, options_.loop_max_attempts_per_node));
  std::vector<int> added;
  bool have_marginals = false;
  {
    StageTimer t(stats_.consistency_s);
    have_marginals = marginals_.compute(graph_);
  }
  for (int k = 0; k < attempts; ++k) {
    const int anchor = runs[static_cast<std::size_t>(k)].anchor;
    // Search as wide as the graph is unsure of where `node` is relative to `anchor`.
    SearchWindow window = loop_matcher_.window();
    if (have_marginals) {
      PoseGraphEdge probe;
      probe.from = anchor;
      probe.to = node;
      probe.measurement = core::between(graph_.pose(anchor), here);
      const Eigen::Matrix3d s = marginals_.edge_covariance(probe);
      const Eigen::SelfAdjointEigenSolver<Eigen::Matrix2d> eig(s.topLeftCorner<2, 2>());
      const double lin = std::sqrt(std::max(0.0, eig.eigenvalues().maxCoeff()));
      const double ang = std::sqrt(std::max(0.0, s(2, 2)));
      window.linear_m = std::min(
          window.linear_m, options_.loop_min_linear_window_m + options_.loop_window_sigmas * lin);
      window.angular_rad = std::min(window.angular_rad, options_.loop_min_angular_window_rad +
                                                            options_.loop_window_sigmas * ang);
    }
    const int levels = ScanMatcher::levels_needed(options_.grid.resolution_m, window);
    int first = std::max(0, anchor - options_.loop_chain_half_nodes);
    int last = anchor + options_.loop_chain_half_nodes;
    // Keep the loop map out of the recent past.
    while (last > anchor && cur.travel_m - nodes_[static_cast<std::size_t>(last)].travel_m <
                                options_.loop_min_travel_m) {
      --last;
    }
    {
      StageTimer t(stats_.loop_map_s);
      Eigen::Vector2d lo;
      Eigen::Vector2d hi;
      ScanMatcher::query_region(cur.points, here, window, lo, hi);
      build_chain_map(first, last, lo, hi, loop_grid_, levels);
    }
    ++stats_.loop_attempts;
    ++update.loop_attempts;
    MatchResult m;
    {
      StageTimer t(stats_.loop_match_s);
      m = loop_matcher_.match(cur.points, here, loop_grid_, window);
    }
    LoopDecision decision = LoopDecision::kRejectedMatch;
    if (m.status == MatchStatus::kOk) {
      const double lin =
          std::sqrt(std::max(m.covariance(0, 0), m.covariance(1, 1)) +
                    std::abs(m.covariance(0, 1)));  // bounds the larger axis of the 2x2 ellipse
      const double ang = std::sqrt(m.covariance(2, 2));
      if (lin > options_.loop_max_linear_std_m || ang > options_.loop_max_angular_std_rad) {
        decision = LoopDecision::kRejectedCovariance;
      } else {
        PoseGraphEdge e;
        e.from = anchor;
        e.to = node;
        e.measurement = core::between(graph_.pose(anchor), m.pose);
        e.information = to_edge_information(m.covariance, m.pose.yaw_rad);
        e.kind = EdgeKind::kLoopClosure;
        const int idx = try_add_closure(e, have_marginals ? &marginals_ : nullptr, decision);
        if (idx >= 0) added.push_back(idx);
        if (decision == LoopDecision::kRejectedInconsistent) {
          const std::vector<PoseGraphEdge> group = pend_inconsistent(e, node);
          for (const auto& g : group) added.push_back(graph_.add_edge(g));
          if (!group.empty()) {
            decision = LoopDecision::kAccepted;
            stats_.loops_accepted_in_groups += static_cast<int>(group.size());
            // The group's earlier members were counted as refused when they came.
            stats_.loops_rejected_inconsistent -= static_cast<int>(group.size()) - 1;
          }
        }
      }
    }
    switch (decision) {
      case LoopDecision::kRejectedMatch:
        ++stats_.loops_rejected_match;
        break;
      case LoopDecision::kRejectedCovariance:
        ++stats_.loops_rejected_covariance;
        break;
      case LoopDecision::kRejectedInconsistent:
        ++stats_.loops_rejected_inconsistent;
        break;
      default:
        break;
    }
    if (decision != LoopDecision::kAccepted) ++update.loops_rejected;
  }
  if (added.empty()) return;
  const int kept = optimize_with_check(added);
  update.loops_accepted = kept;
  update.loops_rejected += static_cast<int>(added.size()) - kept;
  update.optimized = true;
}

bool Slam2D::pairwise_consistent(const PoseGraphEdge& a, const PoseGraphEdge& b) const {
  // a.from → a.to (a's measurement) → b.to (the graph, recent side) → b.from (b's measurement
  // backwards) → a.from (the graph, old side): the identity when both closures are right.
  const core::Pose2D cycle = core::compose(
      core::compose(
          core::compose(a.measurement, core::between(graph_.pose(a.to), graph_.pose(b.to))),
          core::inverse(b.measurement)),
      core::between(graph_.pose(b.from), graph_.pose(a.from)));
  return std::hypot(cycle.x_m, cycle.y_m) <= options_.loop_group_max_linear_m &&
         std::abs(cycle.yaw_rad) <= options_.loop_group_max_angular_rad;
}

std::vector<PoseGraphEdge> Slam2D::pend_inconsistent(const PoseGraphEdge& edge, int node) {
  std::vector<PoseGraphEdge> group;
  if (options_.loop_group_min_size <= 0) return group;
  std::erase_if(pending_, [&](const PendingClosure& p) {
    return node - p.node > options_.loop_group_window_nodes;
  });
  // Greedy clique around the newcomer, newest members first.
  std::vector<std::size_t> members;
  for (std::size_t k = pending_.size(); k-- > 0;) {
    const PoseGraphEdge& cand = pending_[k].edge;
    if (!pairwise_consistent(edge, cand)) continue;
    bool with_all = true;
    for (std::size_t m : members)
      with_all = with_all && pairwise_consistent(pending_[m].edge, cand);
    if (with_all) members.push_back(k);
  }
  if (static_cast<int>(members.size()) + 1 < options_.loop_group_min_size) {
    pending_.push_back({edge, node});
    return group;
  }
  group.push_back(edge);
  std::sort(members.begin(), members.end());
  for (std::size_t k = members.size(); k-- > 0;) {
    group.push_back(pending_[members[k]].edge);
    pending_.erase(pending_.begin() + static_cast<std::ptrdiff_t>(members[k]));
  }
  return group;
}

int Slam2D::try_add_closure(const PoseGraphEdge& edge, const PoseGraphMarginals* marginals,
                            LoopDecision& decision) {
  if (options_.loop_max_innovation_chi2 > 0.0) {
    StageTimer t(stats_.consistency_s);
    if (marginals == nullptr) {
      if (!marginals_.compute(graph_)) {
        decision = LoopDecision::kRejectedInconsistent;
        return -1;
      }
      marginals = &marginals_;
    }
    const double chi2 = marginals->innovation_chi2(edge);
    if (chi2 < 0.0 || chi2 > options_.loop_max_innovation_chi2) {
      decision = LoopDecision::kRejectedInconsistent;
      return -1;
    }
  }
  decision = LoopDecision::kAccepted;
  return graph_.add_edge(edge);
}

int Slam2D::optimize_with_check(const std::vector<int>& new_edges) {
  StageTimer t(stats_.optimize_s);
  const std::vector<core::Pose2D> saved = graph_.poses();
  graph_.optimize(options_.spa);
  ++stats_.optimizations;
  int kept = static_cast<int>(new_edges.size());
  if (options_.loop_max_residual_chi2 > 0.0) {
    bool dropped = false;
    for (int e : new_edges) {
      if (graph_.edge_chi2(e) > options_.loop_max_residual_chi2) {
        graph_.set_edge_active(e, false);
        ++stats_.loops_rejected_residual;
        --kept;
        dropped = true;
      }
    }
    if (dropped) {
      graph_.set_poses(saved);
      if (kept > 0) {
        graph_.optimize(options_.spa);
        ++stats_.optimizations;
      }
    }
  }
  stats_.loops_accepted += kept;
  ++graph_version_;
  local_map_dirty_ = true;
  refresh_last_pose();
  return kept;
}

LoopDecision Slam2D::add_loop_closure(int from, int to, const core::Pose2D& measurement,
                                      const Eigen::Matrix3d& covariance) {
  if (from < 0 || to < 0 || from >= node_count() || to >= node_count() || from == to ||
      !covariance.allFinite() || !std::isfinite(measurement.x_m) ||
      !std::isfinite(measurement.y_m) || !std::isfinite(measurement.yaw_rad)) {
    return LoopDecision::kInvalid;
  }
  const Eigen::Matrix3d sym = 0.5 * (covariance + covariance.transpose());
  Eigen::LLT<Eigen::Matrix3d> llt(sym);
  if (llt.info() != Eigen::Success) return LoopDecision::kInvalid;
  PoseGraphEdge e;
  e.from = from;
  e.to = to;
  e.measurement = measurement;
  e.information = sym.inverse();
  e.kind = EdgeKind::kLoopClosure;
  LoopDecision decision = LoopDecision::kInvalid;
  ++stats_.loop_attempts;
  const int idx = try_add_closure(e, nullptr, decision);
  std::vector<int> added;
  if (idx >= 0) {
    added.push_back(idx);
  } else {
    // Refused alone; it may complete a group of closures that agree with each other.
    const std::vector<PoseGraphEdge> group = pend_inconsistent(e, std::max(from, to));
    if (group.empty()) {
      ++stats_.loops_rejected_inconsistent;
      return decision;
    }
    for (const auto& g : group) added.push_back(graph_.add_edge(g));
    stats_.loops_accepted_in_groups += static_cast<int>(group.size());
    stats_.loops_rejected_inconsistent -= static_cast<int>(group.size()) - 1;
  }
  optimize_with_check(added);
  // added[0] is this call's closure in both cases.
  return graph_.edge(added.front()).active ? LoopDecision::kAccepted
                                           : LoopDecision::kRejectedResidual;
}

}  // namespace incline::maps::slam2d
