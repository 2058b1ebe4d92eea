#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>

#include <gtest/gtest.h>

#include "maps/carmen/carmen_log.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

std::string shared_dir() {
  const char* env = std::getenv("INCLINE_SHARED_DIR");
  return env != nullptr ? env : INCLINE_SHARED_DIR;
}

class CarmenTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("incline_carmen_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string write(const std::string& name, const std::string& text) const {
    const auto p = (dir_ / name).string();
    std::ofstream(p) << text;
    return p;
  }
  fs::path dir_;
};

TEST_F(CarmenTest, ParsesFlaserWithPosesAndAngles) {
  const auto p = write("a.log",
                       "# comment\nPARAM robot_x 1\n"
                       "FLASER 3 1.0 2.0 3.5 0.1 0.2 0.3 1.1 1.2 1.3 100.5 host 100.6\n"
                       "ODOM 1 2 3 0 0 0 101 host 101\n");
  auto log = read_carmen_log(p);
  ASSERT_TRUE(log) << log.error();
  ASSERT_EQ(log->scans.size(), 1u);
  const auto& s = log->scans[0];
  EXPECT_EQ(s.ranges_m, (std::vector<float>{1.0f, 2.0f, 3.5f}));
  EXPECT_DOUBLE_EQ(s.pose.x_m, 0.1);
  EXPECT_DOUBLE_EQ(s.odom.yaw_rad, 1.3);
  EXPECT_DOUBLE_EQ(s.timestamp_s, 100.5);
  EXPECT_EQ(s.line, 3);
  EXPECT_NEAR(s.angle_min_rad, -std::numbers::pi / 2, 1e-6);
  EXPECT_NEAR(s.angle_increment_rad, std::numbers::pi / 2, 1e-6);  // 3 beams span 180°
  EXPECT_EQ(log->odom_lines, 1);
}

TEST_F(CarmenTest, FlaserResolutionFollowsCarmenForStandardCounts) {
  std::string line = "FLASER 180";
  for (int i = 0; i < 180; ++i) line += " 1";
  line += " 0 0 0 0 0 0 5 h 5\n";
  auto log = read_carmen_log(write("b.log", line));
  ASSERT_TRUE(log) << log.error();
  EXPECT_NEAR(log->scans[0].angle_increment_rad, std::numbers::pi / 180, 1e-7);
}

TEST_F(CarmenTest, ParsesRobotLaser1) {
  const auto p = write("r.log",
                       "ROBOTLASER1 0 -1.5 3.0 1.0 30 0.01 0 4 1 2 3 4 0 "
                       "5 6 0.5 7 8 0.6 0 0 0 0 0 42.25 host 42.3\n");
  auto log = read_carmen_log(p);
  ASSERT_TRUE(log) << log.error();
  const auto& s = log->scans.at(0);
  EXPECT_EQ(s.ranges_m.size(), 4u);
  EXPECT_FLOAT_EQ(s.angle_min_rad, -1.5f);
  EXPECT_FLOAT_EQ(s.max_range_m, 30.0f);
  EXPECT_DOUBLE_EQ(s.pose.x_m, 5.0);
  EXPECT_DOUBLE_EQ(s.odom.yaw_rad, 0.6);
  EXPECT_DOUBLE_EQ(s.timestamp_s, 42.25);
}

TEST_F(CarmenTest, MalformedLinesAreSkippedWithTheirLineNumbers) {
  const auto p = write("m.log",
                       "FLASER 2 1 1 0 0 0 0 0 0 1 h 1\n"
                       "FLASER 5 1 1\n"
                       "FLASER 2 1 x 0 0 0 0 0 0 2 h 2\n"
                       "FLASER -3\n"
                       "FLASER 2 1 1 0 0 0 0 0 0 3 h 3\n");
  auto log = read_carmen_log(p);
  ASSERT_TRUE(log) << log.error();
  EXPECT_EQ(log->scans.size(), 2u);
  EXPECT_EQ(log->skipped_lines, 3);
  ASSERT_EQ(log->warnings.size(), 3u);
  EXPECT_NE(log->warnings[0].find("m.log:2:"), std::string::npos);
  EXPECT_NE(log->warnings[1].find("m.log:3:"), std::string::npos);
}

TEST_F(CarmenTest, EmptyOrLaserlessLogsAreErrors) {
  auto e = read_carmen_log(write("e.log", "# only a comment\n\n"));
  ASSERT_FALSE(e);
  EXPECT_NE(e.error().find("empty"), std::string::npos);
  auto n = read_carmen_log(write("n.log", "ODOM 1 2 3 0 0 0 1 h 1\n"));
  ASSERT_FALSE(n);
  EXPECT_NE(n.error().find("no laser"), std::string::npos);
  EXPECT_FALSE(read_carmen_log((dir_ / "absent.log").string()));
}

TEST_F(CarmenTest, TrajectoryRoundTrip) {
  const std::vector<TrajectoryPoint> pts{{1.5, {1, 2, 0.5}}, {2.5, {-1, 0.25, -3}}};
  const auto p = (dir_ / "t.txt").string();
  ASSERT_TRUE(write_trajectory(p, pts));
  auto back = read_trajectory(p);
  ASSERT_TRUE(back) << back.error();
  ASSERT_EQ(back->size(), 2u);
  EXPECT_NEAR((*back)[1].pose.yaw_rad, -3.0, 1e-6);
  auto bad = read_trajectory(write("bad.txt", "1 2 3 4\n1 2 x 4\n"));
  ASSERT_FALSE(bad);
  EXPECT_NE(bad.error().find(":2:"), std::string::npos);
}

TEST(CarmenSharedData, ReadsTheIntelLog) {
  const auto path = shared_dir() + "/data/carmen/intel-odom.log";
  if (!fs::exists(path)) GTEST_SKIP() << "no shared data at " << path;
  auto log = read_carmen_log(path);
  ASSERT_TRUE(log) << log.error();
  EXPECT_EQ(log->scans.size(), 910u);
  EXPECT_EQ(log->skipped_lines, 0);
  EXPECT_EQ(log->scans[0].ranges_m.size(), 180u);
}

}  // namespace
}  // namespace incline::maps
