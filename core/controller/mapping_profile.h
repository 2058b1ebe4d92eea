#pragma once
// `incline profile --load mapping`: the real control loop in mapping mode, in real time, while
// the map/plan thread does the real mapping work. The simulator runs the café in its own
// thread on CLOCK_MONOTONIC; the control loop (the real Segway and Hokuyo drivers on loopback
// devices, odometry, the depth camera → cloud stage, safety, CAN out) runs on the executive on
// a SCHED_FIFO thread pinned to one CPU; the map/plan thread (other CPU, SCHED_OTHER) runs 2D
// SLAM on the scans, inserts the clouds into the OctoMap placed with the SLAM-corrected
// odometry, and rebuilds the layers and the traversable map every few seconds; the calling
// thread plays the tele-operator along the tour's route. What it measures: the control stages'
// latency and the deadline misses while the mapper competes for caches, memory bandwidth and
// the kernel. Not real-time safe (it sets up and tears down the threads).

#include <cstdint>
#include <functional>

#include "core/common/expected.h"
#include "core/service/config.h"
#include "drivers/sim/task.h"
#include "rt/executive.h"
#include "rt/thread.h"

namespace incline::core::controller {

struct MappingProfileOptions {
  service::Config config;          ///< robot configuration (mapping, robot, control sections)
  double seconds = 10.0;           ///< how long the control loop runs (s)
  std::int64_t period_us = 10000;  ///< control period (us)
  int fifo_priority = 80;          ///< control thread; 0: SCHED_OTHER
  int control_cpu = -1;            ///< -1: not pinned
  int map_cpu = -1;                ///< map/plan thread; -1: not pinned
  double traverse_every_s = 5.0;   ///< the traversable map is rebuilt this often
  /// Called from the calling thread about every 100 ms with the fraction done.
  std::function<void(double)> progress;
};

struct MappingProfileResult {
  rt::RtSetupResult setup;  ///< what the control thread was granted
  double elapsed_s = 0.0;
  double tour_distance_m = 0.0;
  bool tour_finished = false;
  std::uint64_t scans = 0;  ///< laser scans SLAM took in
  int slam_nodes = 0;
  std::uint64_t clouds_inserted = 0;  ///< into the octree
  std::uint64_t clouds_skipped = 0;   ///< camera had not moved enough since the last insert
  std::uint64_t clouds_dropped = 0;   ///< the hand-off queue was full (the mapper behind)
  std::uint64_t scans_dropped = 0;    ///< the scan queue was full
  int traverse_builds = 0;
  double slam_cpu_s = 0.0;  ///< map/plan thread CPU time per kind of work
  double octree_cpu_s = 0.0;
  double traverse_cpu_s = 0.0;
  double traverse_max_ms = 0.0;
};

/// Runs the profile on `tour` (a task with a mapping section). `report` is called with the
/// executive once the control thread has stopped (its histograms are readable then), before the
/// executive goes away. Errors: no mapping section, bad options, a device or thread set-up
/// failure.
Expected<MappingProfileResult> run_mapping_profile(
    const drivers::sim::Task& tour, const MappingProfileOptions& options,
    const std::function<void(const rt::Executive&, const MappingProfileResult&)>& report);

}  // namespace incline::core::controller
