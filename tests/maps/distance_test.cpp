#include <cmath>
#include <random>

#include <gtest/gtest.h>

#include "maps/distance/distance_field.h"

namespace incline::maps {
namespace {

// Brute force reference: distance between cell centres to the nearest obstacle.
float brute(const OccupancyGrid& g, CellIndex c, bool unknown_is_obstacle) {
  float best = DistanceField::kInfinity;
  for (int y = 0; y < g.height(); ++y) {
    for (int x = 0; x < g.width(); ++x) {
      const auto v = g.at(x, y);
      if (v >= 50 || (unknown_is_obstacle && v < 0)) {
        const float dx = static_cast<float>(x - c.x);
        const float dy = static_cast<float>(y - c.y);
        best = std::min(best, std::sqrt(dx * dx + dy * dy) * static_cast<float>(g.resolution()));
      }
    }
  }
  return best;
}

TEST(DistanceField, SingleObstacleGivesEuclideanDistance) {
  OccupancyGrid g(GridGeometry{20, 10, 0.1, {}}, cell::kFree);
  g.set(5, 5, cell::kOccupied);
  DistanceField df(g.geometry());
  ASSERT_TRUE(df.compute(g));
  EXPECT_FLOAT_EQ(df.distance_m({5, 5}), 0.0f);
  EXPECT_NEAR(df.distance_m({8, 9}), 0.5f, 1e-6f);  // 3-4-5 triangle
  EXPECT_NEAR(df.distance_m({19, 5}), 1.4f, 1e-6f);
  EXPECT_FLOAT_EQ(df.distance_m({-1, 0}), 0.0f);  // outside is an obstacle
}

TEST(DistanceField, NoObstacleIsInfinite) {
  OccupancyGrid g(GridGeometry{4, 3, 0.1, {}}, cell::kFree);
  DistanceField df(g.geometry());
  ASSERT_TRUE(df.compute(g));
  EXPECT_EQ(df.distance_m({1, 1}), DistanceField::kInfinity);
}

TEST(DistanceField, UnknownPolicy) {
  OccupancyGrid g(GridGeometry{6, 1, 1.0, {}}, cell::kFree);
  g.set(0, 0, cell::kUnknown);
  DistanceField df(g.geometry());
  ASSERT_TRUE(df.compute(g, {.unknown_is_obstacle = true}));
  EXPECT_FLOAT_EQ(df.distance_m({3, 0}), 3.0f);
  ASSERT_TRUE(df.compute(g, {.unknown_is_obstacle = false}));
  EXPECT_EQ(df.distance_m({3, 0}), DistanceField::kInfinity);
}

TEST(DistanceField, MatchesBruteForceOnRandomGrids) {
  std::mt19937 rng(7);
  for (int trial = 0; trial < 20; ++trial) {
    std::uniform_int_distribution<int> size(1, 23);
    OccupancyGrid g(GridGeometry{size(rng), size(rng), 0.05, {}}, cell::kFree);
    std::bernoulli_distribution occ(0.08);
    std::bernoulli_distribution unk(0.04);
    for (auto& c : g.data())
      c = occ(rng) ? cell::kOccupied : (unk(rng) ? cell::kUnknown : cell::kFree);
    DistanceField df(g.geometry());
    ASSERT_TRUE(df.compute(g));
    for (int y = 0; y < g.height(); ++y) {
      for (int x = 0; x < g.width(); ++x) {
        const float want = brute(g, {x, y}, true);
        if (std::isinf(want)) {
          EXPECT_TRUE(std::isinf(df.distance_m({x, y})));
        } else {
          EXPECT_NEAR(df.distance_m({x, y}), want, 1e-4f) << x << "," << y;
        }
      }
    }
  }
}

TEST(DistanceField, RejectsAGridOfAnotherGeometry) {
  OccupancyGrid a(GridGeometry{4, 4, 0.1, {}}, cell::kFree);
  OccupancyGrid b(GridGeometry{5, 4, 0.1, {}}, cell::kFree);
  DistanceField df(a.geometry());
  EXPECT_FALSE(df.compute(b));
}

}  // namespace
}  // namespace incline::maps
