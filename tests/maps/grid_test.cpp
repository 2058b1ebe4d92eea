#include <filesystem>
#include <fstream>

#include <gtest/gtest.h>

#include "maps/grid/map_io.h"
#include "maps/grid/occupancy_grid.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

class MapIoTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ =
        fs::temp_directory_path() /
        ("incline_grid_test_" + std::to_string(::testing::UnitTest::GetInstance()->random_seed()) +
         "_" + ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::create_directories(dir_);
  }
  void TearDown() override { fs::remove_all(dir_); }
  std::string path(const std::string& name) const { return (dir_ / name).string(); }
  void write(const std::string& name, const std::string& text) const {
    std::ofstream(path(name), std::ios::binary) << text;
  }
  fs::path dir_;
};

TEST(GridGeometry, WorldToCellAndBack) {
  GridGeometry g{10, 20, 0.5, {1.0, -2.0, 0.0}};
  EXPECT_EQ(g.world_to_cell(1.0, -2.0), (CellIndex{0, 0}));
  EXPECT_EQ(g.world_to_cell(1.49, -1.51), (CellIndex{0, 0}));
  EXPECT_EQ(g.world_to_cell(1.51, -1.49), (CellIndex{1, 1}));
  EXPECT_EQ(g.world_to_cell(0.99, -2.0), (CellIndex{-1, 0}));
  double x = 0.0;
  double y = 0.0;
  g.cell_to_world({3, 4}, x, y);
  EXPECT_DOUBLE_EQ(x, 1.0 + 3.5 * 0.5);
  EXPECT_DOUBLE_EQ(y, -2.0 + 4.5 * 0.5);
  EXPECT_TRUE(g.contains({9, 19}));
  EXPECT_FALSE(g.contains({10, 19}));
  EXPECT_FALSE(g.contains({-1, 0}));
}

TEST_F(MapIoTest, RoundTripKeepsCellsAndGeometry) {
  OccupancyGrid grid(GridGeometry{7, 5, 0.05, {-1.25, 2.5, 0.0}});
  grid.set(0, 0, cell::kFree);
  grid.set(6, 0, cell::kOccupied);
  grid.set(3, 4, cell::kFree);
  ASSERT_TRUE(save_map(grid, path("m.yaml")));
  auto back = load_map(path("m.yaml"));
  ASSERT_TRUE(back) << back.error();
  EXPECT_EQ(back->geometry(), grid.geometry());
  EXPECT_EQ(back->data(), grid.data());
  // Row 0 of the image is the top of the map: cell (3,4) is on the first image row.
  auto img = read_pgm(path("m.pgm"));
  ASSERT_TRUE(img);
  EXPECT_EQ(img->pixels[3], 254);
  EXPECT_EQ(img->pixels[static_cast<std::size_t>(4 * 7 + 6)], 0);
  EXPECT_EQ(img->pixels[1], 205);
}

TEST_F(MapIoTest, ThresholdsAndNegate) {
  // Pixels 0 (black), 100, 240, 255 with default thresholds: occ = (255-p)/255.
  write("t.pgm", std::string("P5\n4 1\n255\n") + std::string("\x00\x64\xf0\xff", 4));
  write("t.yaml",
        "image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 0\n"
        "occupied_thresh: 0.65\nfree_thresh: 0.196\n");
  auto g = load_map(path("t.yaml"));
  ASSERT_TRUE(g) << g.error();
  EXPECT_EQ(g->at(0, 0), cell::kOccupied);  // occ 1.0
  EXPECT_EQ(g->at(1, 0), cell::kUnknown);   // occ 0.61, just under 0.65
  EXPECT_EQ(g->at(2, 0), cell::kFree);      // occ 0.059
  EXPECT_EQ(g->at(3, 0), cell::kFree);
  write("n.yaml", "image: t.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nnegate: 1\n");
  auto n = load_map(path("n.yaml"));
  ASSERT_TRUE(n) << n.error();
  EXPECT_EQ(n->at(0, 0), cell::kFree);
  EXPECT_EQ(n->at(3, 0), cell::kOccupied);
}

TEST_F(MapIoTest, AsciiPgmWithComments) {
  write("a.pgm", "P2\n# a comment\n2 1\n# another\n15\n0 15\n");
  auto img = read_pgm(path("a.pgm"));
  ASSERT_TRUE(img) << img.error();
  EXPECT_EQ(img->pixels[0], 0);
  EXPECT_EQ(img->pixels[1], 255);
}

TEST_F(MapIoTest, BadInputsNameTheFileAndTheProblem) {
  write("trunc.pgm", "P5\n10 10\n255\nabc");
  auto t = read_pgm(path("trunc.pgm"));
  ASSERT_FALSE(t);
  EXPECT_NE(t.error().find("trunc.pgm"), std::string::npos);
  EXPECT_NE(t.error().find("truncated"), std::string::npos);

  write("magic.pgm", "P6\n1 1\n255\nabc");
  EXPECT_FALSE(read_pgm(path("magic.pgm")));
  write("maxval.pgm", "P5\n1 1\n65535\nab");
  EXPECT_FALSE(read_pgm(path("maxval.pgm")));
  EXPECT_FALSE(read_pgm(path("missing.pgm")));

  write("good.pgm", "P5\n1 1\n255\n\xff");
  write("nores.yaml", "image: good.pgm\norigin: [0, 0, 0]\n");
  auto nr = load_map(path("nores.yaml"));
  ASSERT_FALSE(nr);
  EXPECT_NE(nr.error().find("resolution"), std::string::npos);

  write("badres.yaml", "image: good.pgm\nresolution: fast\norigin: [0, 0, 0]\n");
  auto br = load_map(path("badres.yaml"));
  ASSERT_FALSE(br);
  EXPECT_NE(br.error().find("line 2"), std::string::npos);

  write("neg.yaml", "image: good.pgm\nresolution: -1\norigin: [0, 0, 0]\n");
  EXPECT_FALSE(load_map(path("neg.yaml")));
  write("orig.yaml", "image: good.pgm\nresolution: 0.1\norigin: [0, 0]\n");
  EXPECT_FALSE(load_map(path("orig.yaml")));
  write("syntax.yaml", "image: [good.pgm\n");
  EXPECT_FALSE(load_map(path("syntax.yaml")));
  write("noimg.yaml", "image: nothere.pgm\nresolution: 0.1\norigin: [0, 0, 0]\n");
  auto ni = load_map(path("noimg.yaml"));
  ASSERT_FALSE(ni);
  EXPECT_NE(ni.error().find("nothere.pgm"), std::string::npos);
  write("thr.yaml", "image: good.pgm\nresolution: 0.1\norigin: [0, 0, 0]\nfree_thresh: 0.9\n");
  EXPECT_FALSE(load_map(path("thr.yaml")));
}

}  // namespace
}  // namespace incline::maps
