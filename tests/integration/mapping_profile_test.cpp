// `incline profile --load mapping` underneath: the real control loop in mapping mode in real
// time against the loopback café while the map/plan thread runs SLAM, the octree and the
// traversable map. Real time, so short runs; the figures that matter are in docs/benchmarks.md.

#include "core/controller/mapping_profile.h"

#include <string>

#include <gtest/gtest.h>

#include "drivers/sim/task.h"
#include "rt/alloc_guard.h"

namespace incline::core::controller {
namespace {

const std::string kTour = std::string(INCLINE_SOURCE_DIR) + "/config/tasks/mapping_tour.yaml";

MappingProfileOptions short_run() {
  MappingProfileOptions o;
  o.seconds = 2.0;
  o.fifo_priority = 0;  // no real-time privileges needed to run the test
  o.traverse_every_s = 0.5;
  return o;
}

TEST(MappingProfile, RealStagesRunWhileTheMapperMaps) {
  auto tour = drivers::sim::load_task(kTour);
  ASSERT_TRUE(tour) << tour.error();
  std::uint64_t cycles = 0;
  std::uint64_t allocs = 0;
  bool has_drivers_stage = false;
  auto r = run_mapping_profile(
      *tour, short_run(), [&](const rt::Executive& exec, const MappingProfileResult&) {
        cycles = exec.cycles();
        allocs = exec.heap_allocs_after_init();
        for (std::size_t i = 0; i < exec.stage_count(); ++i) {
          if (exec.stage(i).name == "drivers" && exec.stage(i).runs == exec.cycles()) {
            has_drivers_stage = true;
          }
        }
      });
  ASSERT_TRUE(r) << r.error();
  EXPECT_EQ(cycles, 200U);
  EXPECT_TRUE(has_drivers_stage);
  EXPECT_TRUE(rt::AllocCounter::hook_installed());
  EXPECT_EQ(allocs, 0U);
  // The mapper did its work on the data the real drivers delivered: 40 Hz scans, 30 Hz clouds.
  EXPECT_GT(r->scans, 40U);
  EXPECT_GT(r->slam_nodes, 0);
  EXPECT_GT(r->clouds_inserted, 0U);
  EXPECT_GE(r->traverse_builds, 1);
  EXPECT_GT(r->elapsed_s, 1.9);
}

TEST(MappingProfile, RejectsATaskWithoutAMappingSectionAndBadOptions) {
  auto tour = drivers::sim::load_task(kTour);
  ASSERT_TRUE(tour) << tour.error();
  auto no_route = *tour;
  no_route.mapping.reset();
  const auto r = run_mapping_profile(no_route, short_run(), nullptr);
  ASSERT_FALSE(r);
  EXPECT_NE(r.error().find("no mapping section"), std::string::npos) << r.error();
  auto o = short_run();
  o.seconds = 0.0;
  const auto r2 = run_mapping_profile(*tour, o, nullptr);
  ASSERT_FALSE(r2);
  EXPECT_NE(r2.error().find("seconds"), std::string::npos) << r2.error();
}

}  // namespace
}  // namespace incline::core::controller
