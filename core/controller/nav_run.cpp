#include "core/controller/nav_run.h"

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <thread>

#include "core/controller/control_loop.h"
#include "core/controller/log_format.h"
#include "rt/clock.h"
#include "rt/executive.h"
#include "rt/thread.h"

namespace incline::core::controller {
namespace {

using drivers::sim::Pose3D;
using drivers::sim::TruthSample;
using json = nlohmann::ordered_json;

constexpr double kNsToS = 1e-9;

bool tracking_state(navigator::MissionState s) noexcept {
  return s == navigator::MissionState::kPlanning || s == navigator::MissionState::kFollowing ||
         s == navigator::MissionState::kReplanning;
}

bool finished_state(navigator::MissionState s) noexcept {
  return s == navigator::MissionState::kReached || s == navigator::MissionState::kFailed;
}

double percentile(std::vector<double> v, double q) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const auto k = static_cast<std::size_t>(std::clamp(
      std::ceil(q * static_cast<double>(v.size())) - 1.0, 0.0, static_cast<double>(v.size() - 1)));
  return v[k];
}

double median(std::vector<double> v) {
  if (v.empty()) return 0.0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 == 1 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// The truth trajectory with its cumulative planar distance, interpolated by time.
class Truth {
 public:
  explicit Truth(std::vector<TruthSample> samples) : s_(std::move(samples)) {
    cum_.resize(s_.size(), 0.0);
    for (std::size_t i = 1; i < s_.size(); ++i) {
      cum_[i] = cum_[i - 1] + std::hypot(s_[i].pose.x_m - s_[i - 1].pose.x_m,
                                         s_[i].pose.y_m - s_[i - 1].pose.y_m);
    }
  }
  [[nodiscard]] bool empty() const noexcept { return s_.empty(); }
  [[nodiscard]] Pose3D pose_at(std::int64_t t) const noexcept {
    const std::size_t i = index(t);
    if (i == 0 || i >= s_.size())
      return s_.empty() ? Pose3D{} : s_[std::min(i, s_.size() - 1)].pose;
    const auto& a = s_[i - 1];
    const auto& b = s_[i];
    const double f = b.t_ns > a.t_ns
                         ? static_cast<double>(t - a.t_ns) / static_cast<double>(b.t_ns - a.t_ns)
                         : 1.0;
    Pose3D p = a.pose;
    p.x_m += f * (b.pose.x_m - a.pose.x_m);
    p.y_m += f * (b.pose.y_m - a.pose.y_m);
    p.z_m += f * (b.pose.z_m - a.pose.z_m);
    p.pitch_rad += f * (b.pose.pitch_rad - a.pose.pitch_rad);
    p.roll_rad += f * (b.pose.roll_rad - a.pose.roll_rad);
    p.yaw_rad = normalize_angle(a.pose.yaw_rad + f * angle_diff(b.pose.yaw_rad, a.pose.yaw_rad));
    return p;
  }
  [[nodiscard]] double distance_at(std::int64_t t) const noexcept {
    const std::size_t i = index(t);
    if (s_.empty()) return 0.0;
    if (i == 0) return 0.0;
    if (i >= s_.size()) return cum_.back();
    return cum_[i - 1];
  }
  [[nodiscard]] const std::vector<TruthSample>& samples() const noexcept { return s_; }

 private:
  // First sample with t_ns > t.
  [[nodiscard]] std::size_t index(std::int64_t t) const noexcept {
    const auto it = std::upper_bound(
        s_.begin(), s_.end(), t, [](std::int64_t v, const TruthSample& x) { return v < x.t_ns; });
    return static_cast<std::size_t>(it - s_.begin());
  }
  std::vector<TruthSample> s_;
  std::vector<double> cum_;
};

struct GoalEvent {
  std::uint32_t index = 0;
  bool reached = false;
  std::int64_t t_ns = 0;
};

/// What the monitor collects from the channels while the loop runs.
struct Recorder {
  std::vector<Telemetry> telemetry;
  std::vector<GoalEvent> goals;
  std::int64_t first_ns = -1;
  navigator::MissionState state = navigator::MissionState::kIdle;
  bool seen_active = false;

  void drain(Channels& ch, std::int64_t t0_ns, const std::function<void(const std::string&)>& log) {
    Telemetry t;
    while (ch.telemetry.try_pop(t)) {
      if (first_ns < 0) first_ns = t.t_ns;
      if (t.goal_finished) goals.push_back({t.goal_index, t.goal_reached, t.t_ns});
      state = t.nav_state;
      if (state != navigator::MissionState::kIdle) seen_active = true;
      telemetry.push_back(t);
    }
    LogEvent e;
    while (ch.log.try_pop(e)) {
      if (log) log(format_log(e, t0_ns));
    }
  }
  [[nodiscard]] bool finished() const noexcept { return seen_active && finished_state(state); }
};

service::RtReport rt_report(const rt::Executive& exec) {
  service::RtReport r;
  r.period_us = exec.period_ns() / 1000;
  r.cycles = exec.cycles();
  r.deadline_misses = exec.deadline_misses();
  r.heap_allocs_after_init = exec.heap_allocs_after_init();
  const auto w = exec.wake_latency().summary();
  r.wake_latency_us = {static_cast<double>(w.p50_ns) / 1e3, static_cast<double>(w.p99_ns) / 1e3,
                       static_cast<double>(w.p999_ns) / 1e3, static_cast<double>(w.max_ns) / 1e3};
  for (std::size_t i = 0; i < exec.stage_count(); ++i) {
    const auto& st = exec.stage(i);
    const auto s = st.duration.summary();
    r.stages.push_back({st.name, static_cast<double>(s.p50_ns) / 1e3,
                        static_cast<double>(s.p99_ns) / 1e3, static_cast<double>(s.max_ns) / 1e3});
  }
  return r;
}

}  // namespace

Expected<NavRunResult> run_navigation(const drivers::sim::Task& task, const MapBundle& maps,
                                      const NavRunOptions& opt) {
  if (!task.navigation) return Error{task.source + ": the task has no navigation section"};
  const auto& nav = *task.navigation;
  if (nav.goals.empty()) return Error{task.source + ": navigation.goals is empty"};

  ControllerOptions o = controller_options(opt.config, Mode::kNavigate);
  o.seed = task.seed;
  o.amcl.seed = task.seed;
  o.navigator.default_goal_time_limit_s = nav.time_limit_s;
  const std::int64_t period_ns = o.executive.period_us * 1000;

  auto lo = drivers::sim::LoopbackOptions::for_navigation(task);
  lo.depth_enabled = opt.depth_camera;
  auto sim_or = drivers::sim::LoopbackSim::create(task.world, lo);
  if (!sim_or) return Error{sim_or.error()};
  auto& sim = **sim_or;

  Channels ch(o.channels);
  const maps::GroundSurface ground = maps.ground.view();
  NavigationMaps nm{&maps.traversable, &maps.laser, maps.ground.empty() ? nullptr : &ground};
  ControlDevices dev{&sim.robot().can(), sim.robot().laser_stream(),
                     opt.depth_camera ? &sim.robot().depth() : nullptr};
  auto loop_or = ControlLoop::create(o, dev, &nm, ch);
  if (!loop_or) return Error{loop_or.error()};
  auto& loop = **loop_or;
  auto worker_or = PlanWorker::create(o, maps.traversable, ch, plan_worker_options(opt.config));
  if (!worker_or) return Error{worker_or.error()};
  auto& worker = **worker_or;

  InitialPose ip;
  ip.global = nav.global_localization;
  ip.guess = {nav.start.x_m + nav.initial_pose_error[0], nav.start.y_m + nav.initial_pose_error[1],
              normalize_angle(nav.start.yaw_rad + nav.initial_pose_error[2])};
  ip.std_xy_m = o.initial_std_xy_m;
  ip.std_yaw_rad = o.initial_std_yaw_rad;
  loop.set_initial_pose(ip);

  // The goals go in through the same queue as the control socket's.
  std::size_t goals_sent = 0;
  auto send_goals = [&] {
    while (goals_sent < nav.goals.size()) {
      const auto& g = nav.goals[goals_sent];
      service::ControlCommand c;
      c.kind = service::CommandKind::kGoal;
      c.id = static_cast<std::uint32_t>(goals_sent + 1);
      c.x_m = g.pose.x_m;
      c.y_m = g.pose.y_m;
      c.yaw_rad = g.pose.yaw_rad;
      c.tolerance_xy_m = g.tolerance_xy_m;
      c.tolerance_yaw_rad = g.tolerance_yaw_rad;
      if (!ch.commands.try_push(c)) break;
      ++goals_sent;
    }
  };
  send_goals();

  Recorder rec;
  const auto wall0 = std::chrono::steady_clock::now();
  const double limit_s = nav.time_limit_s + opt.grace_s;
  std::int64_t sim_start_ns = lo.start_ns;

  std::unique_ptr<rt::Clock> clock;
  if (opt.realtime) {
    clock = std::make_unique<rt::MonotonicClock>();
  } else {
    rt::SimulatedClockOptions sco;
    sco.start_ns = lo.start_ns;
    clock = std::make_unique<rt::SimulatedClock>(sco);
  }
  rt::Executive exec(o.executive, *clock);
  if (const auto s = loop.register_stages(exec); s != rt::AddStageStatus::kOk) {
    return Error{std::string("registering the control stages: ") + std::string(to_string(s))};
  }

  if (!opt.realtime) {
    auto& sclock = static_cast<rt::SimulatedClock&>(*clock);
    exec.arm(lo.start_ns);
    for (;;) {
      sclock.set_ns(exec.next_release_ns());
      sim.step_to(sclock.now_ns());
      exec.run_cycle();
      worker.run_pending();  // lockstep: plans are answered before time moves on
      rec.drain(ch, sim_start_ns, opt.log);
      send_goals();
      if (rec.finished()) break;
      if (sim.evaluation().fallen()) break;
      if (static_cast<double>(sclock.now_ns() - lo.start_ns) * kNsToS > limit_s) break;
    }
  } else {
    if (auto r = sim.start_realtime(); !r) return Error{r.error()};
    sim_start_ns =
        sim.evaluation().now_ns() - static_cast<std::int64_t>(sim.evaluation().elapsed_s() * 1e9);
    std::atomic<bool> stop_planner{false};
    std::thread planner([&] {
      rt::RtThreadOptions po;
      po.name = "incline-plan";
      po.prefault_stack_bytes = 0;
      po.warn = false;
      (void)rt::setup_current_thread(po);
      while (!stop_planner.load(std::memory_order_acquire)) {
        if (!worker.poll()) std::this_thread::sleep_for(std::chrono::microseconds(500));
      }
    });
    rt::RtThreadOptions to;
    to.name = "incline-ctl";
    to.fifo_priority = opt.config.threads.control.fifo_priority;
    to.cpu = opt.config.threads.control.cpu;
    to.lock_memory = false;  // a run inside a tool process; the service locks memory
    to.prefault_stack_bytes =
        static_cast<std::size_t>(opt.config.threads.prefault_stack_kib) * 1024;
    {
      rt::RtThread control(to, [&] { exec.run(); });
      for (;;) {
        std::this_thread::sleep_for(std::chrono::milliseconds(10));
        rec.drain(ch, sim_start_ns, opt.log);
        send_goals();
        if (rec.finished() || sim.evaluation().fallen()) break;
        if (sim.evaluation().elapsed_s() > limit_s) break;
      }
      exec.request_stop();
      control.join();
    }
    stop_planner.store(true, std::memory_order_release);
    planner.join();
    sim.stop_realtime();
    rec.drain(ch, sim_start_ns, opt.log);
  }

  // ---- evaluation -------------------------------------------------------------------------
  NavRunResult res;
  res.wall_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  const auto& ev = sim.evaluation();
  const Truth truth(ev.trajectory());
  const auto tally = ev.safety();
  res.safety_events = tally.events;
  res.plans = worker.records();
  if (opt.log) {
    // The planner's side of every request (the control loop logged the requests).
    for (const auto& p : res.plans) {
      char line[240];
      if (p.improve) {
        (void)std::snprintf(line, sizeof line,
                            "    plan %u (%s): %s (%s: %.2f m against %.2f m left) in %.2f "
                            "ms (CPU %.2f ms), %lld iterations, %u obstacle points, %u way marks",
                            p.request_id, p.reroute ? "reroute" : "improve", to_string(p.verdict),
                            planning::to_string(p.status), p.length_m, p.remaining_m, p.time_ms,
                            p.cpu_ms, static_cast<long long>(p.iterations), p.obstacle_points,
                            p.way_points);
        opt.log(line);
        continue;
      }
      (void)std::snprintf(line, sizeof line,
                          "    plan %u%s: %s in %.2f ms (CPU %.2f ms: overlay %.2f, search %.2f, "
                          "smoothing %.2f), %lld iterations, %u obstacle points",
                          p.request_id, p.replan ? " (replan)" : "", planning::to_string(p.status),
                          p.time_ms, p.cpu_ms, p.overlay_ms, p.solve_ms, p.smooth_ms,
                          static_cast<long long>(p.iterations), p.obstacle_points);
      opt.log(line);
    }
  }
  auto rel_s = [&](std::int64_t t) { return static_cast<double>(t - sim_start_ns) * kNsToS; };

  service::RunReport& r = res.report;
  r.task = task.name;
  r.world = task.world.name;
  r.seed = task.seed;

  // Trace and localization error.
  double se_xy = 0.0;
  double se_yaw = 0.0;
  double max_xy = 0.0;
  std::size_t n_track = 0;
  res.trace.reserve(rec.telemetry.size());
  for (const auto& t : rec.telemetry) {
    TraceSample s;
    s.t_s = rel_s(t.t_ns);
    s.estimate = t.estimate;
    s.truth = truth.pose_at(t.t_ns);
    s.v_mps = t.command.v_mps;
    s.w_radps = t.command.w_radps;
    s.state = t.nav_state;
    s.tracking = tracking_state(t.nav_state);
    s.stopped_by_safety = t.safety_state != safety::SafetyState::kRunning;
    s.local_status = t.local_status;
    s.clearance_m = static_cast<double>(t.clearance_m);
    s.keep_clear_state = t.keep_clear_state;
    s.movers = t.movers;
    s.mover_id = t.mover_id;
    s.path_mover_id = t.path_mover_id;
    if (s.tracking && !truth.empty()) {
      const double exy = std::hypot(t.estimate.x_m - s.truth.x_m, t.estimate.y_m - s.truth.y_m);
      const double eyaw = angle_diff(t.estimate.yaw_rad, s.truth.yaw_rad);
      se_xy += exy * exy;
      se_yaw += eyaw * eyaw;
      max_xy = std::max(max_xy, exy);
      ++n_track;
    }
    res.trace.push_back(s);
  }
  if (n_track > 0) {
    r.localization.rms_xy_m = std::sqrt(se_xy / static_cast<double>(n_track));
    r.localization.rms_yaw_rad = std::sqrt(se_yaw / static_cast<double>(n_track));
    r.localization.max_xy_m = max_xy;
  }

  // Goals.
  const std::int64_t run_start = rec.first_ns >= 0 ? rec.first_ns : sim_start_ns;
  const std::int64_t run_end = rec.telemetry.empty() ? run_start : rec.telemetry.back().t_ns;
  std::int64_t goal_start = run_start;
  bool all_reached = true;
  for (std::size_t i = 0; i < nav.goals.size(); ++i) {
    service::GoalReport g;
    const GoalEvent* ge = nullptr;
    for (const auto& e : rec.goals) {
      if (e.index == i) ge = &e;
    }
    const std::int64_t end = ge != nullptr ? ge->t_ns : run_end;
    g.reached = ge != nullptr && ge->reached;
    g.time_s = static_cast<double>(end - goal_start) * kNsToS;
    g.distance_m = truth.distance_at(end) - truth.distance_at(goal_start);
    g.avg_speed_mps = g.time_s > 0 ? g.distance_m / g.time_s : 0.0;
    const Pose3D p = truth.pose_at(end);
    g.final_error_xy_m = std::hypot(p.x_m - nav.goals[i].pose.x_m, p.y_m - nav.goals[i].pose.y_m);
    g.final_error_yaw_rad = std::abs(angle_diff(p.yaw_rad, nav.goals[i].pose.yaw_rad));
    all_reached = all_reached && g.reached;
    r.goals.push_back(g);
    goal_start = end;
    if (ge == nullptr) {
      // The rest were never started.
      for (std::size_t k = i + 1; k < nav.goals.size(); ++k) r.goals.push_back({});
      all_reached = false;
      break;
    }
  }
  const std::int64_t mission_end = rec.goals.empty() ? run_end : rec.goals.back().t_ns;
  r.time_s = static_cast<double>((all_reached ? mission_end : run_end) - run_start) * kNsToS;
  r.distance_m =
      truth.distance_at(all_reached ? mission_end : run_end) - truth.distance_at(run_start);
  r.avg_speed_mps = r.time_s > 0 ? r.distance_m / r.time_s : 0.0;

  // Outcome: the navigator's, overridden by the simulator's safety record.
  const auto& ns = loop.navigator().status();
  r.outcome = service::outcome_for(ns.state, ns.reason);
  if (!finished_state(ns.state) && !rec.telemetry.empty()) r.outcome = service::Outcome::kTimeout;
  if (tally.collisions > 0) r.outcome = service::Outcome::kCollision;
  if (tally.stair_entries > 0 || tally.falls > 0) r.outcome = service::Outcome::kStairEntry;

  // Planning.
  std::vector<double> all_ms;
  std::vector<double> replan_ms;
  std::vector<double> first_ms;
  // Anytime improvements are not plans the robot waits for: counted apart (the latency
  // figures are the first plans' and the replans').
  std::size_t improvements = 0;
  std::size_t improvements_taken = 0;
  double improve_cpu_max_ms = 0.0;
  std::size_t reroutes = 0;
  std::size_t reroutes_taken = 0;
  double reroute_cpu_max_ms = 0.0;
  for (const auto& p : res.plans) {
    if (p.reroute) {
      ++reroutes;
      reroutes_taken += p.verdict == ImproveVerdict::kTaken ? 1 : 0;
      reroute_cpu_max_ms = std::max(reroute_cpu_max_ms, p.cpu_ms);
      continue;
    }
    if (p.improve) {
      ++improvements;
      improvements_taken += p.verdict == ImproveVerdict::kTaken ? 1 : 0;
      improve_cpu_max_ms = std::max(improve_cpu_max_ms, p.cpu_ms);
      continue;
    }
    all_ms.push_back(p.time_ms);
    (p.replan ? replan_ms : first_ms).push_back(p.time_ms);
  }
  r.planning.count = all_ms.size();
  r.planning.median_ms = median(all_ms);
  r.planning.max_ms = all_ms.empty() ? 0.0 : *std::max_element(all_ms.begin(), all_ms.end());
  r.planning.replans = replan_ms.size();

  // Safety.
  const auto& sup = loop.safety();
  r.safety.collisions = static_cast<std::uint64_t>(tally.collisions);
  r.safety.stair_entries = static_cast<std::uint64_t>(tally.stair_entries);
  r.safety.min_clearance_m = tally.min_clearance_m;
  r.safety.stops = sup.stats().stops;
  r.safety.max_stop_latency_ms = static_cast<double>(sup.stats().max_latency_ns) / 1e6;
  for (std::size_t i = 0; i < sup.event_count(); ++i) {
    const auto& e = sup.event(i);
    service::StopReport s;
    s.cause = safety::to_string(e.cause);
    s.at_s = rel_s(e.cause_ns);
    s.latency_ms = static_cast<double>(e.latency_ns()) / 1e6;
    s.cleared_s = e.cleared_ns != 0 ? rel_s(e.cleared_ns) : std::nan("");
    r.safety.events.push_back(s);
  }

  r.rt = rt_report(exec);

  // Faults: what the robot did about each injection.
  json fault_extra = json::array();
  const auto records = ev.faults();
  for (const auto& fr : records) {
    service::FaultReport f;
    f.kind = std::string(drivers::sim::to_string(fr.spec.kind));
    f.at_s = fr.spec.at_s;
    f.stopped_within_ms = std::nan("");
    const std::int64_t f0 = sim_start_ns + static_cast<std::int64_t>(fr.spec.at_s * 1e9);
    const std::int64_t f1 =
        f0 + static_cast<std::int64_t>((fr.spec.duration_s + 1.0) * 1e9);  // + detection slack
    const safety::StopEvent* hit = nullptr;
    for (std::size_t i = 0; i < sup.event_count(); ++i) {
      const auto& e = sup.event(i);
      if (e.detected_ns >= f0 && e.detected_ns <= f1 &&
          e.cause != safety::StopCause::kOperatorStop) {
        hit = &e;
        break;
      }
    }
    json x;
    x["kind"] = f.kind;
    x["duration_s"] = fr.spec.duration_s;
    x["applied"] = fr.applied;
    if (!fr.note.empty()) x["note"] = fr.note;
    bool stop_needed = true;
    if (hit != nullptr) {
      f.stopped_within_ms = static_cast<double>(hit->zero_commanded_ns - f0) / 1e6;
      const double lat_ms = static_cast<double>(hit->latency_ns()) / 1e6;
      const double cycles = static_cast<double>(hit->zero_commanded_ns - hit->detected_ns) /
                            static_cast<double>(period_ns);
      x["cause"] = safety::to_string(hit->cause);
      x["detected_after_ms"] = static_cast<double>(hit->detected_ns - f0) / 1e6;
      // Two intervals: from the cause (the data went stale, the fault was raised) to the zero
      // command, and from the first cycle that saw it to the zero command (the budget's).
      x["stop_latency_ms"] = lat_ms;
      x["stop_latency_cycles"] =
          static_cast<double>(hit->latency_ns()) / static_cast<double>(period_ns);
      x["detected_to_zero_cycles"] = cycles;
      x["within_budget"] = cycles <= o.safety.stop_latency_budget_cycles;
    } else if (fr.spec.kind == drivers::sim::FaultKind::kKidnap) {
      // The navigator's recovery: the first cycle after the kidnap that rotates in place.
      for (const auto& t : rec.telemetry) {
        if (t.t_ns >= f0 && t.nav_state == navigator::MissionState::kRecovering) {
          f.stopped_within_ms = static_cast<double>(t.t_ns - f0) / 1e6;
          x["cause"] = "localization_lost";
          x["detected_after_ms"] = f.stopped_within_ms;
          x["within_budget"] = true;
          break;
        }
      }
      if (std::isnan(f.stopped_within_ms)) {
        // AMCL tracked through the displacement: no stop was needed.
        stop_needed = false;
        x["note"] = "localization tracked through the kidnap (no loss detected)";
      }
    } else {
      // depth_dropout (mapping only) and a cpu_hog that caused no deadline streak.
      stop_needed = false;
    }
    x["stop_needed"] = stop_needed;
    x["true_stop_after_s"] = fr.stopped_after_s;
    x["resumed_after_s"] = fr.resumed_after_s;
    f.recovered = all_reached && (!stop_needed || fr.resumed_after_s >= 0.0 ||
                                  fr.spec.kind == drivers::sim::FaultKind::kKidnap);
    r.faults.push_back(f);
    fault_extra.push_back(x);
  }

  // The JSON: the spec's fields, then the added ones.
  res.json = service::to_json(r);
  res.json["planning"]["first_plan_ms"] = median(first_ms);
  res.json["planning"]["replan_median_ms"] = median(replan_ms);
  res.json["planning"]["replan_max_ms"] =
      replan_ms.empty() ? 0.0 : *std::max_element(replan_ms.begin(), replan_ms.end());
  res.json["planning"]["p99_ms"] = percentile(all_ms, 0.99);
  res.json["planning"]["improvements"] = improvements;
  res.json["planning"]["improvements_taken"] = improvements_taken;
  res.json["planning"]["improve_cpu_max_ms"] = improve_cpu_max_ms;
  res.json["planning"]["reroutes"] = reroutes;
  res.json["planning"]["reroutes_taken"] = reroutes_taken;
  res.json["planning"]["reroute_cpu_max_ms"] = reroute_cpu_max_ms;
  res.json["localization"]["samples"] = n_track;
  res.json["rt"]["mode"] = opt.realtime ? "realtime" : "lockstep";
  res.json["rt"]["alloc_guard"] = rt::AllocCounter::hook_installed();
  for (std::size_t i = 0; i < fault_extra.size() && i < res.json["faults"].size(); ++i) {
    for (auto it = fault_extra[i].begin(); it != fault_extra[i].end(); ++it) {
      if (!res.json["faults"][i].contains(it.key())) res.json["faults"][i][it.key()] = it.value();
    }
  }
  const auto& cnt = loop.counters();
  res.json["control"] = {{"scans", cnt.scans},
                         {"amcl_updates", cnt.amcl_updates},
                         {"amcl_standstill_updates", cnt.amcl_forced},
                         {"plan_requests", cnt.plan_requests},
                         {"plan_requests_dropped", cnt.plan_requests_dropped},
                         {"paths_set", cnt.paths_set},
                         {"telemetry_dropped", cnt.telemetry_dropped},
                         {"log_dropped", cnt.log_dropped}};
  const auto dev_stats = ev.devices();
  res.json["devices"] = {{"segway_decode_errors", loop.base().counters().decode_errors},
                         {"segway_commands_sent", loop.base().counters().commands_sent},
                         {"rmp_protocol_errors", dev_stats.rmp.protocol_errors},
                         {"hokuyo_scans", loop.laser().counters().scans},
                         {"hokuyo_bad_checksums", loop.laser().counters().bad_checksums},
                         {"hokuyo_garbage_lines", loop.laser().counters().garbage_lines}};
  res.json["wall_s"] = res.wall_s;
  res.json["map"] = maps.directory;
  return res;
}

Expected<void> write_run_report(const std::string& path, const NavRunResult& result) {
  const std::string tmp = path + ".tmp";
  {
    std::ofstream out(tmp, std::ios::trunc);
    if (!out) return Error{"cannot write the report '" + tmp + "'"};
    out << result.json.dump(2, ' ', false, json::error_handler_t::replace) << '\n';
    out.flush();
    if (!out) return Error{"cannot write the report '" + tmp + "'"};
  }
  std::error_code ec;
  std::filesystem::rename(tmp, path, ec);
  if (ec) return Error{"cannot rename '" + tmp + "' to '" + path + "': " + ec.message()};
  return {};
}

}  // namespace incline::core::controller
