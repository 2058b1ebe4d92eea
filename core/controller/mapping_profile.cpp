#include "core/controller/mapping_profile.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <ctime>
#include <string>
#include <thread>
#include <vector>

#include "core/controller/channels.h"
#include "core/controller/control_loop.h"
#include "core/controller/mapping_setup.h"
#include "core/controller/options.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/teleop.h"
#include "maps/octree/cloud_queue.h"
#include "maps/octree/octree_mapper.h"
#include "maps/slam2d/slam2d.h"
#include "maps/traverse/traversable_map.h"
#include "rt/clock.h"

namespace incline::core::controller {
namespace {

double thread_cpu_s() noexcept {
  timespec ts{};
  (void)clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + static_cast<double>(ts.tv_nsec) * 1e-9;
}

}  // namespace

Expected<MappingProfileResult> run_mapping_profile(
    const drivers::sim::Task& task, const MappingProfileOptions& opt,
    const std::function<void(const rt::Executive&, const MappingProfileResult&)>& report) {
  if (!task.mapping) return Error{task.source + ": the task has no mapping section"};
  const auto& tour = *task.mapping;
  if (tour.route.size() < 2) return Error{task.source + ": mapping.route needs two points"};
  if (!(opt.seconds > 0.0)) return Error{"mapping profile: seconds must be > 0"};
  if (!(opt.traverse_every_s > 0.0)) return Error{"mapping profile: traverse_every_s must be > 0"};
  const auto& mc = opt.config.mapping;

  ControllerOptions o = controller_options(opt.config, Mode::kMapping);
  o.seed = task.seed;
  o.executive.period_us = opt.period_us;
  o.executive.summary_every_cycles = 0;
  auto rig = make_mapping_rig(task, o, mc);
  if (!rig) return Error{rig.error()};
  auto& sim = *rig->sim;
  auto& ch = *rig->channels;
  auto& loop = *rig->loop;
  auto& clouds = *rig->clouds;

  auto mo = octree_mapper_options(mc, clouds.max_points(), false);
  if (!mo) return Error{mo.error()};
  maps::OctreeMapper mapper(*mo);
  const maps::slam2d::Slam2DOptions so = slam_options(o, mc);
  maps::slam2d::Slam2D slam(so);
  auto tr = traverse_options(opt.config);
  if (!tr) return Error{tr.error()};

  rt::MonotonicClock clock;
  rt::Executive exec(o.executive, clock);
  if (const auto s = loop.register_stages(exec); s != rt::AddStageStatus::kOk) {
    return Error{std::string("registering the control stages: ") + std::string(to_string(s))};
  }
  drivers::sim::TeleopOptions teleop_o;
  teleop_o.speed_mps = tour.speed_mps;
  drivers::sim::TeleopRouteFollower teleop(tour.route, teleop_o);

  MappingProfileResult res;
  std::atomic<bool> stop_map{false};
  const Pose2D start{
      tour.route[0].x_m, tour.route[0].y_m,
      std::atan2(tour.route[1].y_m - tour.route[0].y_m, tour.route[1].x_m - tour.route[0].x_m)};

  // The map/plan thread: the same work as the lockstep tour's, as fast as the data comes.
  auto map_thread = [&] {
    rt::RtThreadOptions mt;
    mt.name = "incline-map";
    mt.cpu = opt.map_cpu;
    mt.prefault_stack_bytes = 0;
    mt.warn = false;
    (void)rt::setup_current_thread(mt);
    const Pose2D lib = so.laser_in_base;
    const Pose2D base_in_laser = inverse(lib);
    bool anchored = false;
    Pose2D anchor;
    Pose2D last_odom;
    int last_scan = -1;
    InsertGate gate;
    auto last_traverse = std::chrono::steady_clock::now();
    for (;;) {
      // Read before draining, so that what was queued before the stop is still taken in.
      const bool stopping = stop_map.load(std::memory_order_acquire);
      bool worked = false;
      ScanMsg sm;
      while (ch.scans.try_pop(sm)) {
        worked = true;
        const double t0 = thread_cpu_s();
        const auto up = slam.add_scan(sm.scan, sm.odom, {sm.roll_rad, sm.pitch_rad});
        res.slam_cpu_s += thread_cpu_s() - t0;
        ++res.scans;
        if (up.scan_index < 0) continue;
        if (!anchored) {
          anchor = compose(compose(start, lib), inverse(slam.scan_pose(0)));
          anchored = true;
        }
        last_scan = up.scan_index;
        last_odom = sm.odom;
      }
      while (maps::CloudFrame* f = clouds.try_pop()) {
        worked = true;
        if (!anchored) {
          clouds.release(f);
          continue;
        }
        const double t0 = thread_cpu_s();
        const Pose2D base = compose(compose(anchor, slam.scan_pose(last_scan)), base_in_laser);
        const Eigen::Isometry3f in_map =
            planar_isometry(compose(base, inverse(last_odom))) * f->sensor_in_map;
        if (gate.admit(in_map, f->stamp_s)) {
          f->sensor_in_map = in_map;
          (void)mapper.integrate(*f);
          ++res.clouds_inserted;
        } else {
          ++res.clouds_skipped;
        }
        res.octree_cpu_s += thread_cpu_s() - t0;
        clouds.release(f);
      }
      const auto now = std::chrono::steady_clock::now();
      if (res.clouds_inserted > 0 &&
          std::chrono::duration<double>(now - last_traverse).count() >= opt.traverse_every_s) {
        const double t0 = thread_cpu_s();
        auto tm = maps::build_traversable_map(mapper.map().tree(), *tr);
        const double dt = thread_cpu_s() - t0;
        if (tm) {
          ++res.traverse_builds;
          res.traverse_cpu_s += dt;
          res.traverse_max_ms = std::max(res.traverse_max_ms, dt * 1e3);
        }
        last_traverse = now;
        worked = true;
      }
      if (stopping && !worked) break;
      if (!worked) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
    res.slam_nodes = slam.node_count();
  };

  if (auto r = sim.start_realtime(); !r) return Error{r.error()};
  const auto cycles = static_cast<std::uint64_t>(
      std::llround(opt.seconds * 1e6 / static_cast<double>(opt.period_us)));
  const auto wall0 = std::chrono::steady_clock::now();
  std::thread mapper_thread(map_thread);
  {
    rt::RtThreadOptions to;
    to.name = "incline-ctl";
    to.fifo_priority = opt.fifo_priority;
    to.cpu = opt.control_cpu;
    to.lock_memory = true;
    to.prefault_stack_bytes =
        static_cast<std::size_t>(opt.config.threads.prefault_stack_kib) * 1024;
    rt::RtThread control(to, [&] { exec.run(cycles); });
    res.setup = control.setup();
    // The tele-operator: the stick at the control rate, from the simulator's truth.
    const double dt_s = static_cast<double>(opt.period_us) * 1e-6;
    std::uint64_t seq = 0;
    auto next = std::chrono::steady_clock::now();
    auto last_progress = next;
    while (exec.cycles() < cycles) {
      next += std::chrono::microseconds(opt.period_us);
      std::this_thread::sleep_until(next);
      const auto tp = sim.evaluation().latest();
      const auto cmd = teleop.update(tp.pose.planar(), dt_s);
      res.tour_finished = cmd.done;
      publish_stick(ch, ++seq, clock.now_ns(), cmd);
      LogEvent e;
      while (ch.log.try_pop(e)) {
      }
      Telemetry t;
      while (ch.telemetry.try_pop(t)) {
      }
      if (opt.progress && next - last_progress >= std::chrono::milliseconds(100)) {
        opt.progress(static_cast<double>(exec.cycles()) / static_cast<double>(cycles));
        last_progress = next;
      }
    }
    control.join();
  }
  stop_map.store(true, std::memory_order_release);
  mapper_thread.join();
  sim.stop_realtime();
  res.elapsed_s = std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();
  res.tour_distance_m = sim.evaluation().distance_m();
  res.clouds_dropped = clouds.dropped();
  res.scans_dropped = ch.scans.dropped();
  if (report) report(exec, res);
  return res;
}

}  // namespace incline::core::controller
