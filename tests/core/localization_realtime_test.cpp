// Proves the "real-time safe" claims of core/localization: after init, every call the control
// thread makes (update while tracking, resampling, global localization, the lost state's
// random particles, set_pose, map swap, pose queries, the tilted update) performs no heap
// allocation, counted by rt/alloc_guard.h (this binary links incline_rt_alloc_hook).

#include <memory>
#include <numbers>

#include <gtest/gtest.h>

#include "core/localization/amcl.h"
#include "rt/alloc_guard.h"

#include "tests/core/localization_test_util.h"

namespace incline::core {
namespace {

using rt::allocations_in;

// A namespace-scope sink: clang at -O2 elides an allocation whose pointer never escapes
// (allowed since C++14), and the counter would then see nothing.
std::unique_ptr<int> g_sink;

TEST(LocalizationRealTime, TheCounterSeesAllocations) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  EXPECT_GE(allocations_in([] { g_sink = std::make_unique<int>(3); }), 1u);
  g_sink.reset();
}

TEST(LocalizationRealTime, FilterUpdatesDoNotAllocate) {
  const auto map = testing::make_room();
  AmclOptions o;
  o.min_particles = 300;
  o.max_particles = 3000;
  o.update_min_d_m = 0.05;
  o.recovery_alpha_slow = 0.001;  // exercise the augmented-MCL path as well
  o.recovery_alpha_fast = 0.1;
  auto amcl = std::make_unique<Amcl>();
  ASSERT_TRUE(amcl->init(map, o).ok());
  LikelihoodField spare;
  ASSERT_TRUE(spare.build(map, amcl->field().options()).ok());
  // Scans precomputed outside the measured region (the simulator allocates nothing either,
  // but it is test code).
  Rng rng(1);
  std::vector<LaserScan> scans(60);
  std::vector<Pose2D> truth;
  for (int i = 0; i < 60; ++i) {
    truth.push_back({2.0 + 0.08 * i, 3.0 + 0.02 * i, 0.1});
    testing::simulate_scan(map, truth.back(), scans[static_cast<std::size_t>(i)], rng);
  }
  std::uint64_t allocs = 0;
  allocs += allocations_in(
      [&] { amcl->set_pose(truth[0], Eigen::Vector3d(0.01, 0.01, 0.003).asDiagonal()); });
  Pose2D sink{};
  for (int i = 0; i < 60; ++i) {
    const auto& t = truth[static_cast<std::size_t>(i)];
    allocs += allocations_in([&] {
      const auto r = amcl->update(t, scans[static_cast<std::size_t>(i)], i % 5 == 0);
      sink = amcl->pose_at(t);
      sink = compose(sink, amcl->map_to_odom());
      (void)r;
    });
    if (i == 20) allocs += allocations_in([&] { amcl->global_localization(); });
    if (i == 40) allocs += allocations_in([&] { amcl->swap_field(spare); });
  }
  // A kidnap: the scans of one place with the odometry of another, until kLost injects.
  const Pose2D far{8.0, 2.0, 2.0};
  testing::simulate_scan(map, far, scans[0], rng);
  for (int i = 0; i < 10; ++i) {
    allocs += allocations_in([&] { amcl->update({0.1 * i, 0.0, 0.0}, scans[0], true); });
  }
  // The tilted update (on the ramp: levelled beams, ground hits dropped).
  for (int i = 0; i < 10; ++i) {
    allocs += allocations_in([&] {
      const auto r = amcl->update({0.1 * i, 0.0, 0.0}, scans[1], -0.08, 0.02, true);
      (void)r;
    });
  }
  EXPECT_EQ(allocs, 0u);
  EXPECT_TRUE(std::isfinite(sink.x_m));
}

}  // namespace
}  // namespace incline::core
