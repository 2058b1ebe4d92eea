// `incline slam` as a user runs it (../shared/spec/cli.md): exit codes, warnings that name the
// line, the trajectory and map files, --known-poses and --json.

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <numbers>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "maps/carmen/carmen_log.h"
#include "maps/grid/map_io.h"

#include "tests/common/cli_run.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

using incline::testing::CliRun;
using incline::testing::slurp;

class SlamCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("incline_slam_cli_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  std::string write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name)) << text;
    return path(name);
  }
  CliRun run(const std::string& args) const {
    return incline::testing::run_cli(std::string(INCLINE_BINARY) + " slam " + args, dir_);
  }
  // A log of a robot standing in a square room 4 m wide, turning on the spot.
  std::string room_log(int scans, const std::string& extra_lines = "") const {
    std::ostringstream s;
    s << "# synthetic\n" << extra_lines;
    for (int k = 0; k < scans; ++k) {
      const double yaw = 0.05 * k;
      s << "FLASER 180";
      for (int i = 0; i < 180; ++i) {
        const double a = yaw - std::numbers::pi / 2 + i * std::numbers::pi / 180.0;
        const double c = std::abs(std::cos(a));
        const double d = std::abs(std::sin(a));
        s << ' ' << 2.0 / std::max(c, d);
      }
      s << " 0 0 " << yaw << " 0 0 " << yaw << ' ' << 100.0 + k << " host " << 100.0 + k << '\n';
    }
    return s.str();
  }
  fs::path dir_;
};

TEST_F(SlamCliTest, HelpExitsZero) {
  const CliRun r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--known-poses"), std::string::npos);
}

TEST_F(SlamCliTest, WritesTrajectoryMapAndJson) {
  const std::string log = write("room.log", room_log(12));
  const CliRun r = run(log + " --out " + path("t.txt") + " --map " + path("m.yaml") + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);  // exactly one JSON object on stdout
  EXPECT_EQ(j["scans"], 12);
  EXPECT_EQ(j["mode"], "slam");
  EXPECT_TRUE(j.contains("scan_cpu_ms_p99"));
  auto traj = read_trajectory(path("t.txt"));
  ASSERT_TRUE(traj) << traj.error();
  ASSERT_EQ(traj->size(), 12u);
  EXPECT_DOUBLE_EQ((*traj)[3].timestamp_s, 103.0);
  EXPECT_NEAR((*traj)[11].pose.yaw_rad, 0.55, 0.01);  // the room pins the heading
  auto map = load_map(path("m.yaml"));
  ASSERT_TRUE(map) << map.error();
  EXPECT_TRUE(map->is_occupied(map->geometry().world_to_cell(2.02, 0.3)));
  EXPECT_TRUE(map->is_free(map->geometry().world_to_cell(0.5, 0.5)));
}

TEST_F(SlamCliTest, KnownPosesUsesTheLogPoses) {
  const std::string log = write("room.log", room_log(5));
  const CliRun r = run(log + " --out " + path("t.txt") + " --known-poses");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_TRUE(r.out.empty());  // human text goes to stderr
  auto traj = read_trajectory(path("t.txt"));
  ASSERT_TRUE(traj);
  ASSERT_EQ(traj->size(), 5u);
  EXPECT_DOUBLE_EQ((*traj)[4].pose.yaw_rad, 0.2);
}

TEST_F(SlamCliTest, MalformedLinesAreSkippedWithTheirLineNumbers) {
  const std::string bad = "FLASER 3 1 2\nFLASER x\n";  // lines 2 and 3
  const std::string log = write("room.log", room_log(4, bad));
  const CliRun r = run(log + " --out " + path("t.txt"));
  ASSERT_EQ(r.exit_code, 0) << r.err;
  EXPECT_NE(r.err.find("room.log:2:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("room.log:3:"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("2 malformed lines skipped"), std::string::npos) << r.err;
  auto traj = read_trajectory(path("t.txt"));
  ASSERT_TRUE(traj);
  EXPECT_EQ(traj->size(), 4u);
}

TEST_F(SlamCliTest, EmptyLogAndLogWithoutLaserExitTwo) {
  const CliRun empty = run(write("empty.log", "") + " --out " + path("t.txt"));
  EXPECT_EQ(empty.exit_code, 2);
  EXPECT_NE(empty.err.find("empty.log"), std::string::npos) << empty.err;
  const CliRun odom =
      run(write("odom.log", "ODOM 0 0 0 0 0 0 1 h 1\n") + " --out " + path("t.txt"));
  EXPECT_EQ(odom.exit_code, 2);
  EXPECT_NE(odom.err.find("no laser lines"), std::string::npos) << odom.err;
  // Only malformed laser lines: the reason names the first of them.
  const CliRun bad = run(write("bad.log", "# header\nFLASER 3 1 2\n") + " --out " + path("t.txt"));
  EXPECT_EQ(bad.exit_code, 2);
  EXPECT_NE(bad.err.find("bad.log:2:"), std::string::npos) << bad.err;
  EXPECT_FALSE(fs::exists(path("t.txt")));
}

TEST_F(SlamCliTest, BadArgumentsExitTwo) {
  const std::string log = write("room.log", room_log(2));
  EXPECT_EQ(run(log).exit_code, 2);  // --out is required
  EXPECT_EQ(run(path("missing.log") + " --out " + path("t.txt")).exit_code, 2);
  EXPECT_EQ(run(log + " --out " + path("t.txt") + " --map " + path("m.png")).exit_code, 2);
  // An output that cannot be written is a failed run.
  EXPECT_EQ(run(log + " --out " + path("no/such/dir/t.txt")).exit_code, 1);
}

}  // namespace
}  // namespace incline::maps
