#pragma once
// The pieces of the map/plan thread's mapping half that both the lockstep mapping tour
// (`incline map`, map_run.cpp) and the real-time mapping profile (`incline profile --load
// mapping`, mapping_profile.cpp) wire the same way: the control loop's clouds into the
// octree's hand-off queue, and the mapper, SLAM and traversable-map options from the robot's
// configuration. Not real-time safe except where a function says so.

#include <cstdint>
#include <memory>

#include <Eigen/Geometry>

#include "core/common/expected.h"
#include "core/controller/channels.h"
#include "core/controller/control_loop.h"
#include "core/controller/options.h"
#include "core/service/config.h"
#include "drivers/rgbd/depth_source.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/task.h"
#include "drivers/sim/teleop.h"
#include "maps/octree/cloud_queue.h"
#include "maps/octree/octree_mapper.h"
#include "maps/slam2d/slam2d.h"
#include "maps/traverse/traversable_map.h"

namespace incline::core::controller {

/// The control loop's clouds into the octree's hand-off queue (odometry frame: the mapper side
/// corrects the pose). A full queue drops the cloud and the queue counts it.
class QueueCloudSink final : public CloudSink {
 public:
  explicit QueueCloudSink(maps::CloudQueue& q) noexcept : q_(q) {}
  /// Real-time safe.
  void publish(const drivers::rgbd::PointCloud& cloud, const Eigen::Isometry3f& odom_T_camera,
               std::int64_t stamp_ns) noexcept override;

 private:
  maps::CloudQueue& q_;
  std::uint64_t seq_ = 0;
};

/// The loopback mapping rig: the task's simulator with the depth camera on, the channels, the
/// control loop in mapping mode on the simulator's device ends, and the clouds' hand-off queue
/// it publishes into. Members are destroyed loop first, simulator last.
struct MappingRig {
  drivers::sim::LoopbackOptions loopback;
  std::unique_ptr<drivers::sim::LoopbackSim> sim;
  std::unique_ptr<Channels> channels;
  std::unique_ptr<maps::CloudQueue> clouds;
  std::unique_ptr<QueueCloudSink> sink;
  std::unique_ptr<ControlLoop> loop;
};

/// Builds the rig for `task` with the controller options `o` (mapping mode).
[[nodiscard]] Expected<MappingRig> make_mapping_rig(const drivers::sim::Task& task,
                                                    const ControllerOptions& o,
                                                    const service::MappingConfig& mc);

/// Which clouds go into the octree: one when the camera moved or turned enough since the last
/// inserted one, or after a maximum interval (the camera runs at 30 Hz; neighbouring frames add
/// little). Real-time safe.
class InsertGate {
 public:
  struct Options {
    double min_translation_m = 0.10;
    double min_rotation_rad = 0.10;
    double max_interval_s = 1.0;
  };
  InsertGate() noexcept = default;
  explicit InsertGate(const Options& o) noexcept : o_(o) {}
  /// True (and the pose and time remembered) when the cloud at `camera_in_map`, `t_s` is to be
  /// inserted.
  bool admit(const Eigen::Isometry3f& camera_in_map, double t_s) noexcept;

 private:
  Options o_;
  Eigen::Isometry3f last_ = Eigen::Isometry3f::Identity();
  double last_s_ = -1e9;
};

/// The tele-operator's stick command into the joystick mailbox (the only writer). Real-time
/// safe.
void publish_stick(Channels& ch, std::uint64_t seq, std::int64_t now_ns,
                   const drivers::sim::TeleopCommand& cmd) noexcept;

/// Queue slots from the config, slot size from the camera and the cloud decimation.
[[nodiscard]] maps::CloudQueueOptions cloud_queue_options(const service::MappingConfig& mc,
                                                          const drivers::rgbd::CameraInfo& camera,
                                                          int decimation);

/// The octree mapper's options; an error names the bad mapping field.
[[nodiscard]] Expected<maps::OctreeMapperOptions> octree_mapper_options(
    const service::MappingConfig& mc, std::uint32_t max_points_per_frame, bool keep_keyframes);

/// 2D SLAM's options: the laser mount and the mapping section's node and loop-closure fields.
[[nodiscard]] maps::slam2d::Slam2DOptions slam_options(const ControllerOptions& o,
                                                       const service::MappingConfig& mc);

/// The traversable map's options (robot size, climbable slope, layers); an error names the bad
/// field.
[[nodiscard]] Expected<maps::TraverseOptions> traverse_options(const service::Config& c);

/// map ← camera for a plane pose (z up). Real-time safe.
[[nodiscard]] Eigen::Isometry3f planar_isometry(const Pose2D& p) noexcept;

}  // namespace incline::core::controller
