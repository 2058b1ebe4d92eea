// The Kümmerle relation metric (maps/slam2d/relation_metric.h): by hand on small cases, on
// the shared Intel data against the figures of the independent checker
// (../shared/tools/relations_metric.py), and its power to reject a corrupted trajectory.

#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <random>

#include <gtest/gtest.h>

#include "maps/carmen/carmen_log.h"
#include "maps/slam2d/relation_metric.h"

namespace incline::maps::slam2d {
namespace {

namespace fs = std::filesystem;
using core::Pose2D;

std::string shared_dir() {
  const char* env = std::getenv("INCLINE_SHARED_DIR");
  return env != nullptr ? env : INCLINE_SHARED_DIR;
}

std::vector<TrajectoryPoint> line_trajectory(int n) {
  std::vector<TrajectoryPoint> t;
  for (int i = 0; i < n; ++i) {
    t.push_back({100.0 + i, {0.5 * i, 0.1 * i, 0.05 * i}});
  }
  return t;
}

TEST(RelationMetric, ConsistentTrajectoryScoresZero) {
  const auto t = line_trajectory(20);
  DeriveRelationsOptions o;
  o.revisit_min_separation = 5;
  o.revisit_max_distance_m = 100.0;
  const auto rels = derive_relations(t, o);
  const RelationScore s = evaluate_relations(t, rels);
  EXPECT_EQ(s.matched, static_cast<int>(rels.size()));
  EXPECT_EQ(s.unmatched, 0);
  EXPECT_NEAR(s.translation_mean_m, 0.0, 1e-12);
  EXPECT_NEAR(s.rotation_mean_deg, 0.0, 1e-9);
}

TEST(RelationMetric, ErrorIsInTheReferenceFrameByHand) {
  // Pose 2 is 1 m ahead of pose 1 (which faces +y); the reference says 1 m ahead and 0.1 m to
  // the left and 2° more. Error = δ*⁻¹ ⊕ (x1⁻¹ ⊕ x2): (-0.1 rotated by -2°, ..), -2°.
  const std::vector<TrajectoryPoint> t = {{1.0, {5.0, 5.0, std::numbers::pi / 2}},
                                          {2.0, {5.0, 6.0, std::numbers::pi / 2}}};
  const double yaw = 2.0 * std::numbers::pi / 180.0;
  const std::vector<Relation> rels = {{1.0, 2.0, {1.0, 0.1, yaw}}};
  const RelationScore s = evaluate_relations(t, rels);
  ASSERT_EQ(s.matched, 1);
  // est - ref = (0, -0.1) in pose-1 axes, rotated into the reference's: length 0.1 either way.
  EXPECT_NEAR(s.translation_mean_m, 0.1, 1e-12);
  EXPECT_NEAR(s.rotation_mean_deg, 2.0, 1e-9);
  EXPECT_NEAR(s.translation_std_m, 0.0, 1e-12);
}

TEST(RelationMetric, TimestampToleranceBothSides) {
  const auto t = line_trajectory(3);
  std::vector<Relation> rels = {{100.0 + 0.9e-4, 101.0, {}}};
  EXPECT_EQ(evaluate_relations(t, rels).matched, 1);
  rels[0].t1_s = 100.0 + 1.1e-4;
  const RelationScore s = evaluate_relations(t, rels);
  EXPECT_EQ(s.matched, 0);
  EXPECT_EQ(s.unmatched, 1);
}

TEST(RelationMetric, MeanAndPopulationStd) {
  const std::vector<TrajectoryPoint> t = {
      {1.0, {}}, {2.0, {1.0, 0.0, 0.0}}, {3.0, {3.0, 0.0, 0.0}}};
  // Relations claim both steps are 1.5 m: errors 0.5 and 0.5 → mean 0.5, std 0; then 1 m and
  // 2 m claimed 0 m: errors 1, 2 → mean 1.5, std 0.5.
  EXPECT_NEAR(evaluate_relations(t, {{1, 2, {1.5, 0, 0}}, {2, 3, {1.5, 0, 0}}}).translation_std_m,
              0.0, 1e-12);
  const RelationScore s = evaluate_relations(t, {{1, 2, {}}, {2, 3, {}}});
  EXPECT_NEAR(s.translation_mean_m, 1.5, 1e-12);
  EXPECT_NEAR(s.translation_std_m, 0.5, 1e-12);
}

class RelationFileTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("incline_slam2d_metric_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& text) const {
    const auto p = (dir_ / "r.relations").string();
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
};

TEST_F(RelationFileTest, ReadsRelationsAndNamesTheBadLine) {
  auto ok = read_relations(write("# comment\n\n1.5 2.5 0.1 0.2 0 0 0 0.3\n"));
  ASSERT_TRUE(ok) << ok.error();
  ASSERT_EQ(ok->size(), 1u);
  EXPECT_DOUBLE_EQ((*ok)[0].t2_s, 2.5);
  EXPECT_DOUBLE_EQ((*ok)[0].delta.yaw_rad, 0.3);
  auto bad = read_relations(write("1 2 0 0 0 0 0 0\n1 2 0 x 0 0 0 0\n"));
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find(":2:"), std::string::npos) << bad.error();
  auto short_line = read_relations(write("1 2 0 0 0 0 0\n"));
  EXPECT_FALSE(short_line);
  EXPECT_FALSE(read_relations((dir_ / "missing").string()));
}

TEST(DeriveRelations, SequentialAndRevisits) {
  // Out and back along a line: scan i and scan 2n-1-i are at the same place.
  std::vector<TrajectoryPoint> t;
  const int n = 60;
  for (int i = 0; i < 2 * n; ++i) {
    const double x = i < n ? 0.3 * i : 0.3 * (2 * n - 1 - i);
    t.push_back({static_cast<double>(i), {x, 0.0, i < n ? 0.0 : std::numbers::pi}});
  }
  DeriveRelationsOptions o;
  o.revisit_min_separation = 50;
  o.revisit_max_distance_m = 0.2;
  o.revisit_max_count = 10;
  const auto rels = derive_relations(t, o);
  int revisits = 0;
  for (const auto& r : rels) {
    if (r.t2_s - r.t1_s >= 50) {
      ++revisits;
      EXPECT_LT(std::hypot(r.delta.x_m, r.delta.y_m), 0.2 + 1e-9);
    }
  }
  EXPECT_EQ(static_cast<int>(rels.size()) - revisits, 2 * n - 1);
  EXPECT_EQ(revisits, 10);
}

// ---------------------------------------------------------------- real data

class IntelMetricTest : public ::testing::Test {
 protected:
  void SetUp() override {
    const std::string dir = shared_dir() + "/data/carmen/";
    if (!fs::exists(dir + "intel.relations")) GTEST_SKIP() << "no shared data at " << dir;
    auto rel = read_relations(dir + "intel.relations");
    ASSERT_TRUE(rel) << rel.error();
    relations_ = *rel;
    for (const char* name : {"intel-corrected.log", "intel-odom.log"}) {
      auto log = read_carmen_log(dir + name);
      ASSERT_TRUE(log) << log.error();
      std::vector<TrajectoryPoint> t;
      for (const auto& s : log->scans) t.push_back({s.timestamp_s, s.pose});
      (std::string(name) == "intel-odom.log" ? odometry_ : reference_) = t;
    }
  }
  std::vector<Relation> relations_;
  std::vector<TrajectoryPoint> reference_;
  std::vector<TrajectoryPoint> odometry_;
};

TEST_F(IntelMetricTest, MatchesTheIndependentChecker) {
  // ../shared/data/README.md (relations_metric.py): reference 0.0363 ± 0.0266 m,
  // 0.417 ± 0.457°; raw odometry 3.31 ± 7.38 m, 17.2 ± 34.7°; 90 relations join.
  const RelationScore ref = evaluate_relations(reference_, relations_);
  EXPECT_EQ(ref.matched, 90);
  EXPECT_NEAR(ref.translation_mean_m, 0.0363, 5e-5);
  EXPECT_NEAR(ref.translation_std_m, 0.0266, 5e-5);
  EXPECT_NEAR(ref.rotation_mean_deg, 0.417, 5e-4);
  EXPECT_NEAR(ref.rotation_std_deg, 0.457, 5e-4);
  const RelationScore odo = evaluate_relations(odometry_, relations_);
  EXPECT_EQ(odo.matched, 90);
  EXPECT_NEAR(odo.translation_mean_m, 3.31, 5e-3);
  EXPECT_NEAR(odo.translation_std_m, 7.38, 5e-3);
  EXPECT_NEAR(odo.rotation_mean_deg, 17.2, 0.05);
}

TEST_F(IntelMetricTest, RejectsACorruptedTrajectory) {
  // A small, plausible-looking corruption of the reference: 1° of extra heading on every
  // tenth scan, carried into everything after it (a bad scan match repeated). The error
  // grows far beyond the goal and beyond the reference's own score.
  std::vector<TrajectoryPoint> bent = reference_;
  for (std::size_t i = 1; i < bent.size(); ++i) {
    Pose2D step = core::between(reference_[i - 1].pose, reference_[i].pose);
    if (i % 10 == 0) step.yaw_rad += std::numbers::pi / 180.0;
    bent[i].pose = core::compose(bent[i - 1].pose, step);
  }
  const RelationScore ref = evaluate_relations(reference_, relations_);
  const RelationScore s = evaluate_relations(bent, relations_);
  EXPECT_GT(s.translation_mean_m, 0.030);
  EXPECT_GT(s.translation_mean_m, 2.0 * ref.translation_mean_m);
  // Noise of 3 cm on every pose (a jittery estimate) is also caught.
  std::mt19937 rng(1);
  std::normal_distribution<double> n(0.0, 0.03);
  std::vector<TrajectoryPoint> noisy = reference_;
  for (auto& p : noisy) {
    p.pose.x_m += n(rng);
    p.pose.y_m += n(rng);
  }
  EXPECT_GT(evaluate_relations(noisy, relations_).translation_mean_m, 0.030);
}

}  // namespace
}  // namespace incline::maps::slam2d
