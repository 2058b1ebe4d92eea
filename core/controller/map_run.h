#pragma once
// A loopback mapping tour (`incline map`, the demo): the simulator of the task's world, the
// control loop in mapping mode on the executive (the real Segway and Hokuyo drivers, the depth
// camera), the tele-operator stand-in driving the task's route through the joystick mailbox,
// and the map/plan thread's mapping work: 2D SLAM on the scans, the depth clouds placed with
// the SLAM-corrected odometry into the OctoMap (rebuilt from its keyframes with the final SLAM
// poses at the end), then the layers and the traversable map (maps/traverse).
//
// Lockstep simulated time, one thread: each cycle the simulator runs to the executive's next
// release, the control cycle runs, then the mapping work drains the scan and cloud queues
// before time moves on (same seed, same maps).
//
// The map frame is the world frame by anchoring: the tour starts at its route's first point
// facing the second (as the operator places the robot), and SLAM's frame is tied to that pose.
// With true_poses the clouds are placed with the simulator's true poses instead (evaluation).
// The truth is read only for the tele-operator stand-in, the anchor and the error figures.
// Not real-time safe.

#include <cstdint>
#include <functional>
#include <string>

#include <nlohmann/json.hpp>

#include "core/common/expected.h"
#include "core/service/config.h"
#include "drivers/sim/task.h"

namespace incline::core::controller {

struct MapRunOptions {
  service::Config config;  ///< the robot's configuration (mapping, robot, threads sections)
  bool true_poses = false;
  /// A cloud is inserted when the camera moved this far or turned this much since the last
  /// inserted one (the camera runs at 30 Hz; neighbouring frames add little), or after
  /// insert_max_interval_s.
  double insert_min_translation_m = 0.10;
  double insert_min_rotation_rad = 0.10;
  double insert_max_interval_s = 1.0;
  /// Before the route, the robot turns this much on the spot at the start (0: not at all).
  double spin_at_start_rad = 2.0 * 3.141592653589793;
  double spin_rate_radps = 0.5;
  double time_limit_s = 600.0;
  /// Unknown holes in observed floor up to this many cells are filled (see map_run.cpp).
  int max_hole_cells = 2000;  ///< the tour gives up after this much simulated time
  std::function<void(const std::string&)> log;
};

struct MapRunResult {
  nlohmann::ordered_json stats;  ///< what `incline map --json` prints
  bool finished = false;         ///< the route was driven to its end
};

/// Drives the tour and writes the map directory (../shared/spec/cli.md): octree.bt,
/// layer_<i>.pgm/.yaml, traversable.pgm/.yaml, map.png, trajectory.txt (per scan: stamp and the
/// SLAM laser pose in the map frame), and the added files laser.pgm/.yaml (the 2D SLAM grid,
/// AMCL's map) and ground.yaml/.bin (the costmap's ground surface). Errors name the cause.
Expected<MapRunResult> run_mapping(const drivers::sim::Task& task, const std::string& out_dir,
                                   const MapRunOptions& options);

}  // namespace incline::core::controller
