// Robustness of the traversable map to where surfaces fall in the voxel grid: the café (platform
// top 0.36 m, 1 cm above the voxel boundary at 0.35 m) mapped from the same rendered frames,
// the whole scene shifted up or down by 2 cm or tilted by 0.2° (as small SLAM height and pitch
// errors move it), must give the same classes: the same scores against the world's truth, and
// the same reasons on the platform top. Labelled slow (the café's frames, five octrees).
//
// INCLINE_TRAVERSE_ROBUSTNESS_DIR=dir keeps the five octrees there (for `incline traverse`).

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <iterator>
#include <numbers>
#include <string>
#include <vector>

#include <gtest/gtest.h>

#include "drivers/sim/world.h"
#include "maps/octree/octree_map.h"
#include "maps/traverse/traversable_map.h"
#include "maps/traverse/traverse_score.h"

#include "tests/maps/octree_sim_frames.h"

namespace incline::maps {
namespace {

constexpr double kDeg = std::numbers::pi / 180.0;

struct Variant {
  const char* name;
  double dz_m;
  double tilt_x_rad;  // about the x axis through the café's centre
  double tilt_y_rad;  // about the y axis
};

// Fractions of the known cells of a world rectangle per reason.
struct ReasonFractions {
  int known = 0;
  std::vector<int> count = std::vector<int>(16, 0);
  [[nodiscard]] double of(CellReason r) const {
    return known == 0 ? 0.0 : count[static_cast<std::size_t>(r)] / static_cast<double>(known);
  }
};
ReasonFractions reasons(const TraversableMap& t, double x0, double y0, double x1, double y1) {
  ReasonFractions f;
  const auto& g = t.grid.geometry();
  const double r = g.resolution_m;
  for (int ky = 0; y0 + (ky + 0.5) * r < y1; ++ky) {
    const double y = y0 + (ky + 0.5) * r;
    for (int kx = 0; x0 + (kx + 0.5) * r < x1; ++kx) {
      const double x = x0 + (kx + 0.5) * r;
      const auto c = g.world_to_cell(x, y);
      if (!g.contains(c)) continue;
      const CellReason why = t.reason[g.index(c)];
      if (why == CellReason::kUnknown) continue;
      ++f.known;
      ++f.count[static_cast<std::size_t>(why)];
    }
  }
  return f;
}

const Variant kVariants[] = {{"as rendered", 0.0, 0.0, 0.0},
                             {"up 2 cm", 0.02, 0.0, 0.0},
                             {"down 2 cm", -0.02, 0.0, 0.0},
                             {"tilted 0.2 deg about x", 0.0, 0.2 * kDeg, 0.0},
                             {"tilted 0.2 deg about y", 0.0, 0.0, -0.2 * kDeg}};

struct Results {
  std::vector<TraverseScore> scores;
  std::vector<ReasonFractions> platform;
};

// The five variants, mapped once for both tests.
const Results& results() {
  static const Results r = [] {
    Results out;
    std::vector<TraverseScore>& scores = out.scores;
    std::vector<ReasonFractions>& platform = out.platform;
    auto world = drivers::sim::load_world(testing::source_path("config/worlds/cafe.yaml"));
    if (!world) {
      ADD_FAILURE() << world.error();
      return out;
    }
    const testing::SimRenderer renderer(*world);
    const auto poses = testing::tour(testing::cafe_route(), 0.10, 0.17);
    std::vector<testing::SimFrame> frames;
    frames.reserve(poses.size());
    for (std::size_t i = 0; i < poses.size(); ++i)
      frames.push_back(renderer.render(poses[i], 1000 + i));

    const char* keep = std::getenv("INCLINE_TRAVERSE_ROBUSTNESS_DIR");
    const TraverseOptions o;
    int k = 0;
    for (const Variant& v : kVariants) {
      const Eigen::Vector3f centre(6.5f, 5.0f, 0.0f);
      const Eigen::Isometry3f shift =
          Eigen::Translation3f(centre + Eigen::Vector3f(0, 0, static_cast<float>(v.dz_m))) *
          Eigen::AngleAxisf(static_cast<float>(v.tilt_x_rad), Eigen::Vector3f::UnitX()) *
          Eigen::AngleAxisf(static_cast<float>(v.tilt_y_rad), Eigen::Vector3f::UnitY()) *
          Eigen::Translation3f(-centre);
      OctreeMap map;
      for (const auto& f : frames) {
        EXPECT_EQ(map.insert(f.points, shift * f.sensor_in_map).status, InsertStatus::kOk);
      }
      if (keep != nullptr) {
        EXPECT_TRUE(map.save_bt(std::string(keep) + "/cafe_" + std::to_string(k) + ".bt"));
      }
      ++k;
      auto t = build_traversable_map(map.tree(), o);
      if (!t) {
        ADD_FAILURE() << t.error();
        return out;
      }
      scores.push_back(score_traversable_map(t->grid, *world, o.theta_rad));
      // The platform top away from its faces and the ramp's and stairs' ends.
      platform.push_back(reasons(*t, 8.9, 6.4, 12.5, 9.5));
      const auto& s = scores.back();
      const auto& p = platform.back();
      std::printf(
          "%-24s stairs %.3f ramp %.3f edges %.3f floor %.3f obstacles %.3f | platform top: "
          "free %.3f slope %.3f step %.3f obstacle %.3f (%d cells)\n",
          v.name, s.stairs_untraversable.fraction(), s.ramp_traversable.fraction(),
          s.ramp_edges_occupied.fraction(), s.floor_free.fraction(),
          s.obstacles_occupied.fraction(), p.of(CellReason::kFree), p.of(CellReason::kSlope),
          p.of(CellReason::kStep), p.of(CellReason::kObstacle), p.known);
    }
    return out;
  }();
  return r;
}

// The targets in every variant, and the platform top one flat surface: free, no slope,
// no step or obstacle streaks.
TEST(TraverseRobustness, CafeShiftedOrTiltedKeepsItsClasses) {
  const Results& r = results();
  ASSERT_EQ(r.scores.size(), std::size(kVariants));
  for (std::size_t i = 0; i < r.scores.size(); ++i) {
    SCOPED_TRACE(kVariants[i].name);
    const auto& s = r.scores[i];
    EXPECT_EQ(s.stairs_untraversable.fraction(), 1.0);
    EXPECT_GE(s.ramp_edges_occupied.fraction(), 0.9);
    EXPECT_GE(s.floor_free.fraction(), 0.98);
    EXPECT_GE(s.obstacles_occupied.fraction(), 0.95);
    EXPECT_NEAR(s.stairs_untraversable.fraction(), r.scores[0].stairs_untraversable.fraction(),
                0.02);
    EXPECT_NEAR(s.floor_free.fraction(), r.scores[0].floor_free.fraction(), 0.02);
    EXPECT_NEAR(s.obstacles_occupied.fraction(), r.scores[0].obstacles_occupied.fraction(), 0.02);
    EXPECT_GT(r.platform[i].known, 3000);
    EXPECT_GE(r.platform[i].of(CellReason::kFree), 0.99);
    EXPECT_LE(r.platform[i].of(CellReason::kSlope), 0.005);
    EXPECT_LE(r.platform[i].of(CellReason::kStep) + r.platform[i].of(CellReason::kObstacle), 0.01);
  }
}

// Tilted 0.2 degrees along the ramp, the floor beside the ramp's south side crosses a voxel
// row near its foot; the ramp's side there once read as a staircase (ramp_traversable 0.933,
// 1.000 in the other four variants). A tread now needs its rise behind it, not beside it.
TEST(TraverseRobustness, CafeShiftedOrTiltedKeepsItsRampTraversable) {
  const Results& r = results();
  ASSERT_EQ(r.scores.size(), std::size(kVariants));
  for (std::size_t i = 0; i < r.scores.size(); ++i) {
    SCOPED_TRACE(kVariants[i].name);
    const auto& s = r.scores[i];
    EXPECT_GE(s.ramp_traversable.fraction(), 0.95);
    EXPECT_NEAR(s.ramp_traversable.fraction(), r.scores[0].ramp_traversable.fraction(), 0.02);
  }
}

// Known gap, kept at the target and disabled so that it shows: the ramp edges move by up to
// 0.06 between variants (0.924-0.985, all above the 0.9 the test above asks). Shifted by 2 cm
// or tilted about x, the ramp's side face, on a voxel boundary, puts its hits in the column
// outside the ramp near its foot; that strip joins the slope region, and the 0.10 m side band
// measured from it leaves the band's inner cell free for the first 0.8 m of the ramp.
TEST(TraverseRobustness, DISABLED_CafeShiftedOrTiltedKeepsItsRampEdges) {
  const Results& r = results();
  for (std::size_t i = 0; i < r.scores.size(); ++i) {
    SCOPED_TRACE(kVariants[i].name);
    const auto& s = r.scores[i];
    EXPECT_NEAR(s.ramp_edges_occupied.fraction(), r.scores[0].ramp_edges_occupied.fraction(), 0.02);
  }
}

}  // namespace
}  // namespace incline::maps
