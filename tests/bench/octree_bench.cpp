// Octree insertion speed: incline's ScanIntegrator against stock OctoMap
// insertPointCloud(..., discretize = true) on the same café frames and poses, side by side in
// one run, at 160x120 (the default decimation) and 320x240. Frames are the depth camera's view
// along the café mapping tour, rendered once before timing. One iteration inserts all of them
// in order into a tree that starts empty (the map grows as on the robot; the reset is not
// timed), so both methods integrate exactly the same frames. Counters: "frame" = CPU-time
// seconds per frame (the number to compare), voxels updated per frame, and for the stock runs
// "agree" = the fraction of touched voxels on which the two trees end up in the same
// occupied/free/unknown state after the whole sequence, and the octree's memory.

#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include <cstdio>
#include <memory>
#include <random>
#include <string>
#include <vector>

#include "maps/octree/octree_map.h"
#include "tests/maps/octree_world_scene.h"

namespace {

using namespace incline;
using maps::CloudPoint;

struct Frame {
  Eigen::Isometry3f pose;
  std::vector<CloudPoint> points_map;  // map frame
  octomap::Pointcloud cloud;           // the same, for stock OctoMap
};

std::vector<Frame> make_frames(int width) {
  const std::string path = std::string(INCLINE_SOURCE_DIR) + "/config/worlds/cafe.yaml";
  auto world = drivers::sim::load_world(path);
  if (!world) {
    std::fprintf(stderr, "%s\n", world.error().c_str());
    std::exit(2);
  }
  const auto scene = maps::testing::scene_from_world(*world);
  maps::testing::Camera cam;
  cam.width = width;
  cam.height = width * 3 / 4;
  cam.focal_px = 570.3 * width / 640.0;
  // Every 0.5 m and 30° of the tour: 60-70 distinct views.
  const auto poses =
      maps::testing::tour_camera_poses(*world, cam, maps::testing::cafe_route(), 0.5, 0.52);
  std::mt19937 rng(1);
  std::vector<Frame> frames;
  for (const auto& pose : poses) {
    Frame f;
    f.pose = pose;
    for (const auto& p : maps::testing::render(scene, cam, pose, rng)) {
      const Eigen::Vector3f q = pose * Eigen::Vector3f(p.x, p.y, p.z);
      f.points_map.push_back({q.x(), q.y(), q.z()});
      f.cloud.push_back(q.x(), q.y(), q.z());
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

const std::vector<Frame>& frames(int width) {
  if (width == 160) {
    static const std::vector<Frame> small = make_frames(160);
    return small;
  }
  static const std::vector<Frame> large = make_frames(320);
  return large;
}

maps::OctreeMapOptions options(int width) {
  maps::OctreeMapOptions o;
  o.max_points_per_frame = static_cast<std::size_t>(width * width * 3 / 4);
  return o;
}

void set_probs(octomap::OcTree& t, const maps::OctreeMapOptions& o) {
  t.setOccupancyThres(o.occupancy_threshold);
  t.setProbHit(o.prob_hit);
  t.setProbMiss(o.prob_miss);
  t.setClampingThresMin(o.clamp_min);
  t.setClampingThresMax(o.clamp_max);
}

void BM_Incline(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const auto& fs = frames(width);
  auto map = std::make_unique<maps::OctreeMap>(options(width));
  double voxels = 0;
  for (auto _ : state) {
    state.PauseTiming();
    map->clear();
    state.ResumeTiming();
    for (const auto& f : fs) {
      const auto s = map->insert(f.points_map, f.pose.translation());
      voxels += s.free_voxels + s.occupied_voxels;
    }
  }
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(fs.size());
  state.counters["voxels/frame"] = voxels / n;
  state.counters["frame"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["frames"] = static_cast<double>(fs.size());
}

void BM_StockOctoMap(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const auto& fs = frames(width);
  const auto opt = options(width);
  auto tree = std::make_unique<octomap::OcTree>(opt.resolution_m);
  set_probs(*tree, opt);
  for (auto _ : state) {
    state.PauseTiming();
    tree->clear();
    state.ResumeTiming();
    for (const auto& f : fs) {
      const auto& t = f.pose.translation();
      tree->insertPointCloud(f.cloud, octomap::point3d(t.x(), t.y(), t.z()), opt.max_range_m,
                             false, true);
    }
  }
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(fs.size());
  state.counters["frame"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);

  // Agreement of the two trees after the whole sequence (outside the timed loop).
  maps::OctreeMap fast(opt);
  octomap::OcTree stock(opt.resolution_m);
  set_probs(stock, opt);
  octomap::KeySet touched;
  for (const auto& f : fs) {
    const auto& t = f.pose.translation();
    const octomap::point3d o(t.x(), t.y(), t.z());
    octomap::KeySet fr;
    octomap::KeySet oc;
    stock.computeDiscreteUpdate(f.cloud, o, fr, oc, opt.max_range_m);
    touched.insert(fr.begin(), fr.end());
    touched.insert(oc.begin(), oc.end());
    stock.insertPointCloud(f.cloud, o, opt.max_range_m, false, true);
    fast.insert(f.points_map, t);
  }
  std::size_t same = 0;
  for (const auto& k : touched) {
    const auto* a = stock.search(k);
    const auto* b = fast.tree().search(k);
    const int ca = a == nullptr ? -1 : (stock.isNodeOccupied(a) ? 1 : 0);
    const int cb = b == nullptr ? -1 : (fast.tree().isNodeOccupied(b) ? 1 : 0);
    same += ca == cb ? 1 : 0;
  }
  state.counters["agree"] = static_cast<double>(same) / static_cast<double>(touched.size());
  state.counters["octree_MiB"] = static_cast<double>(fast.memory_bytes()) / (1024.0 * 1024.0);
}

}  // namespace

BENCHMARK(BM_StockOctoMap)->Arg(160)->Arg(320)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_Incline)->Arg(160)->Arg(320)->Unit(benchmark::kMillisecond)->MinTime(2.0);

BENCHMARK_MAIN();
