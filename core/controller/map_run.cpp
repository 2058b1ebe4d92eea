#include "core/controller/map_run.h"

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <deque>
#include <filesystem>
#include <memory>
#include <unordered_map>
#include <vector>

#include "core/controller/channels.h"
#include "core/controller/control_loop.h"
#include "core/controller/log_format.h"
#include "core/controller/map_bundle.h"
#include "core/controller/mapping_setup.h"
#include "core/controller/options.h"
#include "drivers/sim/loopback.h"
#include "drivers/sim/teleop.h"
#include "maps/grid/map_io.h"
#include "maps/octree/cloud_queue.h"
#include "maps/octree/octree_mapper.h"
#include "maps/slam2d/grid_builder.h"
#include "maps/slam2d/slam2d.h"
#include "maps/traverse/map_outputs.h"
#include "maps/traverse/traversable_map.h"
#include "rt/clock.h"
#include "rt/executive.h"

namespace incline::core::controller {
namespace {

namespace fs = std::filesystem;
using json = nlohmann::ordered_json;
constexpr double kNsToS = 1e-9;

/// Interpolated pose from a time-ordered history (clamped at the ends).
template <class T, class Get>
Pose2D pose_at(const std::deque<T>& h, std::int64_t t, Get get) {
  if (h.empty()) return {};
  if (t <= h.front().first) return get(h.front());
  if (t >= h.back().first) return get(h.back());
  const auto it = std::lower_bound(h.begin(), h.end(), t,
                                   [](const T& e, std::int64_t v) { return e.first < v; });
  const auto& b = *it;
  const auto& a = *(it - 1);
  const double f = static_cast<double>(t - a.first) / static_cast<double>(b.first - a.first);
  const Pose2D pa = get(a);
  const Pose2D pb = get(b);
  return {pa.x_m + f * (pb.x_m - pa.x_m), pa.y_m + f * (pb.y_m - pa.y_m),
          normalize_angle(pa.yaw_rad + f * angle_diff(pb.yaw_rad, pa.yaw_rad))};
}

maps::GroundKind ground_kind(maps::CellReason r) {
  switch (r) {
    case maps::CellReason::kFree:
      return maps::GroundKind::kFloor;
    case maps::CellReason::kSlope:
      return maps::GroundKind::kRamp;
    case maps::CellReason::kUnknown:
      return maps::GroundKind::kUnknown;
    default:
      return maps::GroundKind::kBlocked;
  }
}

Expected<void> write_trajectory(const std::string& path, const std::vector<std::int64_t>& stamps,
                                const std::vector<Pose2D>& poses) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return Error{"cannot write '" + path + "'"};
  for (std::size_t i = 0; i < poses.size(); ++i) {
    std::fprintf(f, "%.6f %.6f %.6f %.6f\n", static_cast<double>(stamps[i]) * kNsToS, poses[i].x_m,
                 poses[i].y_m, poses[i].yaw_rad);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) return Error{"cannot write '" + path + "'"};
  return {};
}

struct Completion {
  int swept = 0;
  int holes = 0;
  int hole_cells = 0;
};

/// Completes the traversable map where the camera cannot see but the tour proves the floor:
///  * the robot's own footprint along the tour (it stood there: unknown cells become free),
///  * small unknown holes in observed floor (the decimated depth rays meet the floor far apart
///    at grazing angles and leave unobserved voxels between them): a 4-connected unknown
///    component of at most max_hole_cells cells, off the map border, whose every neighbour is
///    free floor or an obstacle seen from the floor (a wall's foot; no step, stairs, slope or
///    slope edge next to it) becomes free floor at the free neighbours' mean height.
/// Occupied cells are never changed.
Completion complete_map(maps::TraversableMap& tm, const std::vector<Pose2D>& base_poses,
                        double footprint_radius_m, int max_hole_cells) {
  Completion c;
  auto& grid = tm.grid;
  const auto& geo = grid.geometry();
  const int w = geo.width;
  const int h = geo.height;
  const double res = geo.resolution_m;
  auto idx = [&](int x, int y) {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  };
  auto make_free = [&](int x, int y, float height) {
    grid.set(x, y, maps::cell::kFree);
    tm.reason[idx(x, y)] = maps::CellReason::kFree;
    if (tm.ground.geometry == geo) tm.ground.height_m[idx(x, y)] = height;
  };
  const int rc = static_cast<int>(std::ceil(footprint_radius_m / res));
  const float floor_z = static_cast<float>(tm.stats.base_height_m);
  for (std::size_t k = 0; k < base_poses.size(); k += 4) {
    const auto cc = geo.world_to_cell(base_poses[k].x_m, base_poses[k].y_m);
    for (int dy = -rc; dy <= rc; ++dy) {
      for (int dx = -rc; dx <= rc; ++dx) {
        const maps::CellIndex n{cc.x + dx, cc.y + dy};
        if (!geo.contains(n) || !grid.is_unknown(n)) continue;
        if (std::hypot(dx, dy) * res > footprint_radius_m) continue;
        make_free(n.x, n.y, floor_z);
        ++c.swept;
      }
    }
  }
  std::vector<std::uint8_t> seen(geo.size(), 0);
  std::vector<maps::CellIndex> comp;
  std::vector<maps::CellIndex> stack;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      if (seen[idx(x, y)] != 0 || !grid.is_unknown({x, y})) continue;
      comp.clear();
      stack.assign(1, {x, y});
      seen[idx(x, y)] = 1;
      bool ok = true;
      double zsum = 0.0;
      int zn = 0;
      while (!stack.empty()) {
        const auto q = stack.back();
        stack.pop_back();
        comp.push_back(q);
        if (q.x == 0 || q.y == 0 || q.x == w - 1 || q.y == h - 1) ok = false;
        for (int dy = -1; dy <= 1; ++dy) {
          for (int dx = -1; dx <= 1; ++dx) {
            const maps::CellIndex n{q.x + dx, q.y + dy};
            if ((dx == 0 && dy == 0) || !geo.contains(n)) continue;
            if (grid.is_unknown(n)) {
              if ((dx == 0 || dy == 0) && seen[idx(n.x, n.y)] == 0) {
                seen[idx(n.x, n.y)] = 1;
                stack.push_back(n);
              }
              continue;
            }
            const auto why = tm.reason[idx(n.x, n.y)];
            if (why != maps::CellReason::kFree && why != maps::CellReason::kObstacle) {
              ok = false;  // next to a step, stairs, a slope's edge: leave it unknown
            } else if (why == maps::CellReason::kFree && tm.ground.geometry == geo) {
              const float z = tm.ground.height_m[idx(n.x, n.y)];
              if (std::isfinite(z)) {
                zsum += static_cast<double>(z);
                ++zn;
              }
            }
          }
        }
      }
      if (!ok || static_cast<int>(comp.size()) > max_hole_cells) continue;
      const float z = zn > 0 ? static_cast<float>(zsum / zn) : floor_z;
      for (const auto& q : comp) make_free(q.x, q.y, z);
      ++c.holes;
      c.hole_cells += static_cast<int>(comp.size());
    }
  }
  return c;
}

/// What a cloud was inserted with, to place it again with the final SLAM poses.
struct CloudMeta {
  Eigen::Isometry3f odom_T_camera = Eigen::Isometry3f::Identity();
  int scan_index = -1;  ///< the newest SLAM scan when the cloud arrived
  Eigen::Isometry3f truth_camera = Eigen::Isometry3f::Identity();  ///< evaluation only
};

/// Largest error of camera placements against the simulator's truth (evaluation): height,
/// pitch (the camera axis' elevation), heading and horizontal position.
struct CameraPoseError {
  double max_dz_m = 0.0;
  double max_dpitch_rad = 0.0;
  double max_dyaw_rad = 0.0;
  double max_dxy_m = 0.0;
  std::uint64_t count = 0;

  void add(const Eigen::Isometry3f& est, const Eigen::Isometry3f& truth) {
    const auto pitch = [](const Eigen::Isometry3f& t) {
      return static_cast<double>(std::asin(std::clamp(-t.linear()(2, 0), -1.0F, 1.0F)));
    };
    const auto yaw = [](const Eigen::Isometry3f& t) {
      return static_cast<double>(std::atan2(t.linear()(1, 0), t.linear()(0, 0)));
    };
    const Eigen::Vector3f d = est.translation() - truth.translation();
    max_dz_m = std::max(max_dz_m, static_cast<double>(std::abs(d.z())));
    max_dxy_m = std::max(max_dxy_m, static_cast<double>(d.head<2>().norm()));
    max_dpitch_rad = std::max(max_dpitch_rad, std::abs(pitch(est) - pitch(truth)));
    max_dyaw_rad = std::max(max_dyaw_rad, std::abs(angle_diff(yaw(est), yaw(truth))));
    ++count;
  }
  [[nodiscard]] json to_json() const {
    return {{"frames", count},
            {"max_dz_m", max_dz_m},
            {"max_dpitch_rad", max_dpitch_rad},
            {"max_dyaw_rad", max_dyaw_rad},
            {"max_dxy_m", max_dxy_m}};
  }
};

}  // namespace

Expected<MapRunResult> run_mapping(const drivers::sim::Task& task, const std::string& out_dir,
                                   const MapRunOptions& opt) {
  if (!task.mapping) return Error{task.source + ": the task has no mapping section"};
  const auto& tour = *task.mapping;
  if (tour.route.size() < 2) return Error{task.source + ": mapping.route needs two points"};
  const auto wall0 = std::chrono::steady_clock::now();
  const auto& mc = opt.config.mapping;

  ControllerOptions o = controller_options(opt.config, Mode::kMapping);
  o.seed = task.seed;
  auto rig = make_mapping_rig(task, o, mc);
  if (!rig) return Error{rig.error()};
  const auto& lo = rig->loopback;
  auto& sim = *rig->sim;
  auto& ch = *rig->channels;
  auto& loop = *rig->loop;
  auto& clouds = *rig->clouds;

  auto mo = octree_mapper_options(mc, clouds.max_points(), !opt.true_poses);
  if (!mo) return Error{mo.error()};
  maps::OctreeMapper mapper(*mo);

  const maps::slam2d::Slam2DOptions so = slam_options(o, mc);
  maps::slam2d::Slam2D slam(so);
  const Pose2D lib = so.laser_in_base;
  const Pose2D base_in_laser = inverse(lib);

  // The anchor: the map frame is where the operator put the robot, the route's start.
  const Pose2D start{
      tour.route[0].x_m, tour.route[0].y_m,
      std::atan2(tour.route[1].y_m - tour.route[0].y_m, tour.route[1].x_m - tour.route[0].x_m)};
  bool anchored = false;
  Pose2D anchor;  // map ← odometry frame of the first scan

  std::vector<core::LaserScan> scans;  // kept for the laser grid
  std::vector<std::int64_t> scan_stamps;
  std::vector<Pose2D> scan_odom;
  std::vector<Pose2D> scan_truth;
  std::unordered_map<std::uint64_t, CloudMeta> meta;
  std::deque<std::pair<std::int64_t, drivers::sim::Pose3D>> truth;  // for --true-poses

  drivers::sim::TeleopOptions to;
  to.speed_mps = tour.speed_mps;
  drivers::sim::TeleopRouteFollower teleop(tour.route, to);

  rt::SimulatedClockOptions sco;
  sco.start_ns = lo.start_ns;
  rt::SimulatedClock clock(sco);
  rt::Executive exec(o.executive, clock);
  if (const auto s = loop.register_stages(exec); s != rt::AddStageStatus::kOk) {
    return Error{std::string("registering the control stages: ") + std::string(to_string(s))};
  }

  std::uint64_t joy_seq = 0;
  double spun_rad = 0.0;
  double last_yaw = 0.0;
  bool have_yaw = false;
  std::uint64_t inserted = 0;
  std::uint64_t skipped = 0;
  CameraPoseError cam_err;  // online SLAM placement against the truth, per cloud
  InsertGate gate(
      {opt.insert_min_translation_m, opt.insert_min_rotation_rad, opt.insert_max_interval_s});
  bool finished = false;
  double slam_s = 0.0;
  double octree_s = 0.0;
  const double dt_s = static_cast<double>(o.executive.period_us) * 1e-6;

  auto correction = [&]() -> Eigen::Isometry3f {
    // map ← odom from the newest scan: its SLAM base pose against its odometry.
    if (scan_odom.empty()) return Eigen::Isometry3f::Identity();
    const int i = static_cast<int>(scan_odom.size()) - 1;
    const Pose2D base = compose(compose(anchor, slam.scan_pose(i)), base_in_laser);
    return planar_isometry(compose(base, inverse(scan_odom.back())));
  };

  exec.arm(lo.start_ns);
  for (;;) {
    clock.set_ns(exec.next_release_ns());
    sim.step_to(clock.now_ns());
    const auto tp = sim.evaluation().latest();
    truth.emplace_back(tp.t_ns, tp.pose);
    while (truth.size() > 256) truth.pop_front();
    drivers::sim::TeleopCommand cmd;
    if (spun_rad < opt.spin_at_start_rad) {
      // The operator first turns the robot once on the spot, so the camera sees around the
      // start (it sees the floor from 0.7 m ahead only, and the route leaves the start behind).
      if (have_yaw) spun_rad += std::abs(angle_diff(tp.pose.yaw_rad, last_yaw));
      last_yaw = tp.pose.yaw_rad;
      have_yaw = true;
      cmd.w_radps = opt.spin_rate_radps;
    } else {
      cmd = teleop.update(tp.pose.planar(), dt_s);
    }
    publish_stick(ch, ++joy_seq, clock.now_ns(), cmd);
    exec.run_cycle();

    // --- the map/plan thread's work, answered before time moves on (lockstep) ---
    ScanMsg sm;
    while (ch.scans.try_pop(sm)) {
      const auto t0 = std::chrono::steady_clock::now();
      const auto up = slam.add_scan(sm.scan, sm.odom, {sm.roll_rad, sm.pitch_rad});
      slam_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
      if (up.scan_index < 0) continue;
      if (!anchored) {
        // SLAM's frame starts at the first scan's laser odometry pose.
        anchor = compose(compose(start, lib), inverse(slam.scan_pose(0)));
        anchored = true;
      }
      scans.push_back(sm.scan);
      scan_stamps.push_back(sm.scan.stamp_ns);
      scan_odom.push_back(sm.odom);
      scan_truth.push_back(pose_at(truth, sm.scan.stamp_ns + o.scan_time_offset_ns,
                                   [](const auto& e) { return e.second.planar(); }));
    }
    while (maps::CloudFrame* f = clouds.try_pop()) {
      const double t_s = f->stamp_s;
      const std::int64_t t_ns = static_cast<std::int64_t>(std::llround(t_s * 1e9));
      // The truth at the frame's time, with the camera's mount: the --true-poses placement, and
      // the reference the SLAM placement is measured against.
      const Eigen::Isometry3f truth_camera = [&] {
        drivers::sim::Pose3D p = tp.pose;
        const Pose2D pl = pose_at(truth, t_ns, [](const auto& e) { return e.second.planar(); });
        p.x_m = pl.x_m;
        p.y_m = pl.y_m;
        p.yaw_rad = pl.yaw_rad;
        const auto& m = o.mounts;
        const Eigen::Isometry3f base_T_camera(
            Eigen::Translation3f(static_cast<float>(m.camera_x_m), static_cast<float>(m.camera_y_m),
                                 static_cast<float>(m.camera_z_m)) *
            Eigen::AngleAxisf(static_cast<float>(m.camera_pitch_down_rad),
                              Eigen::Vector3f::UnitY()));
        return Eigen::Isometry3f(p.isometry().cast<float>() * base_T_camera);
      }();
      Eigen::Isometry3f sensor_in_map;
      if (opt.true_poses) {
        sensor_in_map = truth_camera;
      } else {
        if (!anchored) {
          clouds.release(f);  // no SLAM pose yet to place it with
          continue;
        }
        meta[f->sequence] = {f->sensor_in_map, static_cast<int>(scan_odom.size()) - 1,
                             truth_camera};
        sensor_in_map = correction() * f->sensor_in_map;
        cam_err.add(sensor_in_map, truth_camera);
      }
      if (gate.admit(sensor_in_map, t_s)) {
        f->sensor_in_map = sensor_in_map;
        const auto t0 = std::chrono::steady_clock::now();
        (void)mapper.integrate(*f);
        octree_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
        ++inserted;
      } else {
        ++skipped;
      }
      clouds.release(f);
    }
    LogEvent e;
    while (ch.log.try_pop(e)) {
      if (opt.log) opt.log(format_log(e, lo.start_ns));
    }
    Telemetry tel;
    while (ch.telemetry.try_pop(tel)) {
    }
    if (cmd.done) {
      finished = true;
      break;
    }
    if (sim.evaluation().fallen()) break;
    if (static_cast<double>(clock.now_ns() - lo.start_ns) * kNsToS > opt.time_limit_s) break;
  }
  const double tour_wall_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count();

  if (scans.empty()) return Error{"the tour produced no laser scans"};

  // Final SLAM poses (map frame) and the octree rebuilt with them.
  std::vector<Pose2D> laser_poses(scans.size());
  for (std::size_t i = 0; i < scans.size(); ++i) {
    laser_poses[i] = compose(anchor, slam.scan_pose(static_cast<int>(i)));
  }
  std::size_t rebuilt = 0;
  CameraPoseError kf_err;  // keyframes at the final SLAM poses against the truth
  if (!opt.true_poses) {
    const auto t0 = std::chrono::steady_clock::now();
    rebuilt = mapper.rebuild([&](const maps::Keyframe& k) -> std::optional<Eigen::Isometry3f> {
      const auto it = meta.find(k.sequence);
      if (it == meta.end() || it->second.scan_index < 0) return std::nullopt;
      const auto i = static_cast<std::size_t>(it->second.scan_index);
      const Pose2D base = compose(laser_poses[i], base_in_laser);
      const Eigen::Isometry3f corrected =
          planar_isometry(compose(base, inverse(scan_odom[i]))) * it->second.odom_T_camera;
      kf_err.add(corrected, it->second.truth_camera);
      return corrected;
    });
    octree_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  }

  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) return Error{out_dir + ": cannot create: " + ec.message()};
  const fs::path dir(out_dir);
  if (auto r = mapper.map().save_bt((dir / "octree.bt").string()); !r) return Error{r.error()};

  auto tr = traverse_options(opt.config);
  if (!tr) return Error{tr.error()};
  const auto t_tr = std::chrono::steady_clock::now();
  auto tm = maps::build_traversable_map(mapper.map().tree(), *tr);
  if (!tm) return Error{"traversable map: " + tm.error()};
  const double traverse_ms =
      std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t_tr).count();
  std::vector<Pose2D> base_poses(laser_poses.size());
  for (std::size_t i = 0; i < laser_poses.size(); ++i) {
    base_poses[i] = compose(laser_poses[i], base_in_laser);
  }
  const Completion comp =
      complete_map(*tm, base_poses, opt.config.robot.footprint_radius_m, opt.max_hole_cells);
  {
    // The statistics describe the map as written, after the completion.
    auto& st = tm->stats;
    st.cells_free = st.cells_occupied = st.cells_unknown = 0;
    const auto& geo = tm->grid.geometry();
    for (int y = 0; y < geo.height; ++y) {
      for (int x = 0; x < geo.width; ++x) {
        const maps::CellIndex c{x, y};
        if (tm->grid.is_unknown(c)) {
          ++st.cells_unknown;
        } else if (tm->grid.is_occupied(c)) {
          ++st.cells_occupied;
        } else {
          ++st.cells_free;
        }
      }
    }
  }
  if (auto r = maps::write_map_dir(*tm, out_dir); !r) return Error{r.error()};

  // AMCL's laser map from the SLAM poses, on the traversable map's grid alignment.
  maps::slam2d::GridBuilderOptions gb;
  gb.resolution_m = tm->grid.geometry().resolution_m;
  auto laser_grid = maps::slam2d::build_occupancy_grid(laser_poses, scans, gb);
  if (!laser_grid) return Error{"laser map: " + laser_grid.error()};
  if (auto r = maps::save_map(*laser_grid, (dir / "laser.yaml").string()); !r) {
    return Error{r.error()};
  }
  GroundData g;
  g.geometry = tm->ground.geometry;
  g.height_m = tm->ground.height_m;
  g.kind.resize(tm->reason.size());
  for (std::size_t i = 0; i < tm->reason.size(); ++i) {
    g.kind[i] = static_cast<std::uint8_t>(ground_kind(tm->reason[i]));
  }
  if (auto r = save_ground(g, out_dir); !r) return Error{r.error()};
  if (auto r = write_trajectory((dir / "trajectory.txt").string(), scan_stamps, laser_poses); !r) {
    return Error{r.error()};
  }
  {
    // Loopback evaluation: the simulator's true laser pose at every scan, beside SLAM's.
    std::vector<Pose2D> true_laser(scan_truth.size());
    for (std::size_t i = 0; i < scan_truth.size(); ++i) true_laser[i] = compose(scan_truth[i], lib);
    if (auto r = write_trajectory((dir / "trajectory_truth.txt").string(), scan_stamps, true_laser);
        !r) {
      return Error{r.error()};
    }
  }

  // The SLAM's error against the truth (base poses, in the anchored frame: no alignment).
  double se = 0.0;
  double max_e = 0.0;
  for (std::size_t i = 0; i < laser_poses.size(); ++i) {
    const Pose2D b = compose(laser_poses[i], base_in_laser);
    const double e = std::hypot(b.x_m - scan_truth[i].x_m, b.y_m - scan_truth[i].y_m);
    se += e * e;
    max_e = std::max(max_e, e);
  }
  const auto& st = slam.statistics();
  const auto tally = sim.evaluation().safety();
  MapRunResult res;
  res.finished = finished;
  res.stats = {
      {"task", task.name},
      {"world", task.world.name},
      {"seed", task.seed},
      {"out", out_dir},
      {"poses", opt.true_poses ? "truth" : "slam"},
      {"finished", finished},
      {"tour_s", static_cast<double>(clock.now_ns() - lo.start_ns) * kNsToS},
      {"distance_m", sim.evaluation().distance_m()},
      {"collisions", tally.collisions},
      {"stair_entries", tally.stair_entries},
      {"slam",
       {{"scans", st.scans},
        {"nodes", st.nodes},
        {"loops_accepted", st.loops_accepted},
        {"optimizations", st.optimizations},
        {"rms_xy_m", std::sqrt(se / static_cast<double>(laser_poses.size()))},
        {"max_xy_m", max_e},
        {"cpu_s", slam_s}}},
      {"octree",
       {{"frames_inserted", inserted},
        {"frames_skipped", skipped},
        {"frames_dropped", clouds.dropped()},
        {"keyframes_rebuilt", rebuilt},
        {"camera_pose_error_online", cam_err.to_json()},
        {"camera_pose_error_keyframes", kf_err.to_json()},
        {"cpu_s", octree_s}}},
      {"traversable",
       {{"ms", traverse_ms},
        {"layers", tm->layers.size()},
        {"cells_free", tm->stats.cells_free},
        {"cells_occupied", tm->stats.cells_occupied},
        {"cells_unknown", tm->stats.cells_unknown},
        {"completed_swept_cells", comp.swept},
        {"completed_holes", comp.holes},
        {"completed_hole_cells", comp.hole_cells}}},
      {"rt",
       {{"cycles", exec.cycles()},
        {"deadline_misses", exec.deadline_misses()},
        {"heap_allocs_after_init", exec.heap_allocs_after_init()}}},
      {"wall_s", std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0).count()},
      {"tour_wall_s", tour_wall_s}};
  return res;
}

}  // namespace incline::core::controller
