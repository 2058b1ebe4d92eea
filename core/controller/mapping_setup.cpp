#include "core/controller/mapping_setup.h"

#include <algorithm>
#include <numbers>
#include <string>

namespace incline::core::controller {

void QueueCloudSink::publish(const drivers::rgbd::PointCloud& cloud,
                             const Eigen::Isometry3f& odom_T_camera,
                             std::int64_t stamp_ns) noexcept {
  maps::CloudFrame* f = q_.try_acquire();
  if (f == nullptr) return;  // the mapper is behind: dropped and counted by the queue
  const auto n = static_cast<std::uint32_t>(
      std::min<std::size_t>(static_cast<std::size_t>(cloud.count), f->points.size()));
  for (std::uint32_t i = 0; i < n; ++i) {
    const auto& p = cloud.points[i];
    f->points[i] = {p.x, p.y, p.z};
  }
  f->count = n;
  f->sequence = ++seq_;
  f->stamp_s = static_cast<double>(stamp_ns) * 1e-9;
  f->sensor_in_map = odom_T_camera;
  q_.publish(f);
}

bool InsertGate::admit(const Eigen::Isometry3f& camera_in_map, double t_s) noexcept {
  const double moved_m =
      static_cast<double>((camera_in_map.translation() - last_.translation()).norm());
  const double turned_rad = static_cast<double>(
      Eigen::AngleAxisf(camera_in_map.linear().transpose() * last_.linear()).angle());
  if (moved_m < o_.min_translation_m && turned_rad < o_.min_rotation_rad &&
      t_s - last_s_ < o_.max_interval_s) {
    return false;
  }
  last_ = camera_in_map;
  last_s_ = t_s;
  return true;
}

void publish_stick(Channels& ch, std::uint64_t seq, std::int64_t now_ns,
                   const drivers::sim::TeleopCommand& cmd) noexcept {
  JoystickMsg& j = ch.joystick.write_buffer();
  j.seq = seq;
  j.stamp_ns = now_ns;
  j.v_mps = cmd.v_mps;
  j.w_radps = cmd.w_radps;
  ch.joystick.publish();
}

maps::CloudQueueOptions cloud_queue_options(const service::MappingConfig& mc,
                                            const drivers::rgbd::CameraInfo& camera,
                                            int decimation) {
  const int dec = std::max(1, decimation);
  maps::CloudQueueOptions q;
  q.slots = static_cast<std::uint32_t>(std::max(2, mc.frame_queue_capacity));
  q.max_points = static_cast<std::uint32_t>(((camera.width + dec - 1) / dec) *
                                            ((camera.height + dec - 1) / dec));
  return q;
}

Expected<MappingRig> make_mapping_rig(const drivers::sim::Task& task, const ControllerOptions& o,
                                      const service::MappingConfig& mc) {
  MappingRig rig;
  rig.loopback = drivers::sim::LoopbackOptions::for_mapping(task);
  rig.loopback.depth_enabled = true;
  auto sim = drivers::sim::LoopbackSim::create(task.world, rig.loopback);
  if (!sim) return Error{sim.error()};
  rig.sim = std::move(*sim);
  rig.channels = std::make_unique<Channels>(o.channels);
  auto& robot = rig.sim->robot();
  const ControlDevices dev{&robot.can(), robot.laser_stream(), &robot.depth()};
  auto loop = ControlLoop::create(o, dev, nullptr, *rig.channels);
  if (!loop) return Error{loop.error()};
  rig.clouds = std::make_unique<maps::CloudQueue>(
      cloud_queue_options(mc, robot.depth().info(), o.cloud.decimation));
  rig.sink = std::make_unique<QueueCloudSink>(*rig.clouds);
  rig.loop = std::move(*loop);
  rig.loop->set_cloud_sink(rig.sink.get());
  return rig;
}

Expected<maps::OctreeMapperOptions> octree_mapper_options(const service::MappingConfig& mc,
                                                          std::uint32_t max_points_per_frame,
                                                          bool keep_keyframes) {
  maps::OctreeMapperOptions mo;
  mo.map.resolution_m = mc.octree_resolution_m;
  mo.map.occupancy_threshold = mc.occupancy_threshold;
  mo.map.prob_hit = mc.prob_hit;
  mo.map.prob_miss = mc.prob_miss;
  mo.map.clamp_min = mc.clamp_min;
  mo.map.clamp_max = mc.clamp_max;
  mo.map.max_range_m = mc.max_range_m;
  mo.map.max_points_per_frame = max_points_per_frame;
  mo.keep_keyframes = keep_keyframes;
  if (const std::string bad = mo.map.validate(); !bad.empty()) {
    return Error{"mapping options: " + bad};
  }
  return mo;
}

maps::slam2d::Slam2DOptions slam_options(const ControllerOptions& o,
                                         const service::MappingConfig& mc) {
  maps::slam2d::Slam2DOptions so;
  so.laser_in_base = laser_in_base(o.mounts);
  so.laser_height_m = o.mounts.laser_z_m;  // levels scans by the base's tilt, drops floor hits
  so.node_min_travel_m = mc.node_min_travel_m;
  so.node_min_rotation_rad = mc.node_min_rotation_deg * std::numbers::pi / 180.0;
  so.loop_closure = mc.loop_closure;
  so.loop_search_radius_m = mc.loop_search_radius_m;
  so.loop_min_travel_m = mc.loop_min_travel_m;
  return so;
}

Expected<maps::TraverseOptions> traverse_options(const service::Config& c) {
  const auto& mc = c.mapping;
  maps::TraverseOptions tr;
  tr.method = mc.method == service::TraverseMethod::kHeightmap ? maps::TraverseMethod::kHeightMap
                                                               : maps::TraverseMethod::kLayers;
  tr.layers = mc.layers;
  tr.layer_spacing_m = mc.layer_spacing_m;
  tr.theta_rad = c.robot.max_climb_slope_deg * std::numbers::pi / 180.0;
  tr.robot_height_m = c.robot.height_m;
  tr.footprint_radius_m = c.robot.footprint_radius_m;
  if (const std::string bad = tr.validate(mc.octree_resolution_m); !bad.empty()) {
    return Error{"traverse options: " + bad};
  }
  return tr;
}

Eigen::Isometry3f planar_isometry(const Pose2D& p) noexcept {
  return Eigen::Isometry3f(
      Eigen::Translation3f(static_cast<float>(p.x_m), static_cast<float>(p.y_m), 0.0F) *
      Eigen::AngleAxisf(static_cast<float>(p.yaw_rad), Eigen::Vector3f::UnitZ()));
}

}  // namespace incline::core::controller
