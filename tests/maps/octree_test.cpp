#include <atomic>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>
#include <thread>

#include <gtest/gtest.h>
#include <octomap/OcTree.h>

#include "maps/octree/cloud_queue.h"
#include "maps/octree/octree_map.h"
#include "maps/octree/octree_mapper.h"
#include "maps/octree/scan_integrator.h"

#include "tests/maps/octree_sim_frames.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;
namespace sim = drivers::sim;

// A hall with a wall ahead of the robot (x = 5), a low box, a ramp and a table.
sim::World room_world() {
  sim::World w = testing::hall(8.0, 8.0);
  w.primitives.push_back(testing::prim("wall", sim::Box{{5.0, 1.0, 0}, {5.2, 7.0, 2.5}, 0}));
  w.primitives.push_back(testing::prim("box", sim::Box{{3.5, 4.5, 0}, {4.0, 5.0, 0.4}, 0}));
  w.primitives.push_back(testing::prim("ramp", sim::Ramp{{3.0, 2.5}, {4.8, 2.5}, 1.0, 0.0, 0.3}));
  w.primitives.push_back(
      testing::prim("table", sim::Table{{4.0, 5.8}, 0.8, 0.8, 0.75, 0.04, 0.03}));
  return w;
}

const sim::World& room() {
  static const sim::World w = room_world();
  return w;
}

testing::SimFrame frame_at(double x, double y, double yaw, std::uint64_t seed = 1) {
  static const testing::SimRenderer renderer(room());
  return renderer.render({x, y, yaw}, seed);
}

octomap::Pointcloud to_octomap(const std::vector<CloudPoint>& pts, const Eigen::Isometry3f& pose) {
  octomap::Pointcloud pc;
  for (const auto& p : pts) {
    const Eigen::Vector3f q = pose * Eigen::Vector3f(p.x, p.y, p.z);
    pc.push_back(q.x(), q.y(), q.z());
  }
  return pc;
}

std::vector<CloudPoint> to_map(const std::vector<CloudPoint>& pts, const Eigen::Isometry3f& pose) {
  std::vector<CloudPoint> out;
  for (const auto& p : pts) {
    const Eigen::Vector3f q = pose * Eigen::Vector3f(p.x, p.y, p.z);
    out.push_back({q.x(), q.y(), q.z()});
  }
  return out;
}

void set_probs(octomap::OcTree& t, const OctreeMapOptions& o) {
  t.setOccupancyThres(o.occupancy_threshold);
  t.setProbHit(o.prob_hit);
  t.setProbMiss(o.prob_miss);
  t.setClampingThresMin(o.clamp_min);
  t.setClampingThresMax(o.clamp_max);
}

struct Agreement {
  std::size_t touched = 0;
  std::size_t same_class = 0;
  std::size_t same_logodds = 0;
};

// Compares two trees on every voxel key in `keys`: occupied/free/unknown and log-odds.
Agreement compare(const octomap::OcTree& a, const octomap::OcTree& b, const octomap::KeySet& keys) {
  Agreement r;
  for (const auto& k : keys) {
    ++r.touched;
    const auto* na = a.search(k);
    const auto* nb = b.search(k);
    const int ca = na == nullptr ? -1 : (a.isNodeOccupied(na) ? 1 : 0);
    const int cb = nb == nullptr ? -1 : (b.isNodeOccupied(nb) ? 1 : 0);
    if (ca == cb) ++r.same_class;
    if (na != nullptr && nb != nullptr && na->getLogOdds() == nb->getLogOdds()) ++r.same_logodds;
  }
  return r;
}

TEST(OctreeMapOptions, ValidatesEveryField) {
  EXPECT_TRUE(OctreeMapOptions{}.validate().empty());
  auto bad = [](auto mutate) {
    OctreeMapOptions o;
    mutate(o);
    return !o.validate().empty();
  };
  EXPECT_TRUE(bad([](auto& o) { o.resolution_m = 0.0; }));
  EXPECT_TRUE(bad([](auto& o) { o.resolution_m = std::nan(""); }));
  EXPECT_TRUE(bad([](auto& o) { o.prob_hit = 0.5; }));
  EXPECT_TRUE(bad([](auto& o) { o.prob_miss = 0.5; }));
  EXPECT_TRUE(bad([](auto& o) { o.clamp_min = 0.98; }));
  EXPECT_TRUE(bad([](auto& o) { o.occupancy_threshold = 0.99; }));
  EXPECT_TRUE(bad([](auto& o) { o.max_range_m = 0.0; }));
  EXPECT_TRUE(bad([](auto& o) { o.max_range_m = 40.0; }));  // 800 voxels of scratch per axis
  EXPECT_TRUE(bad([](auto& o) { o.max_points_per_frame = 0; }));
  EXPECT_TRUE(bad([](auto& o) { o.free_space_margin_m = -0.1; }));
  EXPECT_TRUE(bad([](auto& o) { o.grazing_margin_max_m = -0.1; }));
  EXPECT_TRUE(bad([](auto& o) { o.grazing_margin_max_m = 5.0; }));  // > max range
  EXPECT_FALSE(bad([](auto& o) { o.grazing_margin_max_m = 0.0; }));
  EXPECT_THROW(OctreeMap(OctreeMapOptions{.resolution_m = -1.0}), std::invalid_argument);
}

TEST(OctreeMap, DefaultsAreThePapers) {
  OctreeMap m;
  EXPECT_DOUBLE_EQ(m.tree().getResolution(), 0.05);
  EXPECT_NEAR(m.tree().getOccupancyThres(), 0.7, 1e-6);
}

// The fast path must reproduce stock insertPointCloud(discretize = true) on a sequence of
// frames from several poses (overlapping views, so updates accumulate and clamp).
TEST(ScanIntegrator, MatchesStockOctoMapOnASequenceOfFrames) {
  OctreeMapOptions opt = OctreeMapOptions::octomap_reference();
  OctreeMap fast(opt);
  octomap::OcTree stock(opt.resolution_m);
  set_probs(stock, opt);
  octomap::KeySet all;
  const double poses[][3] = {{2, 4, 0},       {2.1, 4.05, 0.1}, {2.2, 3.9, -0.3},
                             {2.3, 4.3, 0.5}, {2.0, 4.0, 0.02}, {2.5, 3.5, -0.6}};
  std::uint64_t seed = 7;
  for (const auto& q : poses) {
    const auto fr0 = frame_at(q[0], q[1], q[2], seed++);
    const auto& pose = fr0.sensor_in_map;
    const auto& pts = fr0.points;
    ASSERT_GT(pts.size(), 10000u);
    const auto pc = to_octomap(pts, pose);
    const octomap::point3d origin(pose.translation().x(), pose.translation().y(),
                                  pose.translation().z());
    octomap::KeySet fr;
    octomap::KeySet oc;
    stock.computeDiscreteUpdate(pc, origin, fr, oc, opt.max_range_m);
    all.insert(fr.begin(), fr.end());
    all.insert(oc.begin(), oc.end());
    stock.insertPointCloud(pc, origin, opt.max_range_m, false, true);
    const auto s = fast.insert(pts, pose);
    ASSERT_EQ(s.status, InsertStatus::kOk);
    EXPECT_EQ(s.occupied_voxels, oc.size());
    EXPECT_EQ(s.free_voxels, fr.size());
  }
  const auto r = compare(stock, fast.tree(), all);
  ASSERT_GT(r.touched, 50000u);
  EXPECT_GE(static_cast<double>(r.same_class), 0.99 * static_cast<double>(r.touched));
  EXPECT_GE(static_cast<double>(r.same_logodds), 0.99 * static_cast<double>(r.touched));
  // In practice the arithmetic is the same, so the trees are identical.
  EXPECT_EQ(r.same_class, r.touched);
  EXPECT_EQ(stock.getNumLeafNodes(), fast.num_leaves());
  EXPECT_EQ(stock.size(), fast.num_nodes());
}

TEST(ScanIntegrator, MaxRangeCutsRaysAndMarksNoEndpoint) {
  OctreeMapOptions opt;
  opt.max_range_m = 2.0;
  OctreeMap m(opt);
  const std::vector<CloudPoint> pts = {{1.5f, 0.f, 0.f}, {3.0f, 0.5f, 0.f}};
  const auto s = m.insert(pts, Eigen::Vector3f(0.01f, 0.01f, 0.01f));
  ASSERT_EQ(s.status, InsertStatus::kOk);
  EXPECT_EQ(s.occupied_voxels, 1u);
  const auto* near_end = m.tree().search(1.5, 0.0, 0.0);
  ASSERT_NE(near_end, nullptr);
  EXPECT_TRUE(m.tree().isNodeOccupied(near_end));
  EXPECT_EQ(m.tree().search(3.0, 0.5, 0.0), nullptr);  // beyond max range: untouched
  // Free up to ~2 m along the long ray, nothing beyond.
  const auto* cleared =
      m.tree().search(1.9 * 3.0 / std::hypot(3.0, 0.5), 1.9 * 0.5 / std::hypot(3.0, 0.5), 0.0);
  ASSERT_NE(cleared, nullptr);
  EXPECT_FALSE(m.tree().isNodeOccupied(cleared));
  EXPECT_EQ(
      m.tree().search(2.2 * 3.0 / std::hypot(3.0, 0.5), 2.2 * 0.5 / std::hypot(3.0, 0.5), 0.0),
      nullptr);
}

// Hit/miss/clamping/threshold are configurable and act as the log-odds model says: with
// prob_hit 0.7 a voxel needs 3 hits to pass 0.9, and the threshold decides occupancy.
TEST(OctreeMap, HitMissClampAndThresholdBothSides) {
  OctreeMapOptions opt;
  opt.prob_hit = 0.7;
  opt.clamp_max = 0.9;
  opt.occupancy_threshold = 0.8;
  OctreeMap m(opt);
  const std::vector<CloudPoint> one = {{1.0f, 0.0f, 0.0f}};
  const Eigen::Vector3f o(0.01f, 0.01f, 0.01f);
  m.insert(one, o);
  const auto* n = m.tree().search(1.0, 0.0, 0.0);
  ASSERT_NE(n, nullptr);
  EXPECT_NEAR(n->getOccupancy(), 0.7, 1e-5);
  EXPECT_FALSE(m.tree().isNodeOccupied(n));  // 0.7 < 0.8
  m.insert(one, o);
  n = m.tree().search(1.0, 0.0, 0.0);
  EXPECT_NEAR(n->getOccupancy(), 0.7 * 0.7 / (0.7 * 0.7 + 0.3 * 0.3), 1e-5);  // 0.845
  EXPECT_TRUE(m.tree().isNodeOccupied(n));
  for (int i = 0; i < 5; ++i) m.insert(one, o);
  n = m.tree().search(1.0, 0.0, 0.0);
  EXPECT_NEAR(n->getOccupancy(), 0.9, 1e-5);  // clamped
  // A voxel crossed by a ray (beyond the free-space margin: this flat ray keeps its last
  // 0.8 m) is a miss: prob_miss 0.4 once.
  const auto* f = m.tree().search(0.15, 0.0, 0.0);
  ASSERT_NE(f, nullptr);
  EXPECT_LT(f->getOccupancy(), 0.5);
}

// A ray rising at elevation e keeps its misses off the last resolution / sin(e) before its
// endpoint, at least free_space_margin_m (steep rays) and at most grazing_margin_max_m (flat
// rays): 0.05 / sin(5°) = 0.57 m.
TEST(OctreeMap, GrazingMarginBothSides) {
  const auto free_at = [](double elevation_deg, double back_m) {
    OctreeMap m;  // defaults: margin 0.3 m, grazing up to 0.8 m
    const double e = elevation_deg * std::numbers::pi / 180.0;
    const Eigen::Vector3f o(0.01f, 0.01f, 0.01f);
    const float len = 3.0f;
    const Eigen::Vector3f dir(static_cast<float>(std::cos(e)), 0.0f,
                              static_cast<float>(std::sin(e)));
    const Eigen::Vector3f end = o + len * dir;
    const std::vector<CloudPoint> one = {{end.x(), end.y(), end.z()}};
    m.insert(one, o);
    const Eigen::Vector3f q = o + (len - static_cast<float>(back_m)) * dir;
    const auto* n = m.tree().search(static_cast<double>(q.x()), static_cast<double>(q.y()),
                                    static_cast<double>(q.z()));
    return n != nullptr && !m.tree().isNodeOccupied(n);
  };
  // 5°: 0.57 m protected; cleared beyond.
  EXPECT_FALSE(free_at(5.0, 0.45));
  EXPECT_TRUE(free_at(5.0, 0.75));
  // 1° (0.05 / sin 1° = 2.9 m > 0.8 m): capped at 0.8 m (a table top 3 cm into its voxel row,
  // seen from 2.5 m below at 3°, keeps its near part).
  EXPECT_FALSE(free_at(1.0, 0.45));
  EXPECT_FALSE(free_at(1.0, 0.75));
  EXPECT_TRUE(free_at(1.0, 0.95));
  EXPECT_FALSE(free_at(0.0, 0.75));  // horizontal: the cap too
  EXPECT_TRUE(free_at(0.0, 0.95));
  // 45° (0.07 m < 0.3 m): the fixed margin.
  EXPECT_FALSE(free_at(45.0, 0.2));
  EXPECT_TRUE(free_at(45.0, 0.45));
}

TEST(OctreeMap, RejectsBadFramesWithDistinctStatuses) {
  OctreeMapOptions opt;
  opt.max_points_per_frame = 4;
  OctreeMap m(opt);
  const float nan = std::nanf("");
  std::vector<CloudPoint> pts = {{1, 0, 0}, {nan, 0, 0}, {0, 2, 0}};
  auto s = m.insert(pts, Eigen::Vector3f(0.01f, 0.01f, 0.01f));
  EXPECT_EQ(s.status, InsertStatus::kOk);
  EXPECT_EQ(s.invalid_points, 1u);
  EXPECT_EQ(s.occupied_voxels, 2u);
  s = m.insert(pts, Eigen::Vector3f(nan, 0, 0));
  EXPECT_EQ(s.status, InsertStatus::kBadPose);
  s = m.insert(pts, Eigen::Vector3f(1e6f, 0, 0));
  EXPECT_EQ(s.status, InsertStatus::kOriginOutOfMap);
  pts.resize(5);
  s = m.insert(pts, Eigen::Vector3f(0, 0, 0));
  EXPECT_EQ(s.status, InsertStatus::kTooManyPoints);
  Eigen::Isometry3f bad = Eigen::Isometry3f::Identity();
  bad.translation().x() = nan;
  pts.resize(2);
  EXPECT_EQ(m.insert(pts, bad).status, InsertStatus::kBadPose);
}

TEST(OctreeMap, SensorFrameInsertEqualsMapFrameInsert) {
  const auto f = frame_at(2.2, 3.9, 0.3, 3);
  const auto& pose = f.sensor_in_map;
  const auto& pts = f.points;
  OctreeMap a;
  OctreeMap b;
  a.insert(pts, pose);
  b.insert(to_map(pts, pose), pose.translation());
  EXPECT_EQ(a.num_nodes(), b.num_nodes());
  octomap::KeySet keys;
  for (auto it = a.tree().begin_leafs(); it != a.tree().end_leafs(); ++it) keys.insert(it.getKey());
  const auto r = compare(a.tree(), b.tree(), keys);
  EXPECT_EQ(r.same_class, r.touched);
}

class OctreeFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           ("incline_octree_test_" +
            std::string(::testing::UnitTest::GetInstance()->current_test_info()->name()));
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& n) const { return (dir_ / n).string(); }
  std::string saved_map() {
    OctreeMap m;
    const auto f = frame_at(2, 4, 0);
    m.insert(f.points, f.sensor_in_map);
    const auto p = path("m.bt");
    EXPECT_TRUE(m.save_bt(p));
    nodes_ = m.num_nodes();
    return p;
  }
  std::string read(const std::string& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
  }
  void write(const std::string& p, const std::string& bytes) {
    std::ofstream(p, std::ios::binary) << bytes;
  }
  fs::path dir_;
  std::size_t nodes_ = 0;
};

TEST_F(OctreeFileTest, RoundTrip) {
  const auto p = saved_map();
  auto m = load_octree(p);
  ASSERT_TRUE(m) << m.error();
  EXPECT_EQ(m->num_nodes(), nodes_);
  EXPECT_DOUBLE_EQ(m->tree().getResolution(), 0.05);
  // octomap's own reader agrees.
  octomap::OcTree t(0.1);
  ASSERT_TRUE(t.readBinary(p));
  EXPECT_EQ(t.size(), nodes_);
}

TEST_F(OctreeFileTest, TruncatedCorruptAndEmptyFilesAreClearErrors) {
  const auto p = saved_map();
  const std::string good = read(p);
  const auto expect_error = [&](const std::string& bytes, const std::string& needle) {
    const auto q = path("bad.bt");
    write(q, bytes);
    auto m = load_octree(q);
    ASSERT_FALSE(m);
    EXPECT_NE(m.error().find(q), std::string::npos) << m.error();
    EXPECT_NE(m.error().find(needle), std::string::npos) << m.error();
  };
  expect_error(good.substr(0, good.size() - 7), "truncated");
  expect_error(good.substr(0, 40), "truncated header");
  expect_error(good + "xyz", "trailing");
  expect_error("", "empty file");
  expect_error("hello\n", "not an OctoMap");
  std::string wrong_res = good;
  wrong_res.replace(wrong_res.find("res 0.05"), 8, "res -0.1");
  expect_error(wrong_res, "bad resolution");
  std::string coarse = good;
  coarse.replace(coarse.find("res 0.05"), 8, "res 2.00");
  expect_error(coarse, "resolution 2");
  std::string wrong_size = good;
  wrong_size.replace(wrong_size.find("size "), 5, "size 1");
  expect_error(wrong_size, "nodes");
  std::string color = good;
  color.replace(color.find("id OcTree"), 9, "id ColorOcTree");
  expect_error(color, "ColorOcTree");
  // Every child code "inner node": a stream that never ends and would nest past 16 levels.
  const auto data = good.find("data\n") + 5;
  std::string deep = good.substr(0, data) + std::string(64, '\xff');
  expect_error(deep, "corrupt");
  OctreeMap empty;
  ASSERT_TRUE(empty.save_bt(path("empty.bt")));
  auto e = load_octree(path("empty.bt"));
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("empty octree"), std::string::npos) << e.error();
  auto missing = load_octree(path("nope.bt"));
  ASSERT_FALSE(missing);
  EXPECT_NE(missing.error().find("cannot open"), std::string::npos);
}

TEST_F(OctreeFileTest, ExpectedResolutionIsChecked) {
  const auto p = saved_map();
  OctreeLoadOptions lo;
  lo.expected_resolution_m = 0.1;
  auto m = load_octree(p, {}, lo);
  ASSERT_FALSE(m);
  EXPECT_NE(m.error().find("expected 0.1"), std::string::npos) << m.error();
  lo.expected_resolution_m = 0.05;
  EXPECT_TRUE(load_octree(p, {}, lo));
}

TEST(CloudQueue, DropsAndCountsWhenTheMapperIsBehind) {
  CloudQueue q({.slots = 3, .max_points = 10});
  CloudFrame* a = q.try_acquire();
  CloudFrame* b = q.try_acquire();
  CloudFrame* c = q.try_acquire();
  ASSERT_NE(a, nullptr);
  ASSERT_NE(b, nullptr);
  ASSERT_NE(c, nullptr);
  EXPECT_EQ(q.try_acquire(), nullptr);  // all slots in use: dropped, not waited for
  EXPECT_EQ(q.dropped(), 1u);
  a->sequence = 1;
  a->count = 2;
  q.publish(a);
  b->sequence = 2;
  q.publish(b);
  CloudFrame* f = q.try_pop();
  ASSERT_NE(f, nullptr);
  EXPECT_EQ(f->sequence, 1u);
  EXPECT_EQ(f->cloud().size(), 2u);
  q.release(f);
  EXPECT_NE(q.try_acquire(), nullptr);  // the released slot is free again
  EXPECT_EQ(q.try_pop()->sequence, 2u);
  EXPECT_EQ(q.try_pop(), nullptr);
  EXPECT_EQ(q.dropped(), 1u);
}

// A producer that never waits and a slower mapper: every frame is either integrated or counted
// as dropped, and the producer is never blocked.
TEST(OctreeMapper, ThreadedHandOffCountsEveryFrame) {
  CloudQueue q({.slots = 3, .max_points = 200});
  OctreeMapperOptions mo;
  mo.keep_keyframes = false;
  OctreeMapper mapper(mo);
  constexpr int kFrames = 400;
  std::atomic<bool> done{false};
  std::thread producer([&] {
    for (int i = 0; i < kFrames; ++i) {
      CloudFrame* f = q.try_acquire();
      if (f == nullptr) continue;
      f->sequence = static_cast<std::uint64_t>(i);
      f->sensor_in_map = Eigen::Isometry3f::Identity();
      f->sensor_in_map.translation() =
          Eigen::Vector3f(0.01f * static_cast<float>(i % 50), 0.f, 0.5f);
      f->count = 100;
      for (std::uint32_t k = 0; k < f->count; ++k) {
        f->points[k] = {2.0f, -1.0f + 0.02f * static_cast<float>(k), -0.5f};
      }
      q.publish(f);
    }
    done.store(true, std::memory_order_release);
  });
  while (!done.load(std::memory_order_acquire)) {
    if (mapper.poll(q) == 0) std::this_thread::yield();
  }
  producer.join();
  while (mapper.poll(q) > 0) {
  }
  const auto& c = mapper.counters();
  EXPECT_EQ(c.frames_integrated + c.frames_dropped, static_cast<std::uint64_t>(kFrames));
  EXPECT_GT(c.frames_integrated, 0u);
  EXPECT_EQ(c.frames_rejected, 0u);
}

TEST(OctreeMapper, ExactAccountingWithoutThreads) {
  CloudQueue q({.slots = 2, .max_points = 10});
  OctreeMapper mapper;
  int produced = 0;
  for (int i = 0; i < 10; ++i) {
    ++produced;
    CloudFrame* f = q.try_acquire();
    if (f == nullptr) continue;
    f->count = 1;
    f->points[0] = {1.0f, 0.0f, 0.0f};
    f->sensor_in_map.translation() = Eigen::Vector3f(0.5f * static_cast<float>(i), 0, 0.5f);
    q.publish(f);
    if (i % 3 == 0) mapper.poll(q);  // the mapper keeps up with one frame in three
  }
  while (mapper.poll(q) > 0) {
  }
  EXPECT_EQ(mapper.counters().frames_integrated + mapper.counters().frames_dropped,
            static_cast<std::uint64_t>(produced));
  EXPECT_GT(mapper.counters().frames_dropped, 0u);
}

TEST(OctreeMapper, RebuildFromKeyframesAtCorrectedPoses) {
  OctreeMapperOptions mo;
  mo.keyframe_min_translation_m = 0.15;
  OctreeMapper mapper(mo);
  CloudQueue q({.slots = 2, .max_points = 160 * 120});
  for (int i = 0; i < 6; ++i) {
    const auto fr = frame_at(2.0 + 0.1 * i, 4.0, 0.0, static_cast<std::uint64_t>(i));
    CloudFrame* f = q.try_acquire();
    ASSERT_NE(f, nullptr);
    std::copy(fr.points.begin(), fr.points.end(), f->points.begin());
    f->count = static_cast<std::uint32_t>(fr.points.size());
    f->sensor_in_map = fr.sensor_in_map;
    f->sequence = static_cast<std::uint64_t>(i);
    q.publish(f);
    mapper.poll(q);
  }
  EXPECT_EQ(mapper.counters().frames_integrated, 6u);
  EXPECT_EQ(mapper.keyframes().size(), 3u);  // 0.15 m apart at least: at 2.0, 2.2, 2.4
  // The wall's face at x = 5 is occupied; after a "loop closure" shifting every pose by 1 m in
  // y the wall's voxels move with it.
  const auto occupied = [&](double x, double y, double z) {
    const auto* n = mapper.map().tree().search(x, y, z);
    return n != nullptr && mapper.map().tree().isNodeOccupied(n);
  };
  ASSERT_TRUE(occupied(5.025, 4.0, 0.6));
  const Eigen::Isometry3f first = mapper.keyframes()[0].sensor_in_map;
  const std::size_t n = mapper.rebuild([](const Keyframe& k) {
    Eigen::Isometry3f p = k.sensor_in_map;
    p.pretranslate(Eigen::Vector3f(0.0f, 1.0f, 0.0f));
    return std::optional<Eigen::Isometry3f>(p);
  });
  EXPECT_EQ(n, 3u);
  EXPECT_TRUE(occupied(5.025, 5.0, 0.6));
  EXPECT_FALSE(occupied(5.025, 3.0, 0.6));  // was wall, now outside the moved views
  EXPECT_FLOAT_EQ(mapper.keyframes()[0].sensor_in_map.translation().y(),
                  first.translation().y() + 1.0f);
}

}  // namespace
}  // namespace incline::maps
