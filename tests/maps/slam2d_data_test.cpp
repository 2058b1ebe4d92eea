// 2D SLAM on the shared real logs (../shared/data/carmen): the Intel accuracy goal of issue 6
// scored with the relation metric, a deliberately wrong closure injected into the finished
// Intel graph, and CSAIL against relations derived from its published solution.

#include <cmath>
#include <cstdlib>
#include <filesystem>

#include <gtest/gtest.h>

#include "maps/carmen/carmen_log.h"
#include "maps/slam2d/offline_slam.h"
#include "maps/slam2d/relation_metric.h"
#include "maps/slam2d/slam2d.h"

namespace incline::maps::slam2d {
namespace {

namespace fs = std::filesystem;

std::string carmen_dir() {
  const char* env = std::getenv("INCLINE_SHARED_DIR");
  return std::string(env != nullptr ? env : INCLINE_SHARED_DIR) + "/data/carmen/";
}

std::vector<TrajectoryPoint> trajectory_of(const Slam2D& slam, const CarmenLog& log) {
  std::vector<TrajectoryPoint> t;
  for (int i = 0; i < slam.scan_count(); ++i) {
    t.push_back({log.scans[static_cast<std::size_t>(i)].timestamp_s, slam.scan_pose(i)});
  }
  return t;
}

TEST(Slam2DData, IntelMeetsTheAccuracyGoalAndSurvivesAWrongClosure) {
  const std::string dir = carmen_dir();
  if (!fs::exists(dir + "intel-odom.log")) GTEST_SKIP() << "no shared data at " << dir;
  auto log = read_carmen_log(dir + "intel-odom.log");
  ASSERT_TRUE(log) << log.error();
  auto rel = read_relations(dir + "intel.relations");
  ASSERT_TRUE(rel) << rel.error();

  Slam2D slam{Slam2DOptions{}};
  for (const auto& cs : log->scans) {
    auto scan = to_laser_scan(cs);
    ASSERT_TRUE(scan) << scan.error();
    ASSERT_GE(slam.add_scan(*scan, cs.odom).scan_index, 0);
  }
  ASSERT_EQ(slam.scan_count(), 910);
  const auto traj = trajectory_of(slam, *log);
  const RelationScore s = evaluate_relations(traj, *rel);
  EXPECT_EQ(s.matched, 90);
  // Issue 6: ≤ 0.030 m (published reference 0.0363 m, Graph Mapping 0.031 m); and no worse
  // in rotation than the reference's 0.417°.
  EXPECT_LE(s.translation_mean_m, 0.030);
  EXPECT_LE(s.rotation_mean_deg, 0.417);
  RecordProperty("translation_mean_m", std::to_string(s.translation_mean_m));
  RecordProperty("rotation_mean_deg", std::to_string(s.rotation_mean_deg));
  EXPECT_GT(slam.statistics().loops_accepted, 100);

  // Claim that two nodes far apart in the finished map are 0.5 m apart, with a confident
  // covariance: the kind of closure a repetitive building can produce.
  const int a = 100;
  const int b = slam.node_count() - 100;
  ASSERT_GT(std::hypot(slam.node(a).pose.x_m - slam.node(b).pose.x_m,
                       slam.node(a).pose.y_m - slam.node(b).pose.y_m),
            2.0);
  Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
  cov(0, 0) = cov(1, 1) = 0.02 * 0.02;
  cov(2, 2) = 0.01 * 0.01;
  const LoopDecision d = slam.add_loop_closure(a, b, {0.5, 0.0, 0.0}, cov);
  EXPECT_NE(d, LoopDecision::kAccepted) << to_string(d);
  const RelationScore after = evaluate_relations(trajectory_of(slam, *log), *rel);
  EXPECT_DOUBLE_EQ(after.translation_mean_m, s.translation_mean_m);

  // A subtler one: the true relative pose of two nodes 30 cm off. Still refused.
  const int c = slam.node_count() / 2;
  core::Pose2D near = core::between(slam.node(c).pose, slam.node(c + 3).pose);
  near.y_m += 0.3;
  EXPECT_NE(slam.add_loop_closure(c, c + 3, near, cov), LoopDecision::kAccepted);
  const RelationScore after2 = evaluate_relations(trajectory_of(slam, *log), *rel);
  EXPECT_LE(after2.translation_mean_m, 0.030);
}

TEST(Slam2DData, CsailAgreesWithItsPublishedSolution) {
  const std::string dir = carmen_dir();
  if (!fs::exists(dir + "csail-odom.log")) GTEST_SKIP() << "no shared data at " << dir;
  auto log = read_carmen_log(dir + "csail-odom.log");
  ASSERT_TRUE(log) << log.error();
  auto ref = read_carmen_log(dir + "csail-corrected.log");
  ASSERT_TRUE(ref) << ref.error();
  std::vector<TrajectoryPoint> reference;
  for (const auto& s : ref->scans) reference.push_back({s.timestamp_s, s.pose});
  const auto relations = derive_relations(reference);
  const OfflineResult r = run_slam(*log, Slam2DOptions{});
  ASSERT_EQ(r.trajectory.size(), 406u);
  const RelationScore s = evaluate_relations(r.trajectory, relations);
  EXPECT_EQ(s.matched, static_cast<int>(relations.size()));
  // Agreement with another SLAM solution, not accuracy: a guard against regressions (the
  // figure measured when this was written is recorded in docs/benchmarks.md).
  EXPECT_LT(s.translation_mean_m, 0.06);
  EXPECT_LT(s.rotation_mean_deg, 1.5);
  // The raw odometry is metres off.
  std::vector<TrajectoryPoint> odom;
  for (const auto& cs : log->scans) odom.push_back({cs.timestamp_s, cs.odom});
  EXPECT_GT(evaluate_relations(odom, relations).translation_mean_m, 1.0);
}

}  // namespace
}  // namespace incline::maps::slam2d
