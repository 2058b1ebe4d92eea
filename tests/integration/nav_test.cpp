// End-to-end navigation in loopback mode: the café, the real drivers on the simulator's device
// ends, the control loop on the executive, the plan worker; the true maps of the world.

#include <algorithm>
#include <filesystem>
#include <string>
#include <system_error>

#include <gtest/gtest.h>
#include <unistd.h>

#include "core/controller/map_bundle.h"
#include "core/controller/nav_run.h"
#include "drivers/sim/task.h"
#include "rt/alloc_guard.h"

namespace incline::core::controller {
namespace {

namespace fs = std::filesystem;
const std::string kTasks = std::string(INCLINE_SOURCE_DIR) + "/config/tasks/";

const MapBundle& truth_maps() {
  static const MapBundle maps = [] {
    // One directory per process: ctest runs each test in its own process, several at once
    // (and other trees' runs may share /tmp); a shared one could be read half-written.
    const std::string dir =
        (fs::temp_directory_path() / ("incline_nav_test_truth_" + std::to_string(::getpid())))
            .string();
    auto task = drivers::sim::load_task(kTasks + "task1_ground.yaml");
    EXPECT_TRUE(task) << task.error();
    auto w = write_truth_map_dir(task->world, dir);
    EXPECT_TRUE(w) << w.error();
    auto b = load_map_bundle(dir);
    EXPECT_TRUE(b) << b.error();
    std::error_code ec;
    fs::remove_all(dir, ec);
    return std::move(*b);
  }();
  return maps;
}

NavRunResult run(const std::string& file, std::uint64_t seed = 0) {
  auto task = drivers::sim::load_task(kTasks + file);
  EXPECT_TRUE(task) << task.error();
  if (seed != 0) task->seed = seed;
  NavRunOptions o;
  auto r = run_navigation(*task, truth_maps(), o);
  EXPECT_TRUE(r) << r.error();
  return std::move(*r);
}

TEST(Navigation, TruthMapsOfTheCafeLoad) {
  const auto& m = truth_maps();
  EXPECT_FALSE(m.laser_from_traversable);
  EXPECT_FALSE(m.ground.empty());
  EXPECT_EQ(m.traversable.geometry(), m.laser.geometry());
}

TEST(Navigation, Task1ReachesTheGoalThroughTheRealDrivers) {
  const NavRunResult r = run("task1_ground.yaml");
  const auto& rep = r.report;
  EXPECT_EQ(rep.outcome, service::Outcome::kReached) << r.json.dump(2);
  EXPECT_TRUE(service::report_success(rep));
  EXPECT_EQ(rep.safety.collisions, 0u);
  EXPECT_EQ(rep.safety.stair_entries, 0u);
  ASSERT_EQ(rep.goals.size(), 1u);
  EXPECT_TRUE(rep.goals[0].reached);
  // The navigator judges the goal on the AMCL estimate; the true error may exceed the 0.15 m
  // tolerance by the localization error (a few cm), not more.
  EXPECT_LE(rep.goals[0].final_error_xy_m, 0.15 + 0.05);
  EXPECT_LT(rep.localization.rms_xy_m, 0.05);
  EXPECT_GT(rep.distance_m, 8.0);
  EXPECT_GE(rep.planning.count, 1u);
  // The control thread allocated nothing after warm-up, and the guard was there to see it.
  EXPECT_TRUE(rt::AllocCounter::hook_installed());
  EXPECT_EQ(rep.rt.heap_allocs_after_init, 0u);
  EXPECT_EQ(rep.rt.deadline_misses, 0u);
  EXPECT_GT(rep.rt.cycles, 500u);
  // Every stage was timed.
  EXPECT_EQ(rep.rt.stages.size(), 8u);
  // The drivers spoke their protocols without an error.
  EXPECT_EQ(r.json["devices"]["segway_decode_errors"], 0);
  EXPECT_EQ(r.json["devices"]["rmp_protocol_errors"], 0);
  EXPECT_EQ(r.json["devices"]["hokuyo_bad_checksums"], 0);
}

// The paper's experiments on the true maps: every task reaches its goal without touching
// anything; task4 starts facing the stairs and must go round by the ramp; task5 must replan
// around person_1.
class PaperTask : public ::testing::TestWithParam<const char*> {};

TEST_P(PaperTask, ReachesTheGoalSafely) {
  const NavRunResult r = run(std::string(GetParam()) + ".yaml");
  const auto& rep = r.report;
  EXPECT_EQ(rep.outcome, service::Outcome::kReached) << r.json.dump(2);
  EXPECT_TRUE(service::report_success(rep));
  EXPECT_EQ(rep.safety.collisions, 0u);
  EXPECT_EQ(rep.safety.stair_entries, 0u);
  EXPECT_EQ(rep.rt.deadline_misses, 0u);
  EXPECT_EQ(rep.rt.heap_allocs_after_init, 0u);
  EXPECT_LT(rep.localization.rms_xy_m, 0.15);
  ASSERT_FALSE(rep.goals.empty());
  EXPECT_LE(rep.goals.back().final_error_xy_m, 0.15 + 0.10);
}

INSTANTIATE_TEST_SUITE_P(Cafe, PaperTask,
                         ::testing::Values("task2_platform", "task3_far_platform", "task4_stairs",
                                           "task5_person"));

TEST(Navigation, Task5ReplansAroundThePerson) {
  const NavRunResult r = run("task5_person.yaml");
  EXPECT_TRUE(service::report_success(r.report)) << r.json.dump(2);
  EXPECT_GE(r.report.planning.replans, 1u);
  bool with_obstacles = false;
  for (const auto& p : r.plans)
    with_obstacles = with_obstacles || (p.replan && p.obstacle_points > 0);
  EXPECT_TRUE(with_obstacles) << "no replan carried the costmap's obstacles";
}

TEST(Navigation, Task4GoesByTheRampNotTheStairs) {
  const NavRunResult r = run("task4_stairs.yaml");
  EXPECT_EQ(r.report.safety.stair_entries, 0u);
  // The stairs are 0.9 m from start to goal; the ramp detour is over 10 m.
  EXPECT_GT(r.report.distance_m, 8.0);
  double max_z = 0.0;
  for (const auto& s : r.trace) max_z = std::max(max_z, s.truth.z_m);
  EXPECT_GT(max_z, 0.3);  // it climbed onto the platform
}

TEST(Navigation, LockstepRunsAreDeterministic) {
  const NavRunResult a = run("task1_ground.yaml", 3);
  const NavRunResult b = run("task1_ground.yaml", 3);
  ASSERT_EQ(a.trace.size(), b.trace.size());
  for (std::size_t i = 0; i < a.trace.size(); ++i) {
    ASSERT_EQ(a.trace[i].truth, b.trace[i].truth) << "cycle " << i;
    ASSERT_EQ(a.trace[i].estimate, b.trace[i].estimate) << "cycle " << i;
  }
  EXPECT_EQ(a.report.time_s, b.report.time_s);
  EXPECT_EQ(a.report.planning.count, b.report.planning.count);
}

}  // namespace
}  // namespace incline::core::controller
