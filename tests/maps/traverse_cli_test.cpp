// `incline traverse` as a user runs it (../shared/spec/cli.md): the map directory it writes,
// --method, --json, and exit 2 with one line naming the file on a corrupt, truncated, empty or
// wrong-resolution octree and on bad options.

#include <cstdlib>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <sstream>
#include <string>

#include <gtest/gtest.h>
#include <nlohmann/json.hpp>
#include <octomap/OcTree.h>

#include "maps/grid/map_io.h"
#include "maps/octree/octree_map.h"

#include "tests/common/cli_run.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

using incline::testing::CliRun;
using incline::testing::slurp;

class TraverseCliTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() /
           (std::string("incline_traverse_cli_") +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }

  [[nodiscard]] std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& p, const std::string& bytes) const {
    std::ofstream(p, std::ios::binary) << bytes;
  }
  [[nodiscard]] CliRun run(const std::string& args) const {
    return incline::testing::run_cli(std::string(INCLINE_BINARY) + " traverse " + args, dir_);
  }
  // A 4 m x 3 m floor (occupied voxel row, free air above) with a 0.4 m box on it.
  [[nodiscard]] std::string floor_octree() const {
    OctreeMap m;
    auto& t = m.tree();
    const float hit = t.getClampingThresMaxLog();
    const float miss = t.getClampingThresMinLog();
    for (double y = 0.025; y < 3.0; y += 0.05) {
      for (double x = 0.025; x < 4.0; x += 0.05) {
        const bool box = x > 2.0 && x < 2.5 && y > 1.0 && y < 1.5;
        t.setNodeValue(x, y, -0.025, hit, true);
        for (double z = 0.025; z < 1.2; z += 0.05) {
          t.setNodeValue(x, y, z, box && z < 0.4 ? hit : miss, true);
        }
      }
    }
    t.updateInnerOccupancy();
    const std::string p = path("floor.bt");
    EXPECT_TRUE(m.save_bt(p));
    return p;
  }
  fs::path dir_;
};

TEST_F(TraverseCliTest, HelpListsTheOptions) {
  const auto r = run("--help");
  EXPECT_EQ(r.exit_code, 0);
  for (const char* opt :
       {"--out", "--layers", "--layer-spacing", "--theta-deg", "--method", "--score", "--json"}) {
    EXPECT_NE(r.out.find(opt), std::string::npos) << opt;
  }
}

TEST_F(TraverseCliTest, WritesTheMapDirectoryAndJson) {
  const std::string bt = floor_octree();
  const std::string out = path("map");
  const auto r = run(bt + " --out " + out + " --json");
  ASSERT_EQ(r.exit_code, 0) << r.err;
  const auto j = nlohmann::json::parse(r.out);  // one object on stdout
  EXPECT_EQ(j["method"], "layers");
  EXPECT_DOUBLE_EQ(j["resolution_m"].get<double>(), 0.05);
  EXPECT_GE(j["layers"].get<int>(), 4);
  EXPECT_GT(j["octree_memory_bytes"].get<double>(), 0.0);
  EXPECT_GT(j["cells"]["free"].get<int>(), 3000);
  EXPECT_GT(j["cells"]["untraversable"].get<int>(), 50);
  EXPECT_FALSE(j.contains("stairs_untraversable"));  // only with --score
  for (const char* f : {"octree.bt", "traversable.pgm", "traversable.yaml", "layer_0.pgm",
                        "layer_0.yaml", "layer_3.yaml", "map.png"}) {
    EXPECT_TRUE(fs::exists(fs::path(out) / f)) << f;
  }
  auto map = load_map((fs::path(out) / "traversable.yaml").string());
  ASSERT_TRUE(map) << map.error();
  EXPECT_EQ(map->at(map->geometry().world_to_cell(1.0, 1.0)), cell::kFree);
  EXPECT_EQ(map->at(map->geometry().world_to_cell(2.25, 1.25)), cell::kOccupied);
  // The octree written is the one read.
  EXPECT_EQ(slurp((fs::path(out) / "octree.bt").string()), slurp(bt));
  // Human text on stderr, nothing but the JSON on stdout.
  EXPECT_NE(r.err.find("octree"), std::string::npos);

  const auto h = run(bt + " --out " + path("hm") + " --method heightmap --json");
  ASSERT_EQ(h.exit_code, 0) << h.err;
  EXPECT_EQ(nlohmann::json::parse(h.out)["method"], "heightmap");
}

TEST_F(TraverseCliTest, BadOctreesExitTwoNamingTheFile) {
  const std::string good = slurp(floor_octree());
  const auto expect_bad = [&](const std::string& bytes, const std::string& needle) {
    const std::string p = path("bad.bt");
    write(p, bytes);
    const auto r = run(p + " --out " + path("o"));
    EXPECT_EQ(r.exit_code, 2) << needle << ": " << r.err;
    EXPECT_NE(r.err.find(p), std::string::npos) << r.err;
    EXPECT_NE(r.err.find(needle), std::string::npos) << r.err;
    EXPECT_EQ(r.err.find('\n'), r.err.size() - 1) << "one line: " << r.err;
  };
  expect_bad(good.substr(0, good.size() - 100), "truncated");
  expect_bad("not an octree\n", "not an OctoMap");
  std::string coarse = good;
  coarse.replace(coarse.find("res 0.05"), 8, "res 2.00");
  expect_bad(coarse, "resolution 2");
  std::string fine = good;
  fine.replace(fine.find("res 0.05"), 8, "res 0.001");
  expect_bad(fine, "resolution 0.001");
  const auto data = good.find("data\n") + 5;
  expect_bad(good.substr(0, data) + std::string(64, '\xff'), "corrupt");
  OctreeMap empty;
  ASSERT_TRUE(empty.save_bt(path("empty.bt")));
  const auto e = run(path("empty.bt") + " --out " + path("o"));
  EXPECT_EQ(e.exit_code, 2);
  EXPECT_NE(e.err.find("empty octree"), std::string::npos) << e.err;
  const auto missing = run(path("nope.bt") + " --out " + path("o"));
  EXPECT_EQ(missing.exit_code, 2);
  EXPECT_NE(missing.err.find(path("nope.bt")), std::string::npos) << missing.err;
  EXPECT_FALSE(fs::exists(path("o")));  // nothing written on bad input
}

TEST_F(TraverseCliTest, BadOptionsExitTwo) {
  const std::string bt = floor_octree();
  EXPECT_EQ(run(bt).exit_code, 2);  // --out is required
  EXPECT_EQ(run(bt + " --out " + path("o") + " --method slopes").exit_code, 2);
  EXPECT_EQ(run(bt + " --out " + path("o") + " --layers 1").exit_code, 2);
  const auto spacing = run(bt + " --out " + path("o") + " --layer-spacing 0.02");
  EXPECT_EQ(spacing.exit_code, 2);
  EXPECT_NE(spacing.err.find("below the octree resolution"), std::string::npos) << spacing.err;
  write(path("world.yaml"), "name: [unclosed\n");
  const auto w = run(bt + " --out " + path("o") + " --score " + path("world.yaml"));
  EXPECT_EQ(w.exit_code, 2);
  EXPECT_NE(w.err.find(path("world.yaml")), std::string::npos) << w.err;
}

TEST_F(TraverseCliTest, UnwritableOutputExitsOne) {
  const std::string bt = floor_octree();
  write(path("file"), "x");
  const auto r = run(bt + " --out " + path("file") + "/sub");
  EXPECT_EQ(r.exit_code, 1) << r.err;
}

}  // namespace
}  // namespace incline::maps
