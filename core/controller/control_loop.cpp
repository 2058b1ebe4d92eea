#include "core/controller/control_loop.h"

#include <algorithm>
#include <cmath>

namespace incline::core::controller {
namespace {

constexpr double kNsToS = 1e-9;

Pose2D interpolate(const Pose2D& a, const Pose2D& b, double f) noexcept {
  return {a.x_m + f * (b.x_m - a.x_m), a.y_m + f * (b.y_m - a.y_m),
          normalize_angle(a.yaw_rad + f * angle_diff(b.yaw_rad, a.yaw_rad))};
}

std::uint8_t health_code(LocalizationHealth h) noexcept {
  switch (h) {
    case LocalizationHealth::kUninitialized:
      return 0;
    case LocalizationHealth::kLocalized:
      return 1;
    case LocalizationHealth::kUncertain:
      return 2;
    case LocalizationHealth::kLost:
      return 3;
  }
  return 0;
}

bool moving(const drivers::segway::SegwayState& s) noexcept {
  return std::abs(s.v_mps) > 0.02 || std::abs(s.w_radps) > 0.02 ||
         std::abs(s.commanded_v_mps) > 1e-3 || std::abs(s.commanded_w_radps) > 1e-3;
}

}  // namespace

navigator::LocalStatus local_status(LocalPlannerStatus s) noexcept {
  switch (s) {
    case LocalPlannerStatus::kIdle:
      return navigator::LocalStatus::kIdle;
    case LocalPlannerStatus::kTurningInPlace:
    case LocalPlannerStatus::kFollowing:
    case LocalPlannerStatus::kTurningAtGoal:
      return navigator::LocalStatus::kFollowing;
    case LocalPlannerStatus::kGoalReached:
      return navigator::LocalStatus::kGoalReached;
    case LocalPlannerStatus::kPathBlocked:
      return navigator::LocalStatus::kBlocked;
    case LocalPlannerStatus::kBandBroken:
    case LocalPlannerStatus::kInvalidPlan:
      return navigator::LocalStatus::kBandBroken;
  }
  return navigator::LocalStatus::kIdle;
}

ControlLoop::ControlLoop(const ControllerOptions& options, Channels& channels)
    : o_(options), ch_(channels) {}

ControlLoop::~ControlLoop() = default;

Expected<std::unique_ptr<ControlLoop>> ControlLoop::create(const ControllerOptions& options,
                                                           const ControlDevices& devices,
                                                           const NavigationMaps* maps,
                                                           Channels& channels) {
  std::unique_ptr<ControlLoop> loop(new ControlLoop(options, channels));
  if (auto r = loop->init(devices, maps); !r) return Error{r.error()};
  return loop;
}

Expected<void> ControlLoop::init(const ControlDevices& devices, const NavigationMaps* maps) {
  if (devices.can == nullptr) return Error{"control loop: no CAN bus for the Segway"};
  if (devices.laser == nullptr) return Error{"control loop: no byte stream for the Hokuyo"};
  if (const char* e = navigator::check_options(o_.navigator); e != nullptr) {
    return Error{std::string("navigator: ") + e};
  }
  if (const char* e = safety::check_options(o_.safety); e != nullptr) {
    return Error{std::string("safety: ") + e};
  }
  base_ = std::make_unique<drivers::segway::SegwayDriver>(*devices.can, o_.segway);
  laser_ = std::make_unique<drivers::hokuyo::HokuyoDriver>(*devices.laser, o_.hokuyo);
  depth_ = devices.depth;
  if (depth_ != nullptr && o_.mode == Mode::kMapping) {
    if (!depth_->grab_is_realtime_safe()) {
      return Error{"control loop: depth source '" + std::string(depth_->name()) +
                   "' cannot be polled from the control thread"};
    }
    depth_frame_.allocate(depth_->info());
    cloud_converter_ =
        std::make_unique<drivers::rgbd::DepthCloudConverter>(depth_->info(), o_.cloud);
    cloud_ = cloud_converter_->make_cloud();
  }
  scan_ = std::make_unique<LaserScan>();
  scan_msg_ = std::make_unique<ScanMsg>();
  request_msg_ = std::make_unique<PlanRequestMsg>();
  navigator_ = std::make_unique<navigator::Navigator>(o_.navigator);
  safety_ = std::make_unique<safety::SafetySupervisor>(o_.safety);
  base_starting_ = true;

  if (o_.mode == Mode::kNavigate) {
    if (maps == nullptr || maps->traversable == nullptr || maps->laser == nullptr) {
      return Error{"control loop: navigate mode needs the traversable and the laser map"};
    }
    amcl_ = std::make_unique<Amcl>();
    AmclOptions ao = o_.amcl;
    ao.seed = o_.amcl.seed ^ (o_.seed * 0x9E3779B97F4A7C15ULL);
    if (auto r = amcl_->init(*maps->laser, ao); !r) return Error{"amcl: " + r.error()};
    costmap_ = std::make_unique<maps::LocalCostmap>();
    if (auto r = costmap_->init(o_.costmap); !r) return Error{"local costmap: " + r.error()};
    costmap_->set_static_map(maps->traversable);
    if (maps->ground != nullptr && o_.slope_aware) {
      ground_ = *maps->ground;
      costmap_->set_ground_surface(&ground_);
    }
    clearance_ = std::make_unique<CostmapClearance>(*costmap_);
    local_ = std::make_unique<LocalPlanner>();
    if (auto r = local_->init(o_.local_planner); !r) return Error{"local planner: " + r.error()};
  }
  return {};
}

rt::AddStageStatus ControlLoop::register_stages(rt::Executive& e) {
  executive_ = &e;
  struct Entry {
    const char* name;
    void (ControlLoop::*fn)(const rt::CycleInfo&) noexcept;
  };
  const Entry entries[] = {
      {"drivers", &ControlLoop::stage_drivers},     {"odometry", &ControlLoop::stage_odometry},
      {"amcl", &ControlLoop::stage_amcl},           {"costmap", &ControlLoop::stage_costmap},
      {"navigator", &ControlLoop::stage_navigator}, {"band", &ControlLoop::stage_band},
      {"safety", &ControlLoop::stage_safety},       {"can_out", &ControlLoop::stage_can_out},
  };
  for (const auto& en : entries) {
    rt::StageOptions so;
    so.name = en.name;
    auto fn = en.fn;
    const auto s = e.add_stage(so, [this, fn](const rt::CycleInfo& c) { (this->*fn)(c); });
    if (s != rt::AddStageStatus::kOk) return s;
  }
  return rt::AddStageStatus::kOk;
}

void ControlLoop::set_initial_pose(const InitialPose& p) {
  if (!amcl_) return;
  if (p.global) {
    amcl_->global_localization();
  } else {
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    cov(0, 0) = p.std_xy_m * p.std_xy_m;
    cov(1, 1) = p.std_xy_m * p.std_xy_m;
    cov(2, 2) = p.std_yaw_rad * p.std_yaw_rad;
    amcl_->set_pose(p.guess, cov);
  }
  pose_ = p.guess;
  standstill_left_ = o_.standstill_updates;
}

void ControlLoop::log(std::int64_t t_ns, LogKind kind, double a, double b, double c) noexcept {
  if (!ch_.log.try_push(LogEvent{t_ns, kind, a, b, c})) ++counters_.log_dropped;
}

// ---- drivers ----------------------------------------------------------------------------

void ControlLoop::stage_drivers(const rt::CycleInfo& c) noexcept {
  now_ns_ = c.wake_ns;
  ++cycle_;
  if (executive_ != nullptr) {
    const std::uint64_t misses = executive_->deadline_misses();
    deadline_missed_ = misses > last_misses_;
    last_misses_ = misses;
  }
  base_->poll(now_ns_);
  laser_->poll(now_ns_);
  have_scan_ = laser_->take_scan(*scan_);
  if (have_scan_) {
    ++counters_.scans;
    last_scan_ns_ = scan_->stamp_ns;
  }
}

// ---- odometry ---------------------------------------------------------------------------

ControlLoop::OdomSample ControlLoop::odom_at(std::int64_t t_ns) const noexcept {
  if (odom_count_ == 0) return {t_ns, last_odom_, z_m_};
  const auto at = [&](std::size_t k) -> const OdomSample& {  // k = 0: newest
    return odom_hist_[(odom_head_ + kOdomHistory - 1 - k) % kOdomHistory];
  };
  if (t_ns >= at(0).t_ns) return at(0);
  for (std::size_t k = 1; k < odom_count_; ++k) {
    const OdomSample& older = at(k);
    if (older.t_ns <= t_ns) {
      const OdomSample& newer = at(k - 1);
      const double span = static_cast<double>(newer.t_ns - older.t_ns);
      const double f = span > 0 ? static_cast<double>(t_ns - older.t_ns) / span : 1.0;
      return {t_ns, interpolate(older.odom, newer.odom, f),
              older.z_m + f * (newer.z_m - older.z_m)};
    }
  }
  return at(odom_count_ - 1);
}

void ControlLoop::stage_odometry(const rt::CycleInfo&) noexcept {
  const auto& s = base_->state();
  if (!s.odom_valid) return;
  if (have_odom_) {
    // Height from the base's pitch (REP-103: nose down positive, so climbing is pitch < 0).
    const double dx = s.odom.x_m - last_odom_.x_m;
    const double dy = s.odom.y_m - last_odom_.y_m;
    const double forward = dx * std::cos(last_odom_.yaw_rad) + dy * std::sin(last_odom_.yaw_rad);
    z_m_ -= std::tan(s.pitch_rad) * forward;
  }
  last_odom_ = s.odom;
  have_odom_ = true;
  odom_hist_[odom_head_] = {now_ns_, s.odom, z_m_};
  odom_head_ = (odom_head_ + 1) % kOdomHistory;
  odom_count_ = std::min(odom_count_ + 1, kOdomHistory);

  if (o_.mode == Mode::kMapping) {
    pose_ = s.odom;
    if (have_scan_) {
      const OdomSample os = odom_at(scan_->stamp_ns + o_.scan_time_offset_ns);
      scan_msg_->scan = *scan_;
      scan_msg_->odom = os.odom;
      scan_msg_->odom_z_m = os.z_m;
      scan_msg_->roll_rad = s.roll_rad;
      scan_msg_->pitch_rad = s.pitch_rad;
      if (!ch_.scans.try_push(*scan_msg_)) {
        ++counters_.scans_dropped;
        log(now_ns_, LogKind::kQueueFull, 2);
      }
    }
    if (depth_ != nullptr && cloud_converter_ &&
        depth_->grab(depth_frame_, now_ns_) == drivers::rgbd::DepthStatus::kOk) {
      ++counters_.depth_frames;
      if (cloud_sink_ != nullptr &&
          cloud_converter_->convert(depth_frame_, cloud_) == drivers::rgbd::CloudStatus::kOk) {
        const OdomSample os = odom_at(depth_frame_.stamp_ns);
        const auto& m = o_.mounts;
        const Eigen::Isometry3f odom_T_base =
            Eigen::Translation3f(static_cast<float>(os.odom.x_m), static_cast<float>(os.odom.y_m),
                                 static_cast<float>(os.z_m)) *
            Eigen::AngleAxisf(static_cast<float>(os.odom.yaw_rad), Eigen::Vector3f::UnitZ()) *
            Eigen::AngleAxisf(static_cast<float>(s.pitch_rad), Eigen::Vector3f::UnitY()) *
            Eigen::AngleAxisf(static_cast<float>(s.roll_rad), Eigen::Vector3f::UnitX());
        const Eigen::Isometry3f base_T_camera =
            Eigen::Translation3f(static_cast<float>(m.camera_x_m), static_cast<float>(m.camera_y_m),
                                 static_cast<float>(m.camera_z_m)) *
            Eigen::AngleAxisf(static_cast<float>(m.camera_pitch_down_rad),
                              Eigen::Vector3f::UnitY());
        cloud_sink_->publish(cloud_, odom_T_base * base_T_camera, depth_frame_.stamp_ns);
      }
    }
  }
}

// ---- amcl -------------------------------------------------------------------------------

void ControlLoop::stage_amcl(const rt::CycleInfo&) noexcept {
  loc_correction_xy_m_ = 0.0;
  loc_correction_yaw_rad_ = 0.0;
  if (!amcl_ || !have_odom_) return;
  if (have_scan_) {
    const OdomSample os = odom_at(scan_->stamp_ns + o_.scan_time_offset_ns);
    const Pose2D predicted = amcl_->pose_at(os.odom);
    const bool standstill = !moving(base_->state());
    // Held while replanning, the robot may be blocked by a scan its (wrong) pose cannot
    // explain — a kidnap: standstill updates let the filter check itself, as when localizing.
    const bool localizing = navigator_->state() == navigator::MissionState::kLocalizing ||
                            navigator_->state() == navigator::MissionState::kIdle ||
                            navigator_->state() == navigator::MissionState::kReplanning;
    const bool force = standstill && localizing && standstill_left_ > 0;
    const AmclUpdateResult r = amcl_->update(os.odom, *scan_, force);
    if (r.status == AmclUpdateStatus::kUpdated) {
      ++counters_.amcl_updates;
      const Pose2D& e = amcl_->estimate().pose;
      loc_correction_xy_m_ = std::hypot(e.x_m - predicted.x_m, e.y_m - predicted.y_m);
      loc_correction_yaw_rad_ = angle_diff(e.yaw_rad, predicted.yaw_rad);
      if (force) {
        ++counters_.amcl_forced;
        --standstill_left_;
      }
    }
    if (r.status == AmclUpdateStatus::kUpdated ||
        r.status == AmclUpdateStatus::kSkippedSmallMotion) {
      loc_stamp_ns_ = now_ns_;
    }
  }
  pose_ = amcl_->pose_at(last_odom_);
  const LocalizationHealth h = amcl_->estimate().health;
  if (h != last_health_) {
    last_health_ = h;
    log(now_ns_, LogKind::kLocalization, health_code(h));
  }
}

// ---- costmap ----------------------------------------------------------------------------

void ControlLoop::stage_costmap(const rt::CycleInfo&) noexcept {
  if (!costmap_ || !have_odom_) return;
  const auto& s = base_->state();
  const double t_s = static_cast<double>(now_ns_) * kNsToS;
  maps::RobotAttitude att;
  att.pitch_rad = s.pitch_rad;
  att.roll_rad = s.roll_rad;
  if (have_scan_) {
    att.pose = amcl_->pose_at(odom_at(scan_->stamp_ns + o_.scan_time_offset_ns).odom);
    (void)costmap_->update(att, *scan_, t_s);
    // People moving on the scan, for the keep-clear path watch.
    if (local_) local_->observe_scan(*scan_, compose(att.pose, laser_in_base(o_.mounts)), t_s);
  } else {
    att.pose = pose_;
    (void)costmap_->update_without_scan(att, t_s);
  }
}

// ---- navigator --------------------------------------------------------------------------

void ControlLoop::collect_obstacles(PlanRequestMsg& msg) const noexcept {
  msg.obstacle_count = 0;
  if (!costmap_) return;
  const auto& g = costmap_->geometry();
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      if (!costmap_->obstacle_marked({x, y})) continue;
      if (msg.obstacle_count >= kMaxObstaclePoints) return;
      double wx = 0.0;
      double wy = 0.0;
      g.cell_to_world({x, y}, wx, wy);
      msg.obstacles[msg.obstacle_count++] = {wx, wy};
    }
  }
}

void ControlLoop::collect_movers(PlanRequestMsg& msg) const noexcept {
  msg.mover_count = 0;
  msg.robot_speed_mps = safety_out_.command.v_mps;
  if (!msg.request.reroute || !local_) return;
  const double now_s = static_cast<double>(now_ns_) * kNsToS;
  for (const TrackedObstacle& m : local_->movers()) {
    if (msg.mover_count >= kMaxRequestMovers) break;
    // Moved on from the scan it was last seen on to now (a few tens of milliseconds).
    const double dt_s = std::clamp(now_s - m.last_seen_s, 0.0, 0.5);
    msg.movers[msg.mover_count++] = {
        {m.position.x_m + m.velocity.x_m * dt_s, m.position.y_m + m.velocity.y_m * dt_s},
        m.velocity,
        m.radius_m};
  }
}

void ControlLoop::stage_navigator(const rt::CycleInfo&) noexcept {
  // Commands from the control socket (a few per cycle at most).
  for (int k = 0; k < 4; ++k) {
    service::ControlCommand cmd;
    if (!ch_.commands.try_pop(cmd)) break;
    ++counters_.commands;
    const auto res = service::apply_command(cmd, *navigator_, o_.default_goal, now_ns_, operator_);
    operator_.last_command_id = cmd.id;
    operator_.last_result = res;
    log(now_ns_, LogKind::kCommand, static_cast<double>(cmd.kind), static_cast<double>(res),
        cmd.id);
  }
  if (o_.mode == Mode::kMapping) return;

  navigator::NavigatorInput in;
  in.now_ns = now_ns_;
  const AmclEstimate& est = amcl_->estimate();
  in.localization.pose = pose_;
  in.localization.var_x_m2 = est.covariance(0, 0);
  in.localization.var_y_m2 = est.covariance(1, 1);
  in.localization.var_yaw_rad2 = est.covariance(2, 2);
  in.localization.health =
      est.health == LocalizationHealth::kLost || est.health == LocalizationHealth::kUninitialized
          ? navigator::LocalizationHealth::kLost
          : navigator::LocalizationHealth::kOk;
  in.localization.stamp_ns = loc_stamp_ns_;
  in.localization.correction_xy_m = loc_correction_xy_m_;
  in.localization.correction_yaw_rad = loc_correction_yaw_rad_;
  in.local = local_report_;
  navigator::PlanResult result;
  if (ch_.plan_results.try_pop(result)) {
    ++counters_.plan_results;
    in.has_plan_result = true;
    in.plan_result = result;
  }
  in.safety_stopped = safety_out_.state != safety::SafetyState::kRunning;
  const navigator::MissionState before = navigator_->state();
  nav_out_ = navigator_->step(in);
  if (navigator_->state() == navigator::MissionState::kReplanning &&
      before != navigator::MissionState::kReplanning) {
    standstill_left_ = std::max(standstill_left_, o_.standstill_updates);
  }
  // Localization lost, and found again: the laser marks inserted meanwhile sit where the wrong
  // pose put them (phantom obstacles around the robot); forget them, the next scans re-mark.
  if ((navigator_->state() == navigator::MissionState::kRecovering) !=
      (before == navigator::MissionState::kRecovering)) {
    costmap_->clear_obstacles();
  }
  if (nav_out_.has_plan_request) {
    PlanRequestMsg& msg = *request_msg_;
    msg.request = nav_out_.plan_request;
    if (msg.request.use_local_obstacles) {
      collect_obstacles(msg);
    } else {
      msg.obstacle_count = 0;
    }
    collect_movers(msg);
    ++counters_.plan_requests;
    log(now_ns_, LogKind::kPlanRequest, msg.request.id, msg.request.use_local_obstacles ? 1 : 0,
        msg.obstacle_count);
    const bool improve = msg.request.improve;
    if (!ch_.plan_requests.try_push(msg)) {
      // The navigator re-sends an unanswered request after plan_result_timeout_s.
      ++counters_.plan_requests_dropped;
      log(now_ns_, LogKind::kQueueFull, 1);
    } else if (!improve) {
      // A path the robot waits for: an improvement under way yields to it.
      ch_.plan_preempt.store(true, std::memory_order_release);
    }
  }
}

// ---- band -------------------------------------------------------------------------------

void ControlLoop::follow(std::uint32_t path_id, const navigator::Goal& goal, double dt_s) noexcept {
  if (local_path_id_ != path_id) {
    (void)ch_.path.fetch();
    const PathMsg& p = ch_.path.read_buffer();
    if (p.path_id == path_id) {
      (void)local_->set_plan(std::span<const Point2D>(p.points.data(), p.count), goal.pose.yaw_rad,
                             pose_, *clearance_);
      local_path_id_ = path_id;
      ++counters_.paths_set;
    }
  }
  const VelocityCommand current{safety_out_.command.v_mps, safety_out_.command.w_radps};
  if (local_path_id_ != path_id) {
    // The path has not arrived yet: slow down and wait for it.
    requested_ = {};
    local_report_ = {navigator::LocalStatus::kFollowing, path_id};
    return;
  }
  const LocalPlannerOutput lp =
      local_->step(pose_, current, *clearance_, base_->state().pitch_rad, dt_s);
  requested_ = {lp.cmd.linear_mps, lp.cmd.angular_radps};
  local_status_ = lp.status;
  local_clearance_m_ = lp.clearance_m;
  local_report_ = {local_status(lp.status), local_path_id_};
}

void ControlLoop::stage_band(const rt::CycleInfo& c) noexcept {
  const double dt_s = static_cast<double>(c.period_ns) * kNsToS;
  emergency_brake_ = false;  // set by the keep-clear filter below
  keep_state_ = KeepClearState::kClear;
  keep_mover_id_ = 0;
  keep_path_mover_id_ = 0;
  if (o_.mode == Mode::kMapping) {
    if (ch_.joystick.fetch()) joystick_ = ch_.joystick.read_buffer();
    // A stick that stopped talking means stop (as a wireless joystick's dead-man switch).
    if (joystick_.seq == 0 || now_ns_ - joystick_.stamp_ns > 300'000'000) {
      requested_ = {};
      ++counters_.joystick_stale_cycles;
    } else {
      requested_ = {joystick_.v_mps, joystick_.w_radps};
    }
    return;
  }
  switch (nav_out_.command) {
    case navigator::LocalCommand::kFollow:
      follow(nav_out_.path_id, nav_out_.goal, dt_s);
      break;
    case navigator::LocalCommand::kRotate:
      local_->reset_keep_clear();  // lost or localizing: the gap is not to be trusted
      if (local_path_id_ != 0) {
        local_->clear();
        local_path_id_ = 0;
      }
      requested_ = {0.0, nav_out_.rotate_yaw_rate_radps};
      local_report_ = {navigator::LocalStatus::kRotating, 0};
      break;
    case navigator::LocalCommand::kStop:
      if (local_path_id_ != 0) {
        local_->clear();
        local_path_id_ = 0;
      }
      requested_ = {};
      local_report_ = {navigator::LocalStatus::kIdle, 0};
      break;
  }
  // Moving obstacles: yield to (or back away from) a person closing in, also while stopped
  // for a replan, as long as a mission is under way.
  const auto st = navigator_->state();
  if (nav_out_.command != navigator::LocalCommand::kRotate &&
      (st == navigator::MissionState::kFollowing || st == navigator::MissionState::kReplanning ||
       st == navigator::MissionState::kPlanning)) {
    const VelocityCommand current{safety_out_.command.v_mps, safety_out_.command.w_radps};
    const KeepClearOutput k =
        local_->keep_clear(static_cast<double>(now_ns_) * kNsToS, pose_,
                           {requested_.v_mps, requested_.w_radps}, current, *clearance_, dt_s);
    requested_ = {k.cmd.linear_mps, k.cmd.angular_radps};
    emergency_brake_ = k.emergency_brake;
    keep_state_ = k.state;
    keep_mover_id_ = k.mover_id;
    keep_path_mover_id_ = k.path_mover_id;
    // The navigator may look for a way round the person (next cycle).
    local_report_.mover_id = k.mover_id != 0 ? k.mover_id : k.path_mover_id;
  }
}

// ---- safety -----------------------------------------------------------------------------

void ControlLoop::stage_safety(const rt::CycleInfo&) noexcept {
  const auto& s = base_->state();
  if (shutdown_requested_.load(std::memory_order_acquire) && !shutdown_.requested()) {
    shutdown_.request(now_ns_);
    navigator_->cancel(now_ns_);
  }
  safety::SafetyInput in;
  in.now_ns = now_ns_;
  in.requested = requested_;
  in.odometry_stamp_ns = s.odom_valid ? s.odom_stamp_ns : 0;
  in.laser_stamp_ns = last_scan_ns_;
  in.localization_stamp_ns = loc_stamp_ns_;
  in.localization_required = o_.mode == Mode::kNavigate;
  in.deadline_missed = deadline_missed_;
  std::uint32_t flags = 0;
  if (s.fault != drivers::segway::SegwayFault::kNone) flags |= kFaultSegway;
  const auto ls = laser_->state();
  if (ls == drivers::hokuyo::HokuyoState::kSensorError ||
      ls == drivers::hokuyo::HokuyoState::kDisconnected) {
    flags |= kFaultLaser;
  }
  in.driver_fault_flags = flags;
  in.driver_fault_since_ns = (flags & kFaultSegway) != 0 ? s.fault_since_ns : 0;
  // Until the base is first ready, its start-up states (no status yet, the driver's hold on the
  // first status run, no CU status yet) are the base coming up, not a fault recovered from.
  using drivers::segway::SegwayFault;
  const bool base_coming_up = s.fault == SegwayFault::kNoStatusYet ||
                              s.fault == SegwayFault::kRecovering ||
                              (s.fault == SegwayFault::kMotorsDisabled && !s.cu_status_seen);
  base_starting_ = base_starting_ && base_coming_up;
  in.drivers_starting = base_starting_ && (flags & ~kFaultSegway) == 0;
  in.operator_stop = operator_.stop_latched || shutdown_.requested();
  in.emergency_brake = emergency_brake_;
  safety_out_ = safety_->step(in);
  if (shutdown_.requested() && !shutdown_.done()) {
    if (shutdown_.step(now_ns_, s.v_mps, s.w_radps)) {
      shutdown_done_.store(true, std::memory_order_release);
    }
  }
}

// ---- CAN out ----------------------------------------------------------------------------

void ControlLoop::stage_can_out(const rt::CycleInfo&) noexcept {
  base_->send_command(now_ns_, safety_out_.command.v_mps, safety_out_.command.w_radps);
  const auto& s = base_->state();

  Telemetry t;
  t.cycle = cycle_;
  t.t_ns = now_ns_;
  t.odom = last_odom_;
  t.estimate = pose_;
  t.pitch_rad = s.pitch_rad;
  t.requested = requested_;
  t.command = safety_out_.command;
  t.safety_state = safety_out_.state;
  t.safety_causes = safety_out_.causes;
  t.segway_fault = static_cast<std::uint8_t>(s.fault);
  t.laser_state = static_cast<std::uint8_t>(laser_->state());
  t.scan = have_scan_;
  t.local_status = static_cast<std::uint8_t>(local_status_);
  t.clearance_m = static_cast<float>(local_clearance_m_);
  t.keep_clear_state = static_cast<std::uint8_t>(keep_state_);
  t.movers =
      local_ ? static_cast<std::uint8_t>(std::min<std::size_t>(255, local_->mover_count())) : 0;
  t.mover_id = keep_mover_id_;
  t.path_mover_id = keep_path_mover_id_;
  if (amcl_) {
    const AmclEstimate& est = amcl_->estimate();
    t.amcl_health = health_code(est.health);
    t.localized = est.health == LocalizationHealth::kLocalized;
    t.std_xy_m = std::sqrt(std::max(est.covariance(0, 0), est.covariance(1, 1)));
    t.std_yaw_rad = std::sqrt(std::max(0.0, est.covariance(2, 2)));
  }
  const auto& ns = navigator_->status();
  t.nav_state = ns.state;
  t.nav_reason = ns.reason;
  t.path_id = ns.path_id;
  t.replans = ns.replans;
  t.goal_finished = nav_out_.goal_finished;
  t.goal_reached = nav_out_.goal_reached;
  t.goal_index = nav_out_.goal_finished ? nav_out_.finished_goal_index : ns.goal_index;
  if (!ch_.telemetry.try_push(t)) ++counters_.telemetry_dropped;

  // Log what changed.
  if (ns.state != last_state_ || ns.reason != last_reason_) {
    last_state_ = ns.state;
    last_reason_ = ns.reason;
    log(now_ns_, LogKind::kNavState, static_cast<double>(ns.state), static_cast<double>(ns.reason));
  }
  if (nav_out_.goal_finished) {
    log(now_ns_, LogKind::kGoalFinished, nav_out_.finished_goal_index,
        nav_out_.goal_reached ? 1 : 0);
  }
  if (safety_out_.state != last_safety_ || safety_out_.causes != last_causes_) {
    if (safety_out_.causes != 0 && safety_out_.causes != last_causes_) {
      log(now_ns_, LogKind::kSafetyStop, safety_out_.causes);
    } else if (safety_out_.state == safety::SafetyState::kRunning &&
               last_safety_ != safety::SafetyState::kRunning) {
      log(now_ns_, LogKind::kSafetyRelease, last_causes_);
    }
    last_safety_ = safety_out_.state;
    last_causes_ = safety_out_.causes;
  }
  if (s.fault != last_segway_) {
    last_segway_ = s.fault;
    log(now_ns_, LogKind::kSegwayFault, static_cast<double>(s.fault));
  }
  if (laser_->state() != last_laser_) {
    last_laser_ = laser_->state();
    log(now_ns_, LogKind::kLaserState, static_cast<double>(last_laser_));
  }
  // The status snapshot, every status period.
  const auto every = static_cast<std::uint64_t>(
      std::max<double>(1.0, std::round(o_.service.status_period_ms * 1000.0 /
                                       static_cast<double>(o_.executive.period_us))));
  if (cycle_ % every == 1 || every == 1) publish_status(now_ns_);
}

void ControlLoop::publish_status(std::int64_t now_ns) noexcept {
  service::ServiceStatus& st = ch_.status.write_buffer();
  st.seq = ++status_seq_;
  st.stamp_ns = now_ns;
  st.mode = o_.run_mode;
  st.navigator = navigator_->status();
  st.pose = pose_;
  if (amcl_) {
    const auto& cov = amcl_->estimate().covariance;
    st.pose_std_xy_m = std::sqrt(std::max(cov(0, 0), cov(1, 1)));
    st.pose_std_yaw_rad = std::sqrt(std::max(0.0, cov(2, 2)));
  }
  st.safety_state = safety_out_.state;
  st.safety_causes = safety_out_.causes;
  st.safety_stops = safety_->stats().stops;
  st.operator_stop = operator_.stop_latched;
  st.command = safety_out_.command;
  st.cycles = cycle_;
  st.deadline_misses = last_misses_;
  st.last_command_id = operator_.last_command_id;
  st.last_command_result = operator_.last_result;
  st.shutting_down = shutdown_.requested();
  ch_.status.publish();
}

}  // namespace incline::core::controller
