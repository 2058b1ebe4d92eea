#pragma once
// `incline run --config FILE`: the service systemd starts (config/incline.service).
//
// Threads (../shared/DESIGN.md; priorities and CPUs from the config's `threads` section):
//   control   SCHED_FIFO on its CPU: the executive at the control period with the
//             ControlLoop's stages, on CLOCK_MONOTONIC
//   map/plan  SCHED_OTHER at the configured nice level: the PlanWorker
//   service   this thread: the control socket (core/service ControlServer), the signalfd
//             (SIGTERM/SIGINT), the log drain (stderr, i.e. the journal) and sd_notify: READY=1
//             once the control loop beats, STATUS= once a second, WATCHDOG=1 only while the
//             control loop's heartbeat is fresh.
//
// mode: hardware opens SocketCAN, the Hokuyo (serial or TCP) and the RGB-D camera; when the
// CAN bus or the laser cannot be opened the service prints one line naming the device and the
// error and exits 1 without ever commanding motion (systemd's Restart=on-failure retries).
// mode: loopback runs the simulator of loopback.world in real time on its own thread.
// SIGTERM: the control loop commands zero until the base is at rest, then the threads stop
// and the process exits 0.
//
// Not real-time safe (start-up, the service thread); the control thread is.

#include <cstdio>

#include "core/service/config.h"

namespace incline::core::controller {

struct ServiceRunOptions {
  std::FILE* log = stderr;
  /// Seconds to wait for the robot to come to rest after SIGTERM before giving up.
  double shutdown_timeout_s = 5.0;
};

/// Runs the service until SIGTERM/SIGINT. Returns the process exit code (0 clean stop, 1 a
/// device or start-up failure, 2 bad configuration files).
int run_service(const service::Config& config, const ServiceRunOptions& options = {});

}  // namespace incline::core::controller
