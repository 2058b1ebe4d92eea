// `incline localize` as a user runs it (../shared/spec/cli.md): a synthetic CARMEN log of a
// drive through the test room, the --json summary and the trajectory file, the same answer for
// a seed, the injected odometry noise corrected, and exit 2 with a message naming the file or
// the option for every kind of bad input.

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <memory>
#include <numbers>
#include <sstream>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "core/localization/rng.h"
#include "maps/grid/map_io.h"

#include "tests/common/cli_run.h"
#include "tests/core/localization_test_util.h"

namespace incline::core {
namespace {

namespace fs = std::filesystem;

using incline::testing::CliRun;
using incline::testing::slurp;

// The drive: east along y = 1 m, north along x = 5.5 m, west along y = 4.5 m, 5 cm a scan,
// turning in place at the corners.
std::vector<Pose2D> drive() {
  std::vector<Pose2D> poses;
  const double half_pi = std::numbers::pi / 2.0;
  auto straight = [&](Pose2D from, Pose2D to) {
    const double len = std::hypot(to.x_m - from.x_m, to.y_m - from.y_m);
    const int n = static_cast<int>(len / 0.05);
    for (int i = 0; i < n; ++i) {
      const double t = static_cast<double>(i) / n;
      poses.push_back(
          {from.x_m + t * (to.x_m - from.x_m), from.y_m + t * (to.y_m - from.y_m), from.yaw_rad});
    }
  };
  auto turn = [&](Pose2D at, double to_yaw) {
    for (double a = at.yaw_rad; a < to_yaw; a += 0.2) poses.push_back({at.x_m, at.y_m, a});
  };
  straight({1.5, 1.0, 0.0}, {5.5, 1.0, 0.0});
  turn({5.5, 1.0, 0.0}, half_pi);
  straight({5.5, 1.0, half_pi}, {5.5, 4.5, half_pi});
  turn({5.5, 4.5, half_pi}, 2.0 * half_pi);
  straight({5.5, 4.5, 2.0 * half_pi}, {1.5, 4.5, 2.0 * half_pi});
  return poses;
}

class LocalizeCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("incline_localize_cli_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    const auto room = testing::make_room();
    ASSERT_TRUE(maps::save_map(room, path("room.yaml")).ok());
    // FLASER n r1..rn x y theta odom_x odom_y odom_theta ipc_timestamp host logger_timestamp,
    // 181 beams over 180°; the logged pose is the truth and the odometry equals it (the CLI
    // adds the noise).
    std::ofstream log(path("drive.log"));
    log << "# synthetic drive through the test room\n";
    Rng rng(7);
    auto scan = std::make_unique<LaserScan>();
    const auto poses = drive();
    for (std::size_t i = 0; i < poses.size(); ++i) {
      const Pose2D& p = poses[i];
      testing::simulate_scan(room, p, *scan, rng, 0.01, 181, std::numbers::pi, 30.0);
      log << "FLASER 181";
      for (int b = 0; b < 181; ++b) {
        const float r = scan->ranges_m[static_cast<std::size_t>(b)];
        log << ' ' << (std::isfinite(r) ? r : 81.91f);
      }
      const double t = 0.1 * static_cast<double>(i);
      log << ' ' << p.x_m << ' ' << p.y_m << ' ' << p.yaw_rad << ' ' << p.x_m << ' ' << p.y_m << ' '
          << p.yaw_rad << ' ' << t << " test " << t << '\n';
    }
    scans_ = static_cast<int>(poses.size());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  CliRun run(const std::string& args) const {
    return incline::testing::run_cli(std::string(INCLINE_BINARY) + " localize " + args, dir_);
  }
  std::string base_args() const {
    return path("drive.log") + " --map " + path("room.yaml") + " --out " + path("traj.txt");
  }

  fs::path dir_;
  int scans_ = 0;
};

TEST_F(LocalizeCliTest, JsonSummaryAndTrajectoryFile) {
  const auto r = run(base_args() + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);  // one object, nothing else on stdout
  EXPECT_EQ(j["scans"], scans_);
  EXPECT_GT(j["filter_updates"].get<int>(), 10);
  EXPECT_TRUE(j["odom_noise"].is_null());
  EXPECT_LT(j["rms_error_m"].get<double>(), 0.05) << r.out;
  EXPECT_LT(j["rms_error_deg"].get<double>(), 2.0) << r.out;
  EXPECT_EQ(j["lost_scans"], 0);
  for (const char* key : {"log", "map", "out", "seed", "particles", "max_error_m",
                          "converged_index", "odometry_rms_error_m", "mean_update_us"}) {
    EXPECT_TRUE(j.contains(key)) << key;
  }
  EXPECT_NE(r.err.find("RMS"), std::string::npos) << r.err;  // the human summary on stderr
  // The trajectory: one "timestamp x y theta" line per scan.
  std::ifstream traj(path("traj.txt"));
  int lines = 0;
  for (std::string line; std::getline(traj, line);) {
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    double v[4];
    ASSERT_TRUE(ls >> v[0] >> v[1] >> v[2] >> v[3]) << line;
    ++lines;
  }
  EXPECT_EQ(lines, scans_);
}

TEST_F(LocalizeCliTest, NoisyOdometryIsCorrectedAndASeedGivesTheSameAnswer) {
  const std::string args = base_args() + " --odom-noise 0.2,0.05,0.2,0.05 --seed 5 --json";
  const auto a = run(args);
  ASSERT_EQ(a.exit_code, 0) << a.err;
  const std::string traj_a = slurp(path("traj.txt"));
  const auto b = run(args);
  ASSERT_EQ(b.exit_code, 0) << b.err;
  EXPECT_EQ(traj_a, slurp(path("traj.txt")));
  // Everything but the measured update times is the same.
  auto j = nlohmann::json::parse(a.out);
  auto k = nlohmann::json::parse(b.out);
  for (auto* x : {&j, &k}) {
    x->erase("mean_update_us");
    x->erase("max_update_us");
  }
  EXPECT_EQ(j, k);
  EXPECT_EQ(j["odom_noise"].size(), 4U);
  EXPECT_LT(j["rms_error_m"].get<double>(), 0.06) << a.out;
  // The noise was really applied: odometry alone drifts well beyond the filter's error.
  EXPECT_GT(j["odometry_rms_error_m"].get<double>(), 2.0 * j["rms_error_m"].get<double>()) << a.out;
  const auto c = run(base_args() + " --odom-noise 0.2,0.05,0.2,0.05 --seed 6 --json");
  ASSERT_EQ(c.exit_code, 0) << c.err;
  EXPECT_NE(nlohmann::json::parse(c.out)["odometry_rms_error_m"], j["odometry_rms_error_m"]);
}

TEST_F(LocalizeCliTest, HelpExitsZero) {
  const auto r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  EXPECT_NE(r.out.find("--odom-noise"), std::string::npos) << r.out;
}

TEST_F(LocalizeCliTest, BadArgumentsAndFilesExitTwoNamingThem) {
  struct Case {
    std::string args;
    std::string named;
  };
  std::ofstream(path("garbage.log")) << "FLASER 3 1.0 oops\nFLASER x\n";
  std::ofstream(path("empty.log")) << "# nothing\n";
  std::ofstream(path("bad.yaml")) << "image: room.pgm\nresolution: [1, 2]\n";
  const std::string log = path("drive.log");
  const std::string map = " --map " + path("room.yaml");
  const std::string out = " --out " + path("traj.txt");
  const std::vector<Case> cases = {
      {path("missing.log") + map + out, "missing.log"},
      {path("garbage.log") + map + out, "garbage.log"},
      {path("empty.log") + map + out, "empty.log"},
      {log + " --map " + path("missing.yaml") + out, "missing.yaml"},
      {log + " --map " + path("bad.yaml") + out, "bad.yaml"},
      {log + map + " --out " + path("no/such/dir/traj.txt"), "traj.txt"},
      {log + map + out + " --odom-noise 0.1,0.1", "--odom-noise"},
      {log + map + out + " --odom-noise 0.1,x,0.1,0.1", "--odom-noise"},
      {log + map + out + " --odom-noise 0.1,-0.1,0.1,0.1", "--odom-noise"},
      {log + map + out + " --filter-alphas 0.1,0.1,0.1,-1", "--filter-alphas"},
      {log + map + out + " --particles 100,50", "--particles"},
      {log + map + out + " --particles 0,50", "--particles"},
      {log + map + out + " --init 1,2", "--init"},
      {log + out, "--map"},
  };
  for (const auto& c : cases) {
    const auto r = run(c.args);
    EXPECT_EQ(r.exit_code, 2) << c.args << "\n" << r.err;
    EXPECT_NE(r.err.find(c.named), std::string::npos) << c.args << "\n" << r.err;
    EXPECT_TRUE(r.out.empty()) << c.args << "\n" << r.out;
  }
}

}  // namespace
}  // namespace incline::core
