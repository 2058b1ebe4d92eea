#include "core/controller/service_run.h"

#include <atomic>
#include <chrono>
#include <cmath>
#include <filesystem>
#include <memory>
#include <string>
#include <thread>

#include <sys/resource.h>
#include <sys/syscall.h>
#include <unistd.h>

#include "core/controller/control_loop.h"
#include "core/controller/log_format.h"
#include "core/controller/map_bundle.h"
#include "core/controller/plan_worker.h"
#include "core/service/control_server.h"
#include "core/service/signals.h"
#include "drivers/can/socketcan.h"
#include "drivers/hokuyo/byte_stream.h"
#include "drivers/rgbd/file_depth_source.h"
#include "drivers/rgbd/openni2_source.h"
#include "drivers/segway/segway_driver.h"
#include "drivers/sim/loopback.h"
#include "rt/clock.h"
#include "rt/executive.h"
#include "rt/systemd_notify.h"
#include "rt/thread.h"

namespace incline::core::controller {
namespace {

/// The devices the service drives, whichever mode provides them.
struct DeviceSet {
  std::unique_ptr<drivers::sim::LoopbackSim> sim;
  std::unique_ptr<drivers::can::SocketCanBus> can;
  std::unique_ptr<drivers::hokuyo::FdStream> laser;
  std::unique_ptr<drivers::rgbd::DepthSource> camera;
  ControlDevices devices;
  std::string description;
};

Expected<DeviceSet> open_devices(const service::Config& c, std::FILE* log) {
  DeviceSet d;
  if (c.mode == service::RunMode::kLoopback) {
    auto world = drivers::sim::load_world(c.loopback.world);
    if (!world) return Error{world.error()};
    drivers::sim::LoopbackOptions lo;
    lo.seed = c.loopback.seed;
    lo.start = Pose2D{c.loopback.start[0], c.loopback.start[1], c.loopback.start[2]};
    lo.depth_enabled = false;  // navigation does not use the camera
    auto sim = drivers::sim::LoopbackSim::create(*world, lo);
    if (!sim) return Error{sim.error()};
    d.sim = std::move(*sim);
    d.devices = {&d.sim->robot().can(), d.sim->robot().laser_stream(), nullptr};
    d.description = "loopback (" + world->name + ", seed " + std::to_string(c.loopback.seed) + ")";
    return d;
  }
  const auto& dev = c.devices;
  auto can =
      drivers::can::SocketCanBus::open(dev.can.interface, drivers::segway::rmp_socketcan_options());
  if (!can) return Error{"Segway base: " + can.error()};
  d.can = std::move(*can);
  if (dev.hokuyo.connection == service::HokuyoConnection::kSerial) {
    drivers::hokuyo::SerialOptions so;
    so.baud = dev.hokuyo.baud;
    auto s = drivers::hokuyo::open_serial(dev.hokuyo.device, so);
    if (!s) return Error{"Hokuyo: " + s.error()};
    d.laser = std::move(*s);
  } else {
    auto s = drivers::hokuyo::open_tcp(dev.hokuyo.host, dev.hokuyo.port);
    if (!s) return Error{"Hokuyo: " + s.error()};
    d.laser = std::move(*s);
  }
  // The camera serves mapping; navigation runs without it (a warning, not a failure).
  if (dev.camera.backend == service::CameraBackend::kOpenNi2) {
    drivers::rgbd::OpenNi2Options oo;
    oo.uri = dev.camera.uri;
    oo.width = dev.camera.width;
    oo.height = dev.camera.height;
    oo.fps = static_cast<int>(std::lround(dev.camera.rate_hz));
    auto cam = drivers::rgbd::OpenNi2Source::open(oo);
    if (cam) {
      d.camera = std::move(*cam);
    } else {
      std::fprintf(log, "incline run: RGB-D camera: %s (navigation continues without it)\n",
                   cam.error().c_str());
    }
  } else if (dev.camera.backend == service::CameraBackend::kFile) {
    auto cam = drivers::rgbd::FileDepthSource::open(dev.camera.folder);
    if (cam) {
      d.camera = std::move(*cam);
    } else {
      std::fprintf(log, "incline run: RGB-D camera: %s (navigation continues without it)\n",
                   cam.error().c_str());
    }
  }
  d.devices = {d.can.get(), d.laser.get(), d.camera.get()};
  d.description = "hardware (" + dev.can.interface + ", " +
                  (dev.hokuyo.connection == service::HokuyoConnection::kSerial
                       ? dev.hokuyo.device
                       : dev.hokuyo.host + ":" + std::to_string(dev.hokuyo.port)) +
                  ")";
  return d;
}

void set_nice(int nice) {
  if (nice == 0) return;
  // Linux: per-thread nice through the thread id.
  (void)setpriority(PRIO_PROCESS, static_cast<id_t>(syscall(SYS_gettid)), nice);
}

}  // namespace

int run_service(const service::Config& c, const ServiceRunOptions& so) {
  std::FILE* log = so.log;
  // Signals first, so every thread started below inherits the blocked mask.
  auto signals = service::SignalWatcher::open();
  if (!signals) {
    std::fprintf(log, "incline run: %s\n", signals.error().c_str());
    return 1;
  }

  auto maps = load_map_bundle(c.maps.directory, c.maps.traversable);
  if (!maps) {
    std::fprintf(log, "incline run: maps: %s (make one with `incline map`)\n",
                 maps.error().c_str());
    return 2;
  }

  auto devices = open_devices(c, log);
  if (!devices) {
    std::fprintf(log, "incline run: %s: not starting; the robot is not commanded\n",
                 devices.error().c_str());
    return 1;
  }

  ControllerOptions o = controller_options(c, Mode::kNavigate);
  o.run_mode = c.mode;
  Channels ch(o.channels);
  const maps::GroundSurface ground = maps->ground.view();
  NavigationMaps nm{&maps->traversable, &maps->laser, maps->ground.empty() ? nullptr : &ground};
  auto loop_or = ControlLoop::create(o, devices->devices, &nm, ch);
  if (!loop_or) {
    std::fprintf(log, "incline run: %s\n", loop_or.error().c_str());
    return 2;
  }
  auto& loop = **loop_or;
  auto worker_or = PlanWorker::create(o, maps->traversable, ch, plan_worker_options(c));
  if (!worker_or) {
    std::fprintf(log, "incline run: %s\n", worker_or.error().c_str());
    return 2;
  }
  auto& worker = **worker_or;

  InitialPose ip;
  if (c.mode == service::RunMode::kLoopback) {
    ip.guess = {c.loopback.start[0], c.loopback.start[1], c.loopback.start[2]};
    ip.std_xy_m = o.initial_std_xy_m;
    ip.std_yaw_rad = o.initial_std_yaw_rad;
  } else {
    ip.global = true;  // no pose is known at power-on: particles over the whole map
  }
  loop.set_initial_pose(ip);

  auto server =
      service::ControlServer::open(service::control_server_options(c), ch.commands, ch.status);
  if (!server) {
    std::fprintf(log, "incline run: control socket: %s\n", server.error().c_str());
    return 1;
  }

  rt::MonotonicClock clock;
  rt::Executive exec(o.executive, clock);
  if (loop.register_stages(exec) != rt::AddStageStatus::kOk) {
    std::fprintf(log, "incline run: cannot register the control stages\n");
    return 1;
  }
  rt::SystemdNotifier notify({}, &exec.heartbeat());

  if (devices->sim) {
    if (auto r = devices->sim->start_realtime(); !r) {
      std::fprintf(log, "incline run: simulator: %s\n", r.error().c_str());
      return 1;
    }
  }
  std::atomic<bool> stop_planner{false};
  std::thread planner([&] {
    rt::RtThreadOptions po;
    po.name = "incline-plan";
    po.cpu = c.threads.map_plan.cpu;
    po.prefault_stack_bytes = 0;
    po.warn = false;
    (void)rt::setup_current_thread(po, log);
    set_nice(c.threads.map_plan.nice);
    while (!stop_planner.load(std::memory_order_acquire)) {
      if (!worker.poll()) std::this_thread::sleep_for(std::chrono::milliseconds(1));
    }
  });
  rt::RtThreadOptions to;
  to.name = "incline-ctl";
  to.fifo_priority = c.threads.control.fifo_priority;
  to.cpu = c.threads.control.cpu;
  to.lock_memory = c.threads.lock_memory;
  to.prefault_stack_bytes = static_cast<std::size_t>(c.threads.prefault_stack_kib) * 1024;
  int exit_code = 0;
  {
    rt::RtThread control(to, [&] { exec.run(); });
    (void)control.setup();
    std::fprintf(log, "incline run: %s, control socket %s, period %lld us\n",
                 devices->description.c_str(), (*server)->path().c_str(),
                 static_cast<long long>(o.executive.period_us));
    bool ready = false;
    bool stopping = false;
    std::int64_t stop_started_ns = 0;
    std::int64_t last_status_ns = 0;
    std::int64_t t0 = rt::MonotonicClock::read();
    rt::ExecutiveSummary summary;
    for (;;) {
      const auto pr = (*server)->poll_once(20, (*signals)->fd());
      if (pr.extra_ready) {
        const int sig = (*signals)->take();
        if (sig != 0 && !stopping) {
          std::fprintf(log, "incline run: signal %d: stopping the robot\n", sig);
          stopping = true;
          stop_started_ns = rt::MonotonicClock::read();
          loop.request_shutdown();
          (void)notify.stopping();
        }
      }
      LogEvent e;
      while (ch.log.try_pop(e)) std::fprintf(log, "%s\n", format_log(e, t0).c_str());
      Telemetry t;
      while (ch.telemetry.try_pop(t)) {
      }
      const std::int64_t now = rt::MonotonicClock::read();
      if (!ready && exec.cycles() > 10) {
        ready = true;
        (void)notify.ready();
      }
      if (ready) (void)notify.poll(now);
      if (now - last_status_ns > 1'000'000'000 && exec.fetch_summary(summary)) {
        last_status_ns = now;
        char buf[160];
        std::snprintf(buf, sizeof buf, "cycles %llu, deadline misses %llu",
                      static_cast<unsigned long long>(summary.cycles),
                      static_cast<unsigned long long>(summary.deadline_misses));
        (void)notify.status(buf);
      }
      if (stopping) {
        if (loop.shutdown_done()) break;
        if (static_cast<double>(now - stop_started_ns) * 1e-9 > so.shutdown_timeout_s) {
          std::fprintf(log, "incline run: the robot did not come to rest within %.1f s\n",
                       so.shutdown_timeout_s);
          exit_code = 1;
          break;
        }
      }
    }
    exec.request_stop();
    control.join();
  }
  stop_planner.store(true, std::memory_order_release);
  planner.join();
  if (devices->sim) devices->sim->stop_realtime();
  std::fprintf(log, "incline run: stopped (%llu cycles, %llu deadline misses)\n",
               static_cast<unsigned long long>(exec.cycles()),
               static_cast<unsigned long long>(exec.deadline_misses()));
  return exit_code;
}

}  // namespace incline::core::controller
