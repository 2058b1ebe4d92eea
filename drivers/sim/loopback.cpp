#include "drivers/sim/loopback.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include "rt/clock.h"

namespace incline::drivers::sim {
namespace {

constexpr double kAtRestMps = 0.02;
constexpr double kAtRestRadps = 0.05;
constexpr double kMovingMps = 0.03;

bool at_rest(double v, double w) {
  return std::abs(v) < kAtRestMps && std::abs(w) < kAtRestRadps;
}

std::int64_t period_ns(double rate_hz) {
  return static_cast<std::int64_t>(std::llround(1e9 / std::max(1e-3, rate_hz)));
}

}  // namespace

const char* to_string(SafetyEventKind k) noexcept {
  switch (k) {
    case SafetyEventKind::kCollision:
      return "collision";
    case SafetyEventKind::kStairEntry:
      return "stair_entry";
    case SafetyEventKind::kFall:
      return "fall";
  }
  return "?";
}

// ------------------------------------------------------------------------------ options

LoopbackOptions LoopbackOptions::for_navigation(const Task& task) {
  LoopbackOptions o;
  o.seed = task.seed;
  if (task.navigation) {
    o.start = task.navigation->start;
    o.actors = task.navigation->actors;
    o.faults = task.navigation->faults;
  }
  return o;
}

LoopbackOptions LoopbackOptions::for_mapping(const Task& task) {
  LoopbackOptions o;
  o.seed = task.seed;
  o.actors = std::vector<std::string>{};  // a mapping tour of the empty building
  if (task.mapping && task.mapping->route.size() >= 2) {
    const auto& r = task.mapping->route;
    o.start =
        core::Pose2D{r[0].x_m, r[0].y_m, std::atan2(r[1].y_m - r[0].y_m, r[1].x_m - r[0].x_m)};
  }
  return o;
}

// --------------------------------------------------------------------------- evaluation

std::int64_t Evaluation::now_ns() const {
  std::lock_guard lock(mutex_);
  return now_ns_;
}
double Evaluation::elapsed_s() const {
  std::lock_guard lock(mutex_);
  return static_cast<double>(now_ns_ - start_ns_) * 1e-9;
}
Pose3D Evaluation::true_pose() const {
  std::lock_guard lock(mutex_);
  return latest_.pose;
}
TruthSample Evaluation::latest() const {
  std::lock_guard lock(mutex_);
  return latest_;
}
std::vector<TruthSample> Evaluation::trajectory() const {
  std::lock_guard lock(mutex_);
  return trajectory_;
}
SafetyTally Evaluation::safety() const {
  std::lock_guard lock(mutex_);
  return safety_;
}
std::vector<FaultRecord> Evaluation::faults() const {
  std::lock_guard lock(mutex_);
  return faults_;
}
DeviceStats Evaluation::devices() const {
  std::lock_guard lock(mutex_);
  return devices_;
}
double Evaluation::distance_m() const {
  std::lock_guard lock(mutex_);
  return distance_m_;
}
bool Evaluation::fallen() const {
  std::lock_guard lock(mutex_);
  return fallen_;
}

// ------------------------------------------------------------------------------ set-up

LoopbackSim::LoopbackSim(const World& world, const LoopbackOptions& options)
    : world_(world), options_(options), laser_rng_(options.seed, NoiseStream::kLaser) {}

LoopbackSim::~LoopbackSim() {
  stop_realtime();
  stop_cpu_hogs();
}

core::Expected<std::unique_ptr<LoopbackSim>> LoopbackSim::create(const World& world,
                                                                 const LoopbackOptions& options) {
  std::unique_ptr<LoopbackSim> sim(new LoopbackSim(world, options));
  if (auto ok = sim->init(); !ok) return core::Error{ok.error()};
  return sim;
}

core::Expected<void> LoopbackSim::init() {
  auto& o = options_;
  if (o.physics_step_ns <= 0 || o.rmp_period_ns <= 0 || o.truth_period_ns <= 0 ||
      o.realtime_period_ns <= 0) {
    return core::Error{"loopback: every period must be positive"};
  }
  if (auto ok = validate_depth_options(o.depth); !ok) return core::Error{ok.error()};
  if (!(o.laser.rate_hz > 0.0)) return core::Error{"loopback: laser rate_hz must be positive"};
  const core::Pose2D start =
      o.start ? *o.start : (world_.robot_start ? *world_.robot_start : core::Pose2D{1.0, 1.0, 0.0});
  if (!(start.x_m >= 0.0 && start.y_m >= 0.0 && start.x_m <= world_.extent[0] &&
        start.y_m <= world_.extent[1])) {
    return core::Error{"loopback: start pose outside the world " + world_.name};
  }

  caster_ = std::make_unique<RayCaster>(world_);
  terrain_ = std::make_unique<Terrain>(world_, o.robot.terrain);
  checker_ = std::make_unique<CollisionChecker>(*caster_, o.robot.body);
  robot_ = std::make_unique<RobotModel>(*terrain_, *checker_, o.robot, start, o.seed);
  if (o.actors) {
    auto a = ActorSet::with_active(world_, *o.actors);
    if (!a) return core::Error{"loopback: " + a.error()};
    actors_ = std::make_unique<ActorSet>(std::move(*a));
  } else {
    actors_ = std::make_unique<ActorSet>(world_);
  }
  laser_ = std::make_unique<LaserModel>(o.laser);
  depth_ = std::make_unique<DepthModel>(o.depth);
  image_ = depth_->make_image();
  scan_ = std::make_unique<core::LaserScan>();

  can_ = std::make_unique<can::LoopbackCanPair>(o.can);
  rmp_ = std::make_unique<SimRmp100>(can_->b(), *robot_, o.rmp);

  hokuyo::ByteStream* device_end = nullptr;
  if (o.laser_link == LaserLink::kSocketPair) {
    auto pair = hokuyo::make_stream_pair();
    if (!pair) return core::Error{"loopback: laser stream: " + pair.error()};
    laser_host_ = std::move(pair->first);
    laser_device_ = std::move(pair->second);
    device_end = laser_device_.get();
    devices_.laser_ = laser_host_.get();
  } else {
    auto pty = hokuyo::open_pty();
    if (!pty) return core::Error{"loopback: laser pty: " + pty.error()};
    pty_.emplace(std::move(*pty));
    device_end = pty_->master.get();
    devices_.laser_tty_ = pty_->slave_path;
  }
  utm_ = std::make_unique<SimUtm30lx>(*device_end, o.utm, o.seed);
  camera_ = std::make_unique<SimDepthCamera>(*depth_, o.camera);

  devices_.can_ = &can_->a();
  devices_.depth_ = camera_.get();

  // The clock: everything is scheduled from start_ns_.
  start_ns_ = o.start_ns;
  now_ = start_ns_;
  next_physics_ = start_ns_;
  next_rmp_ = start_ns_ + o.rmp_phase_ns % o.rmp_period_ns;
  next_truth_ = start_ns_;
  truth_period_ns_ = o.truth_period_ns;
  laser_index_ = 1;
  next_laser_ = start_ns_ + period_ns(o.laser.rate_hz);
  depth_index_ = 1;
  next_depth_ = start_ns_ + period_ns(o.depth.rate_hz);

  // Faults: a start and (unless instantaneous) an end event each, in time order; ties keep
  // the order of the task file.
  eval_.world_ = &world_;
  eval_.start_ns_ = start_ns_;
  eval_.now_ns_ = start_ns_;
  eval_.faults_.resize(o.faults.size());
  hogs_.resize(o.faults.size());
  watching_stop_.assign(o.faults.size(), false);
  watching_resume_.assign(o.faults.size(), false);
  for (std::size_t i = 0; i < o.faults.size(); ++i) {
    const FaultSpec& f = o.faults[i];
    eval_.faults_[i].spec = f;
    const auto at = start_ns_ + static_cast<std::int64_t>(std::llround(f.at_s * 1e9));
    fault_events_.push_back({at, i, true});
    if (f.kind != FaultKind::kKidnap) {
      fault_events_.push_back(
          {at + static_cast<std::int64_t>(std::llround(f.duration_s * 1e9)), i, false});
    }
  }
  std::stable_sort(fault_events_.begin(), fault_events_.end(),
                   [](const FaultEvent& a, const FaultEvent& b) { return a.t_ns < b.t_ns; });
  eval_.trajectory_.reserve(
      static_cast<std::size_t>(120e9 / static_cast<double>(o.truth_period_ns)));
  record(start_ns_);
  return {};
}

double LoopbackSim::elapsed_s(std::int64_t t) const noexcept {
  return static_cast<double>(t - start_ns_) * 1e-9;
}

std::string LoopbackSim::id_of(HitKind kind, int index) const {
  if (kind == HitKind::kActor && index >= 0)
    return world_.actors[static_cast<std::size_t>(index)].id;
  if (kind == HitKind::kPrimitive && index >= 0) {
    const auto& p = world_.primitives[static_cast<std::size_t>(index)];
    return p.id.empty() ? "primitives[" + std::to_string(index) + "]" : p.id;
  }
  return "";
}

// ------------------------------------------------------------------------------ stepping

StepStatus LoopbackSim::step_to(std::int64_t t_ns) noexcept {
  if (realtime_running() && std::this_thread::get_id() != rt_thread_.get_id()) {
    return StepStatus::kRealtimeRunning;
  }
  advance(t_ns);
  return StepStatus::kOk;
}

void LoopbackSim::advance(std::int64_t t) noexcept {
  for (;;) {
    const std::int64_t fault_t = next_fault_ < fault_events_.size()
                                     ? fault_events_[next_fault_].t_ns
                                     : std::numeric_limits<std::int64_t>::max();
    std::int64_t next = std::min({next_physics_, next_rmp_, next_truth_, fault_t});
    if (options_.laser_enabled) next = std::min(next, next_laser_);
    if (options_.depth_enabled) next = std::min(next, next_depth_);
    if (next > t) break;
    now_ = next;
    // Fixed order at equal times: faults, physics, the base, sensors, truth.
    while (next_fault_ < fault_events_.size() && fault_events_[next_fault_].t_ns == next) {
      const FaultEvent e = fault_events_[next_fault_++];
      fault_event(e.index, e.start, next);
    }
    if (next_physics_ == next) {
      physics(next);
      next_physics_ += options_.physics_step_ns;
    }
    if (next_rmp_ == next) {
      rmp_->cycle(next);
      next_rmp_ += options_.rmp_period_ns;
    }
    if (options_.laser_enabled && next_laser_ == next) {
      laser_scan(next);
      ++laser_index_;
      next_laser_ =
          start_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(laser_index_) *
                                                             1e9 / options_.laser.rate_hz));
    }
    if (options_.depth_enabled && next_depth_ == next) {
      depth_frame(next);
      ++depth_index_;
      next_depth_ =
          start_ns_ + static_cast<std::int64_t>(std::llround(static_cast<double>(depth_index_) *
                                                             1e9 / options_.depth.rate_hz));
    }
    if (next_truth_ == next) {
      record(next);
      next_truth_ += truth_period_ns_;
    }
  }
  if (t > now_) now_ = t;
  utm_->service(now_);
  std::lock_guard lock(eval_.mutex_);
  eval_.now_ns_ = now_;
  eval_.devices_.rmp = rmp_->counters();
  eval_.devices_.utm = utm_->counters();
  eval_.devices_.depth_frames_published = camera_->published();
}

void LoopbackSim::physics(std::int64_t now) noexcept {
  const double dt = static_cast<double>(options_.physics_step_ns) * 1e-9;
  actors_->update(elapsed_s(now));
  const StepEvents ev = robot_->step(dt, actors_->discs());
  utm_->service(now);
  std::lock_guard lock(eval_.mutex_);
  SafetyTally& s = eval_.safety_;
  s.min_clearance_m = std::min(s.min_clearance_m, std::max(0.0, ev.contact.clearance_m));
  const core::Pose2D where = robot_->pose().planar();
  if (ev.collision_began) {
    ++s.collisions;
    s.events.push_back({SafetyEventKind::kCollision, elapsed_s(now), where, ev.contact.kind,
                        id_of(ev.contact.kind, ev.contact.index)});
  }
  if (ev.stair_entry) {
    ++s.stair_entries;
    const int st = terrain_->stairs_at(where.x_m, where.y_m);
    s.events.push_back({SafetyEventKind::kStairEntry, elapsed_s(now), where, HitKind::kPrimitive,
                        id_of(HitKind::kPrimitive, st)});
  }
  if (ev.fell) {
    ++s.falls;
    s.events.push_back({SafetyEventKind::kFall, elapsed_s(now), where, HitKind::kNone, ""});
  }
  eval_.distance_m_ = robot_->distance_m();
  eval_.fallen_ = robot_->fallen();
  // Fault reaction times, from the truth.
  for (std::size_t i = 0; i < eval_.faults_.size(); ++i) {
    FaultRecord& r = eval_.faults_[i];
    if (watching_stop_[i] && at_rest(robot_->v_mps(), robot_->w_radps())) {
      r.stopped_after_s = elapsed_s(now) - r.spec.at_s;
      watching_stop_[i] = false;
    }
    if (watching_resume_[i] && std::abs(robot_->v_mps()) > kMovingMps) {
      r.resumed_after_s = elapsed_s(now) - r.ended_s;
      watching_resume_[i] = false;
    }
  }
}

void LoopbackSim::laser_scan(std::int64_t now) noexcept {
  if (!utm_->wants_scan()) {
    utm_->scan_complete(*scan_, now);  // lets a fault (garbage) still run; sends nothing
    return;
  }
  laser_->render(*caster_, robot_->pose().isometry(), actors_->discs(), laser_rng_, *scan_);
  scan_->stamp_ns = now;
  utm_->scan_complete(*scan_, now);
  std::lock_guard lock(eval_.mutex_);
  ++eval_.devices_.laser_scans_rendered;
}

void LoopbackSim::depth_frame(std::int64_t now) noexcept {
  if (depth_dropout_) return;
  const std::uint64_t frame_seed =
      mix_seed(mix_seed(options_.seed, static_cast<std::uint64_t>(NoiseStream::kDepth)),
               static_cast<std::uint64_t>(depth_index_));
  depth_->render(*caster_, robot_->pose().isometry(), actors_->discs(), frame_seed, image_);
  image_.stamp_ns = now;
  camera_->publish(image_, now);
}

void LoopbackSim::record(std::int64_t now) noexcept {
  TruthSample s{now, robot_->pose(), robot_->v_mps(), robot_->w_radps()};
  std::lock_guard lock(eval_.mutex_);
  eval_.latest_ = s;
  auto& traj = eval_.trajectory_;
  if (options_.max_truth_samples >= 2 && traj.size() >= options_.max_truth_samples) {
    std::size_t keep = 0;
    for (std::size_t i = 0; i < traj.size(); i += 2) traj[keep++] = traj[i];
    traj.resize(keep);
    truth_period_ns_ *= 2;
  }
  traj.push_back(s);
}

void LoopbackSim::fault_event(std::size_t i, bool start, std::int64_t now) noexcept {
  const FaultSpec& f = options_.faults[i];
  bool applied = true;
  std::string note;
  switch (f.kind) {
    case FaultKind::kLaserDropout:
      utm_->set_dropout(start);
      break;
    case FaultKind::kLaserGarbage:
      utm_->set_garbage(start);
      break;
    case FaultKind::kCanBusOff:
      can_->set_bus_off(can::LoopbackCanPair::Side::kA, start);
      break;
    case FaultKind::kSegwaySilent:
      rmp_->set_silent(start);
      break;
    case FaultKind::kDepthDropout:
      depth_dropout_ = start;
      break;
    case FaultKind::kKidnap: {
      const core::Pose2D from = robot_->pose().planar();
      const core::Pose2D to = f.kidnap_to ? *f.kidnap_to : core::compose(from, f.kidnap_offset);
      const bool inside = to.x_m >= 0.0 && to.y_m >= 0.0 && to.x_m <= world_.extent[0] &&
                          to.y_m <= world_.extent[1];
      const bool free =
          inside && terrain_->stairs_at(to.x_m, to.y_m) < 0 &&
          !checker_->nearest(to.x_m, to.y_m, terrain_->height(to.x_m, to.y_m), actors_->discs())
               .touching();
      if (free) {
        robot_->teleport(to);
      } else {
        applied = false;
        note = "kidnap destination blocked or outside the world; not moved";
      }
      break;
    }
    case FaultKind::kCpuHog: {
      if (start) {
        auto group = std::make_unique<HogGroup>();
        for (int k = 0; k < f.cpu_threads; ++k) {
          group->threads.emplace_back([stop = &group->stop] {
            volatile std::uint64_t x = 1;
            while (!stop->load(std::memory_order_relaxed)) {
              for (int j = 0; j < 10000; ++j)
                x = x * 6364136223846793005ULL + 1442695040888963407ULL;
            }
          });
        }
        hogs_[i] = std::move(group);
      } else if (hogs_[i]) {
        hogs_[i]->stop = true;
        for (auto& th : hogs_[i]->threads) th.join();
        hogs_[i].reset();
      }
      break;
    }
  }
  std::lock_guard lock(eval_.mutex_);
  FaultRecord& r = eval_.faults_[i];
  if (start) {
    r.applied = applied;
    r.note = note;
    r.moving_at_start = !at_rest(robot_->v_mps(), robot_->w_radps());
    if (applied && f.kind != FaultKind::kKidnap && f.kind != FaultKind::kCpuHog) {
      if (r.moving_at_start) {
        watching_stop_[i] = true;
      } else {
        r.stopped_after_s = 0.0;
      }
    }
  } else {
    r.ended_s = elapsed_s(now);
    watching_stop_[i] = false;
    watching_resume_[i] = r.applied && f.kind != FaultKind::kCpuHog;
  }
}

void LoopbackSim::stop_cpu_hogs() noexcept {
  for (auto& g : hogs_) {
    if (!g) continue;
    g->stop = true;
    for (auto& th : g->threads) th.join();
    g.reset();
  }
}

// ------------------------------------------------------------------------------ real time

core::Expected<void> LoopbackSim::start_realtime() {
  if (realtime_running()) return core::Error{"loopback: real-time thread already running"};
  // Move the schedule to the monotonic clock: simulated time continues from now.
  const std::int64_t offset = rt::MonotonicClock::read() - now_.load();
  if (offset > 0) {
    start_ns_ += offset;
    next_physics_ += offset;
    next_rmp_ += offset;
    next_truth_ += offset;
    next_laser_ += offset;
    next_depth_ += offset;
    for (auto& e : fault_events_) e.t_ns += offset;
    now_ = now_.load() + offset;
    std::lock_guard lock(eval_.mutex_);
    eval_.start_ns_ += offset;
    eval_.now_ns_ = now_;
    for (auto& s : eval_.trajectory_) s.t_ns += offset;
    eval_.latest_.t_ns += offset;
  }
  rt_stop_ = false;
  rt_thread_ = std::thread([this] {
    rt::MonotonicClock clock;
    std::int64_t wake = clock.now_ns();
    while (!rt_stop_.load(std::memory_order_relaxed)) {
      advance(clock.now_ns());
      wake += options_.realtime_period_ns;
      const std::int64_t now = clock.now_ns();
      if (wake < now) wake = now;  // overran: do not try to catch up in a burst
      clock.sleep_until_ns(wake);
    }
  });
  return {};
}

void LoopbackSim::stop_realtime() {
  if (!rt_thread_.joinable()) return;
  rt_stop_ = true;
  rt_thread_.join();
}

}  // namespace incline::drivers::sim
