// `incline plan` as a user runs it (../shared/spec/cli.md): the --json shape, exit codes 0/1/2,
// clear messages for a bad start, goal, option or map file, and the same paths for a seed.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>

#include "maps/grid/map_io.h"

#include "tests/common/cli_run.h"

namespace incline::core::planning {
namespace {

namespace fs = std::filesystem;

using incline::testing::CliRun;
using incline::testing::slurp;

class PlanCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("incline_plan_cli_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
    // 6 m x 4 m, 0.05 m cells: a wall at x = 3 m with a door between y = 2.6 and 3.4 m, an
    // unknown patch around (5, 0.5).
    maps::OccupancyGrid g(maps::GridGeometry{120, 80, 0.05, {}}, maps::cell::kFree);
    for (int y = 0; y < 80; ++y) {
      if (y < 52 || y >= 68) g.set(60, y, maps::cell::kOccupied);
    }
    for (int y = 5; y < 15; ++y) {
      for (int x = 95; x < 105; ++x) g.set(x, y, maps::cell::kUnknown);
    }
    ASSERT_TRUE(maps::save_map(g, path("room.yaml")).ok());
  }
  void TearDown() override { fs::remove_all(dir_); }

  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  CliRun run(const std::string& args) const {
    return incline::testing::run_cli(std::string(INCLINE_BINARY) + " plan " + args, dir_);
  }

  fs::path dir_;
};

TEST_F(PlanCliTest, JsonHasTheSpecShape) {
  const auto r = run(path("room.yaml") + " --start 1,1 --goal 5,1.5 --runs 3 --seed 4 --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);
  EXPECT_EQ(j["planner"], "vss-rrt");
  EXPECT_EQ(j["map"], path("room.yaml"));
  EXPECT_EQ(j["start"], nlohmann::json::array({1.0, 1.0}));
  EXPECT_EQ(j["goal"], nlohmann::json::array({5.0, 1.5}));
  EXPECT_EQ(j["status"], "ok");
  EXPECT_GT(j["setup_ms"].get<double>(), 0.0);
  ASSERT_EQ(j["runs"].size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const auto& run = j["runs"][static_cast<std::size_t>(i)];
    EXPECT_EQ(run["seed"], 4 + i);
    EXPECT_EQ(run["status"], "ok");
    EXPECT_GE(run["time_ms"].get<double>(), 0.0);
    EXPECT_GE(run["iterations"].get<int>(), 0);
    // Extensions dropped at once (blocked at x_near) are a subset of all extensions.
    EXPECT_GE(run["extensions"].get<int>(), run["extensions_blocked"].get<int>());
    EXPECT_GE(run["extensions_blocked"].get<int>(), 0);
    // Through the door: longer than the straight line, smoothing never lengthens.
    EXPECT_GT(run["smoothed_length_m"].get<double>(), 4.0);
    EXPECT_LE(run["smoothed_length_m"].get<double>(), run["length_m"].get<double>() + 1e-9);
  }
  const auto& s = j["summary"];
  EXPECT_EQ(s["runs"], 3);
  EXPECT_EQ(s["success_rate"], 1.0);
  for (const char* key : {"median_ms", "p99_ms", "median_iterations", "median_length_m",
                          "median_smoothed_length_m"}) {
    EXPECT_TRUE(s[key].is_number()) << key;
  }
  EXPECT_NE(r.err.find("3/3 runs found a path"), std::string::npos) << r.err;
}

TEST_F(PlanCliTest, SameSeedSamePaths) {
  const std::string args = path("room.yaml") + " --start 1,1 --goal 5,1.5 --runs 2 --json";
  const auto a = nlohmann::json::parse(run(args).out);
  const auto b = nlohmann::json::parse(run(args + " --planner vss-rrt").out);
  for (std::size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(a["runs"][i]["length_m"], b["runs"][i]["length_m"]);
    EXPECT_EQ(a["runs"][i]["smoothed_length_m"], b["runs"][i]["smoothed_length_m"]);
    EXPECT_EQ(a["runs"][i]["iterations"], b["runs"][i]["iterations"]);
  }
}

TEST_F(PlanCliTest, EveryPlannerRuns) {
  for (const char* p : {"rrt", "rrt-connect"}) {
    const auto r =
        run(path("room.yaml") + " --start 1,1 --goal 5,1.5 --step 0.5 --planner " + p + " --json");
    ASSERT_EQ(r.exit_code, 0) << p << ": " << r.err;
    EXPECT_EQ(nlohmann::json::parse(r.out)["planner"], p);
  }
}

TEST_F(PlanCliTest, InvalidStartAndGoalExitTwoWithTheReason) {
  auto r = run(path("room.yaml") + " --start 3.01,1 --goal 5,1.5 --json");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "invalid_start");
  EXPECT_NE(r.err.find("start (3.010, 1.000) is in an occupied cell"), std::string::npos) << r.err;
  r = run(path("room.yaml") + " --start 1,1 --goal 9,1");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("goal (9.000, 1.000) is outside the map"), std::string::npos) << r.err;
  r = run(path("room.yaml") + " --start 1,1 --goal 5,0.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("in unknown space"), std::string::npos) << r.err;
  r = run(path("room.yaml") + " --start 2.9,1 --goal 5,1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("too close to an obstacle"), std::string::npos) << r.err;
}

TEST_F(PlanCliTest, UnreachableAndTimeoutExitOne) {
  // A 0.45 m footprint does not fit the 0.8 m door.
  auto r = run(path("room.yaml") + " --start 1,1.5 --goal 5,1.5 --radius 0.45 --json");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "unreachable");
  r = run(path("room.yaml") + " --start 1,1 --goal 5,1.5 --max-iterations 1 --json");
  EXPECT_EQ(r.exit_code, 1) << r.err;
  EXPECT_EQ(nlohmann::json::parse(r.out)["status"], "timeout");
}

TEST_F(PlanCliTest, BadArgumentsAndFilesExitTwoNamingThem) {
  auto r = run(path("room.yaml") + " --start '1;1' --goal 5,1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--start"), std::string::npos) << r.err;
  r = run(path("room.yaml") + " --start 1,1 --goal 5,1.5 --planner astar");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--planner"), std::string::npos) << r.err;
  r = run(path("room.yaml") + " --start 1,1 --goal 5,1.5 --step 0.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("--step"), std::string::npos) << r.err;
  std::ofstream(path("bad.yaml")) << "image: room.pgm\nresolution: [1, 2]\n";
  r = run(path("bad.yaml") + " --start 1,1 --goal 5,1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find(path("bad.yaml")), std::string::npos) << r.err;
  std::ofstream(path("trunc.pgm")) << "P5\n120 80\n255\nxyz";
  std::ofstream(path("trunc.yaml"))
      << "image: trunc.pgm\nresolution: 0.05\norigin: [0, 0, 0]\nnegate: 0\n"
         "occupied_thresh: 0.65\nfree_thresh: 0.196\n";
  r = run(path("trunc.yaml") + " --start 1,1 --goal 5,1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("trunc.pgm"), std::string::npos) << r.err;
  r = run(path("missing.yaml") + " --start 1,1 --goal 5,1.5");
  EXPECT_EQ(r.exit_code, 2);
  EXPECT_NE(r.err.find("missing.yaml"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace incline::core::planning
