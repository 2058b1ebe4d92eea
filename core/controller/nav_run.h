#pragma once
// A loopback navigation run (`incline nav`, the demo, the integration tests, the seed bench):
// the simulator of the task's world with the real drivers on its device ends, the control loop
// on the executive, the plan worker, and the evaluation that turns the simulator's truth into
// the run report (../shared/spec/tasks-and-reports.md).
//
// Lockstep (default): one thread. Each cycle the simulated clock moves to the executive's next
// release, the simulator runs up to it, the control cycle runs, then the plan worker answers
// every pending request (the determinism rule of plan_worker.h). Same seed, same run.
// Real time: the simulator in its thread on CLOCK_MONOTONIC, the control loop on a SCHED_FIFO
// thread (when permitted), the plan worker on the map/plan thread, and this thread monitoring.
//
// The truth is read only here, for the report: the control loop sees the devices alone.
// Not real-time safe.

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

#include <nlohmann/json.hpp>

#include "core/common/expected.h"
#include "core/controller/channels.h"
#include "core/controller/map_bundle.h"
#include "core/controller/plan_worker.h"
#include "core/service/config.h"
#include "core/service/report.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/task.h"

namespace incline::core::controller {

struct NavRunOptions {
  service::Config config;  ///< the robot's configuration (default: config/incline.yaml's values)
  bool realtime = false;
  /// Log lines (safety stops, navigator states, ...) go here; empty: dropped.
  std::function<void(const std::string&)> log;
  /// Runs this long past the task's time limit before giving up (the navigator times out).
  double grace_s = 5.0;
  /// Depth camera rendering in the simulator (navigation does not use it; off saves time).
  bool depth_camera = false;
};

/// One control cycle as evaluated.
struct TraceSample {
  double t_s = 0.0;
  Pose2D estimate;
  drivers::sim::Pose3D truth;
  double v_mps = 0.0;
  double w_radps = 0.0;
  navigator::MissionState state = navigator::MissionState::kIdle;
  bool tracking = false;  ///< counted in the localization error (planning/following/replanning)
  bool stopped_by_safety = false;
  std::uint8_t local_status = 0;  ///< LocalPlannerStatus
  double clearance_m = 0.0;
  std::uint8_t keep_clear_state = 0;  ///< KeepClearState
  int movers = 0;                     ///< moving tracks watched
  std::uint32_t mover_id = 0;         ///< mover in conflict ahead (0: none)
  std::uint32_t path_mover_id = 0;    ///< mover whose strip the robot leaves or keeps out of
};

struct NavRunResult {
  service::RunReport report;
  /// The report's JSON with the added fields (planning replans, fault details, ...).
  nlohmann::ordered_json json;
  std::vector<TraceSample> trace;
  std::vector<PlanRecord> plans;
  std::vector<drivers::sim::SafetyEvent> safety_events;
  double wall_s = 0.0;
};

/// Runs the task's navigation section on the maps. Errors: the task has no navigation, the
/// maps do not fit the world, the simulator cannot start.
Expected<NavRunResult> run_navigation(const drivers::sim::Task& task, const MapBundle& maps,
                                      const NavRunOptions& options);

/// Writes the result's JSON to `path` (temporary file + rename, as service::write_report).
Expected<void> write_run_report(const std::string& path, const NavRunResult& result);

}  // namespace incline::core::controller
