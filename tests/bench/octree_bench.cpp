// Octree insertion speed: incline's ScanIntegrator against stock OctoMap
// insertPointCloud(..., discretize = true) on the same café frames and poses, side by side in
// one run, at 160x120 (the default decimation) and 320x240. The frames are the simulator's
// depth camera (drivers/sim DepthModel) along the café mapping tour with true poses, every
// 0.5 m and 30°, rendered once before timing. One iteration inserts all of them in order into a
// tree that starts empty (the map grows as on the robot; the reset is not timed), so every
// method integrates exactly the same frames.
//
//   BM_StockOctoMap     octomap::OcTree::insertPointCloud(cloud, origin, 4.0, false, true)
//   BM_InclineReference OctreeMapOptions::octomap_reference(): the same model, same tree
//   BM_Incline          the defaults: rays to the points (one per endpoint voxel), a 0.3 m
//                       free-space margin before each endpoint and the grazing margin (see
//                       octree_map.h)
//   BM_Agreement        not timed: after the whole sequence, the fraction of the voxels stock
//                       touched on which each incline mode ends in the same occupied / free /
//                       unknown state, and the octree's memory
// Counters: "frame" = CPU seconds per frame (the number to compare), voxels updated per frame.

#include <cstdio>
#include <cstdlib>
#include <memory>
#include <string>
#include <vector>

#include <benchmark/benchmark.h>
#include <octomap/OcTree.h>

#include "drivers/sim/world.h"
#include "maps/octree/octree_map.h"

#include "tests/maps/octree_sim_frames.h"

namespace {

using namespace incline;
using maps::CloudPoint;

struct Frame {
  Eigen::Isometry3f pose;
  std::vector<CloudPoint> points_map;  // map frame
  octomap::Pointcloud cloud;           // the same, for stock OctoMap
};

std::vector<Frame> make_frames(int decimation) {
  auto world = drivers::sim::load_world(maps::testing::source_path("config/worlds/cafe.yaml"));
  if (!world) {
    std::fprintf(stderr, "%s\n", world.error().c_str());
    std::exit(2);
  }
  drivers::sim::DepthCameraOptions cam;
  cam.decimation = decimation;
  const maps::testing::SimRenderer renderer(*world, cam);
  const auto poses = maps::testing::tour(maps::testing::cafe_route(), 0.5, 0.52);
  std::vector<Frame> frames;
  for (std::size_t i = 0; i < poses.size(); ++i) {
    const auto sf = renderer.render(poses[i], 1 + i);
    Frame f;
    f.pose = sf.sensor_in_map;
    for (const auto& p : sf.points) {
      const Eigen::Vector3f q = f.pose * Eigen::Vector3f(p.x, p.y, p.z);
      f.points_map.push_back({q.x(), q.y(), q.z()});
      f.cloud.push_back(q.x(), q.y(), q.z());
    }
    frames.push_back(std::move(f));
  }
  return frames;
}

const std::vector<Frame>& frames(int width) {
  if (width == 160) {
    static const std::vector<Frame> small = make_frames(4);
    return small;
  }
  static const std::vector<Frame> large = make_frames(2);
  return large;
}

maps::OctreeMapOptions options(int width, bool reference) {
  maps::OctreeMapOptions o =
      reference ? maps::OctreeMapOptions::octomap_reference() : maps::OctreeMapOptions{};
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

void per_frame(benchmark::State& state, std::size_t n_frames) {
  const double n = static_cast<double>(state.iterations()) * static_cast<double>(n_frames);
  state.counters["frame"] =
      benchmark::Counter(n, benchmark::Counter::kIsRate | benchmark::Counter::kInvert);
  state.counters["frames"] = static_cast<double>(n_frames);
}

void run_incline(benchmark::State& state, bool reference) {
  const int width = static_cast<int>(state.range(0));
  const auto& fs = frames(width);
  auto map = std::make_unique<maps::OctreeMap>(options(width, reference));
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
  per_frame(state, fs.size());
  state.counters["voxels/frame"] =
      voxels / (static_cast<double>(state.iterations()) * static_cast<double>(fs.size()));
}

void BM_Incline(benchmark::State& state) {
  run_incline(state, false);
}
void BM_InclineReference(benchmark::State& state) {
  run_incline(state, true);
}

void BM_StockOctoMap(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const auto& fs = frames(width);
  const auto opt = options(width, true);
  auto tree = std::make_unique<octomap::OcTree>(opt.resolution_m);
  set_probs(*tree, opt);
  for (auto _ : state) {
    state.PauseTiming();
    tree->clear();
    state.ResumeTiming();
    for (const auto& f : fs) {
      const auto& t = f.pose.translation();
      tree->insertPointCloud(f.cloud, octomap::point3d(t.x(), t.y(), t.z()), opt.max_range_m, false,
                             true);
    }
  }
  per_frame(state, fs.size());
}

void BM_Agreement(benchmark::State& state) {
  const int width = static_cast<int>(state.range(0));
  const auto& fs = frames(width);
  for (auto _ : state) {
    const auto ref = options(width, true);
    maps::OctreeMap reference(ref);
    maps::OctreeMap fast(options(width, false));
    octomap::OcTree stock(ref.resolution_m);
    set_probs(stock, ref);
    octomap::KeySet touched;
    for (const auto& f : fs) {
      const auto& t = f.pose.translation();
      const octomap::point3d o(t.x(), t.y(), t.z());
      octomap::KeySet fr;
      octomap::KeySet oc;
      stock.computeDiscreteUpdate(f.cloud, o, fr, oc, ref.max_range_m);
      touched.insert(fr.begin(), fr.end());
      touched.insert(oc.begin(), oc.end());
      stock.insertPointCloud(f.cloud, o, ref.max_range_m, false, true);
      reference.insert(f.points_map, t);
      fast.insert(f.points_map, t);
    }
    const auto state_of = [](const octomap::OcTree& tr, const octomap::OcTreeKey& k) {
      const auto* n = tr.search(k);
      return n == nullptr ? -1 : (tr.isNodeOccupied(n) ? 1 : 0);
    };
    double same_ref = 0;
    double same_fast = 0;
    for (const auto& k : touched) {
      const int s = state_of(stock, k);
      same_ref += s == state_of(reference.tree(), k) ? 1 : 0;
      same_fast += s == state_of(fast.tree(), k) ? 1 : 0;
    }
    const auto n = static_cast<double>(touched.size());
    state.counters["agree_reference"] = same_ref / n;
    state.counters["agree_default"] = same_fast / n;
    state.counters["touched"] = n;
    state.counters["octree_MiB"] = static_cast<double>(fast.memory_bytes()) / (1024.0 * 1024.0);
    state.counters["stock_MiB"] = static_cast<double>(stock.memoryUsage()) / (1024.0 * 1024.0);
  }
}

}  // namespace

BENCHMARK(BM_StockOctoMap)->Arg(160)->Arg(320)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_InclineReference)->Arg(160)->Arg(320)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_Incline)->Arg(160)->Arg(320)->Unit(benchmark::kMillisecond)->MinTime(2.0);
BENCHMARK(BM_Agreement)->Arg(160)->Arg(320)->Unit(benchmark::kMillisecond)->Iterations(1);

BENCHMARK_MAIN();
