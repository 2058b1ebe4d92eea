#include "maps/traverse/traversable_map.h"

#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <map>
#include <numbers>
#include <sstream>
#include <type_traits>

#include <octomap/OcTree.h>

#include "maps/distance/distance_field.h"
#include "maps/traverse/voxel_columns.h"

namespace incline::maps {

const char* to_string(TraverseMethod m) noexcept {
  switch (m) {
    case TraverseMethod::kLayers:
      return "layers";
    case TraverseMethod::kHeightMap:
      return "heightmap";
  }
  return "?";
}

const char* to_string(CellReason r) noexcept {
  switch (r) {
    case CellReason::kUnknown:
      return "unknown";
    case CellReason::kFree:
      return "free";
    case CellReason::kSlope:
      return "slope";
    case CellReason::kObstacle:
      return "obstacle";
    case CellReason::kSteep:
      return "steep";
    case CellReason::kStep:
      return "step";
    case CellReason::kStairTop:
      return "stair_top";
    case CellReason::kNarrowPatch:
      return "narrow_patch";
    case CellReason::kStairs:
      return "stairs";
    case CellReason::kSlopeEdge:
      return "slope_edge";
  }
  return "?";
}

std::string TraverseOptions::validate(double resolution_m) const {
  const auto finite_pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!finite_pos(resolution_m)) return "octree resolution must be positive";
  if (layers < 2 || layers > 64) return "layers must be in [2, 64]";
  if (!std::isfinite(layer_spacing_m) || layer_spacing_m < 0.0) {
    return "layer spacing must be >= 0 (0 = the octree resolution)";
  }
  if (layer_spacing_m > 0.0 && layer_spacing_m < resolution_m * (1.0 - 1e-9)) {
    std::ostringstream m;
    m << "layer spacing " << layer_spacing_m << " m is below the octree resolution " << resolution_m
      << " m";
    return m.str();
  }
  if (layer_spacing_m > 1.0) return "layer spacing must be <= 1 m";
  if (!std::isfinite(theta_rad) || theta_rad <= 0.0 || theta_rad >= std::numbers::pi / 2) {
    return "theta must be in (0, 90) degrees";
  }
  if (!finite_pos(robot_height_m)) return "robot height must be positive";
  if (!std::isfinite(max_step_m) || max_step_m < 0.0) return "max step must be >= 0";
  for (double b : {step_edge_band_m, stair_top_band_m, slope_edge_band_m, footprint_radius_m}) {
    if (!std::isfinite(b) || b < 0.0 || b > 5.0) return "bands and footprint must be in [0, 5] m";
  }
  if (!(max_z_m > min_z_m)) return "max_z must be above min_z";
  if (!finite_pos(max_slope_search_m)) return "max slope search must be positive";
  if (!finite_pos(max_ground_height_m)) return "max ground height must be positive";
  if (!finite_pos(heightmap_window_m)) return "heightmap window must be positive";
  return {};
}

namespace {

using Clock = std::chrono::steady_clock;
double ms_since(Clock::time_point t0) {
  return std::chrono::duration<double, std::milli>(Clock::now() - t0).count();
}

constexpr int kNoRow = std::numeric_limits<int>::min();
constexpr int kInf = std::numeric_limits<int>::max();
constexpr int kOrtho = 10;  // geodesic distances in tenths of a cell (diagonal 14)
constexpr int kDiag = 14;
constexpr int kGroundGap = 2;  // unknown voxels allowed between a ground voxel and free space
// ... for a voxel at the floor's height: the height of the free-space margin a steep ray to the
// floor leaves unobserved (OctreeMapOptions::free_space_margin_m, 0.3 m).
constexpr double kFloorGapM = 0.30;
// Overhangs at least this many rows above the ground (0.10 m at 0.05 m) close gaps in their top
// up to this many cells (0.30 m) from either side.
constexpr int kOverhangMinRows = 3;
constexpr int kOverhangFillCells = 6;
// A gap in a slope region's side at most this many cells deep (between two parts of the region
// along the side's normal) is a notch, not a side.
constexpr int kNotchCells = 4;
constexpr std::size_t kMinSlopeCells = 20;  // 0.05 m² at 0.05 m
// The gentlest slope a level band can belong to (at d = 0.05 m one level spans 1.4 m); a 4°
// ramp's levels are 0.72 m wide.
constexpr double kMinSlopeRad = 2.0 * std::numbers::pi / 180.0;

enum class Kind : std::uint8_t { kUnknown, kGround, kObstacle, kFace };

struct Nbr {
  int dx;
  int dy;
  int w;
};
constexpr std::array<Nbr, 8> kNbr8 = {{{1, 0, kOrtho},
                                       {-1, 0, kOrtho},
                                       {0, 1, kOrtho},
                                       {0, -1, kOrtho},
                                       {1, 1, kDiag},
                                       {1, -1, kDiag},
                                       {-1, 1, kDiag},
                                       {-1, -1, kDiag}}};

// The per-cell ground of the columns.
struct Ground {
  int w = 0;
  int h = 0;
  std::vector<Kind> kind;
  std::vector<int> row;  // ground row (index into the columns), kNoRow if none
  int base_row = 0;
  int max_row = 0;
  int step_rows = 1;

  [[nodiscard]] std::size_t at(int x, int y) const {
    return static_cast<std::size_t>(y) * static_cast<std::size_t>(w) + static_cast<std::size_t>(x);
  }
  [[nodiscard]] bool inside(int x, int y) const { return x >= 0 && y >= 0 && x < w && y < h; }
  [[nodiscard]] bool ground(std::size_t i) const { return kind[i] == Kind::kGround; }
  // Whether neighbour k (kNbr8 order) of cell i is on the same continuous surface.
  std::vector<std::uint8_t> link;
  [[nodiscard]] bool linked(std::size_t i, std::size_t k) const { return (link[i] >> k & 1u) != 0; }
  // Two adjacent cells (any of the 8 directions) on one continuous surface.
  [[nodiscard]] bool joined(std::size_t a, std::size_t b) const;

  // Two neighbours a, b = a + dir are on one surface when both are ground, their heights differ
  // by at most step_rows, and neither is a one-cell strip of intermediate height between the
  // other and the cell beyond it (joined to both, which are a step apart): a face on a voxel
  // boundary splits its hits between two columns and leaves such strips along it, which must
  // not bridge the step.
  void compute_links();
};

constexpr std::size_t dir_index(int dx, int dy) {
  for (std::size_t k = 0; k < kNbr8.size(); ++k) {
    if (kNbr8[k].dx == dx && kNbr8[k].dy == dy) return k;
  }
  return kNbr8.size();
}

bool Ground::joined(std::size_t a, std::size_t b) const {
  const int ax = static_cast<int>(a % static_cast<std::size_t>(w));
  const int ay = static_cast<int>(a / static_cast<std::size_t>(w));
  const int bx = static_cast<int>(b % static_cast<std::size_t>(w));
  const int by = static_cast<int>(b / static_cast<std::size_t>(w));
  const std::size_t k = dir_index(bx - ax, by - ay);
  return k < kNbr8.size() && linked(a, k);
}

void Ground::compute_links() {
  link.assign(kind.size(), 0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = at(x, y);
      if (!ground(i)) continue;
      std::uint8_t m = 0;
      for (std::size_t k = 0; k < kNbr8.size(); ++k) {
        const int dx = kNbr8[k].dx;
        const int dy = kNbr8[k].dy;
        if (!inside(x + dx, y + dy)) continue;
        const std::size_t j = at(x + dx, y + dy);
        if (!ground(j) || std::abs(row[i] - row[j]) > step_rows) continue;
        // j is an intermediate strip between i and j2 (it joins both, they do not join).
        if (inside(x + 2 * dx, y + 2 * dy)) {
          const std::size_t j2 = at(x + 2 * dx, y + 2 * dy);
          if (ground(j2) && std::abs(row[j2] - row[i]) > step_rows &&
              std::abs(row[j2] - row[j]) <= step_rows) {
            continue;
          }
        }
        // i is an intermediate strip between i0 and j. A cell that does not join i0 either
        // (the top edge of a sharp step) is not a strip and keeps its link inwards.
        if (inside(x - dx, y - dy)) {
          const std::size_t i0 = at(x - dx, y - dy);
          if (ground(i0) && std::abs(row[i0] - row[j]) > step_rows &&
              std::abs(row[i0] - row[i]) <= step_rows) {
            continue;
          }
        }
        m = static_cast<std::uint8_t>(m | (1u << k));
      }
      link[i] = m;
    }
  }
}

int median_of(std::array<int, 9>& v, int n) {
  std::nth_element(v.begin(), v.begin() + n / 2, v.begin() + n);
  return v[static_cast<std::size_t>(n / 2)];
}

Ground analyse_columns(const VoxelColumns& cols, const TraverseOptions& o) {
  const double r = cols.resolution();
  Ground g;
  g.w = cols.geometry().width;
  g.h = cols.geometry().height;
  const std::size_t n = cols.geometry().size();
  const int rows = cols.rows();
  g.kind.assign(n, Kind::kUnknown);
  g.row.assign(n, kNoRow);
  const double step = o.max_step_m > 0.0 ? o.max_step_m : r;
  g.step_rows = std::max(1, static_cast<int>(std::floor(step / r + 1e-6)));

  // 1. Ground: the lowest occupied voxel with observed free space above it, at most
  // kGroundGap unknown voxels higher (rays to voxel centres often leave the voxel just above a
  // surface unvisited).
  std::vector<int> histogram(static_cast<std::size_t>(rows), 0);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* c = cols.column(i);
    for (int z = 0; z + 1 < rows; ++z) {
      if (c[z] != voxel::kOccupied) continue;
      int a = z + 1;
      while (a < rows && a <= z + 1 + kGroundGap && c[a] == voxel::kUnknown) ++a;
      if (a < rows && a <= z + 1 + kGroundGap && c[a] == voxel::kFree) {
        g.row[i] = z;
        g.kind[i] = Kind::kGround;
        ++histogram[static_cast<std::size_t>(z)];
        break;
      }
    }
  }
  // 2. The floor: given, or the commonest ground row. The map frame's floor z = 0 lies on a
  // voxel boundary, and noise plus OctoMap's rays to voxel centres split it between the two rows
  // around it (near the sensor the upper row keeps its hits, far away the rays aimed at the
  // lower row's centres clear the upper one); a one-voxel floor "step" would read as a layer
  // contour. When the row next to the commonest holds at least 5 % as many columns and its
  // cells interleave with it, both rows are the floor (a one-voxel difference is within the
  // step tolerance anyway).
  if (std::isfinite(o.base_height_m)) {
    g.base_row = cols.row_of(o.base_height_m - 1e-6 * r);
  } else {
    g.base_row =
        static_cast<int>(std::max_element(histogram.begin(), histogram.end()) - histogram.begin());
    const auto count = [&](int z) {
      return z >= 0 && z < rows ? histogram[static_cast<std::size_t>(z)] : 0;
    };
    const int mode = count(g.base_row);
    const int nb = count(g.base_row - 1) >= count(g.base_row + 1) ? g.base_row - 1 : g.base_row + 1;
    // A split floor's two rows interleave: most cells of the smaller row touch the larger one
    // (80-95 % on the simulated café and test halls). A real surface one voxel up (a ramp's
    // first row, a low step) is a strip or patch that touches it only along its edge (< 25 %).
    int touching = 0;
    for (int y = 0; y < g.h; ++y) {
      for (int x = 0; x < g.w; ++x) {
        const std::size_t i = g.at(x, y);
        if (g.kind[i] != Kind::kGround || g.row[i] != nb) continue;
        for (std::size_t k = 0; k < 4; ++k) {
          const int xx = x + kNbr8[k].dx;
          const int yy = y + kNbr8[k].dy;
          if (!g.inside(xx, yy)) continue;
          const std::size_t j = g.at(xx, yy);
          if (g.kind[j] == Kind::kGround && g.row[j] == g.base_row) {
            ++touching;
            break;
          }
        }
      }
    }
    // count(nb) > 0: no second row (an empty or groundless tree) means nothing to merge, and
    // nb may then be -1.
    if (count(nb) > 0 && 20 * count(nb) >= mode && 2 * touching >= count(nb)) {
      const int lower = std::min(nb, g.base_row);
      const int upper = std::max(nb, g.base_row);
      for (std::size_t i = 0; i < n; ++i) {
        if (g.kind[i] == Kind::kGround && g.row[i] == lower) g.row[i] = upper;
      }
      histogram[static_cast<std::size_t>(upper)] += histogram[static_cast<std::size_t>(lower)];
      histogram[static_cast<std::size_t>(lower)] = 0;
      g.base_row = upper;
    }
  }
  // 2b. Floor seen steeply: the last free_space_margin (0.3 m) of a ray clears nothing, so near
  // the camera, where the rays fall steeply onto the floor, the voxels just above a floor hit
  // can stay unobserved for more than kGroundGap rows, and the column (an occupied voxel, no
  // ground) would read as a wall's face. An occupied voxel at the floor's height (within a step
  // of it) with nothing but unknown voxels up to observed free space within kFloorGapRows above
  // it is floor.
  {
    const int floor_gap = static_cast<int>(std::ceil(kFloorGapM / r - 1e-6));
    for (std::size_t i = 0; i < n; ++i) {
      if (g.kind[i] != Kind::kUnknown) continue;
      const std::uint8_t* c = cols.column(i);
      for (int z = std::max(0, g.base_row - g.step_rows);
           z <= std::min(rows - 2, g.base_row + g.step_rows); ++z) {
        if (c[z] != voxel::kOccupied) continue;
        int a = z + 1;
        while (a < rows && a <= z + 1 + floor_gap && c[a] == voxel::kUnknown) ++a;
        if (a < rows && a <= z + 1 + floor_gap && c[a] == voxel::kFree) {
          g.row[i] = std::max(z, g.base_row);
          g.kind[i] = Kind::kGround;
          ++histogram[static_cast<std::size_t>(g.row[i])];
          break;
        }
      }
    }
  }
  // The highest ground surface that is more than a few stray columns.
  g.max_row = g.base_row;
  const int cap_row = g.base_row + static_cast<int>(std::floor(o.max_ground_height_m / r + 1e-6));
  for (int z = std::min(rows - 1, cap_row); z > g.base_row; --z) {
    if (histogram[static_cast<std::size_t>(z)] >= 5) {
      g.max_row = z;
      break;
    }
  }

  // 3. Median filter of ground rows (noisy and isolated columns; not a platform's corners), then
  // fill single unknown holes inside a surface.
  std::vector<int> filtered = g.row;
  std::vector<Kind> kind2 = g.kind;
  for (int y = 0; y < g.h; ++y) {
    for (int x = 0; x < g.w; ++x) {
      const std::size_t i = g.at(x, y);
      std::array<int, 9> v{};
      int k = 0;
      for (int dy = -1; dy <= 1; ++dy) {
        for (int dx = -1; dx <= 1; ++dx) {
          if (!g.inside(x + dx, y + dy)) continue;
          const std::size_t j = g.at(x + dx, y + dy);
          if (g.kind[j] == Kind::kGround) v[static_cast<std::size_t>(k++)] = g.row[j];
        }
      }
      if (g.kind[i] == Kind::kGround && k >= 5) {
        const int own = g.row[i];
        const int agree = static_cast<int>(std::count_if(
            v.begin(), v.begin() + k, [&](int z) { return std::abs(z - own) <= g.step_rows; }));
        const int med = median_of(v, k);
        // Small corrections (noise) always; a move across a step only for an isolated spike,
        // not for the convex corner of a platform (itself and 3 neighbours at its height).
        if (std::abs(med - own) <= g.step_rows || agree < 4) filtered[i] = med;
      } else if (g.kind[i] == Kind::kUnknown && k >= 6) {
        filtered[i] = median_of(v, k);
        kind2[i] = Kind::kGround;
      }
    }
  }
  g.row = std::move(filtered);
  g.kind = std::move(kind2);

  // 4. Obstacles: occupied voxels above the ground up to the robot's height; or occupied voxels
  // and no ground at all (a wall's face) between the floor and the highest ground + robot
  // height. Ground higher than max_ground_height_m above the floor is not a storey's surface
  // (the top of a wall's visible face, a shelf): an obstacle too.
  const int robot_rows = static_cast<int>(std::ceil(o.robot_height_m / r - 1e-6));
  const int ground_cap =
      g.base_row + static_cast<int>(std::floor(o.max_ground_height_m / r + 1e-6));
  const int face_lo = std::max(0, g.base_row - g.step_rows);
  const int face_hi = std::min(rows - 1, g.max_row + robot_rows);
  // Per ground column: the row of an overhang (the lowest occupied voxel above observed free
  // space within robot height) and the ceiling of its observation (the first unknown voxel above
  // the free run over the ground), for the overhang fill below.
  std::vector<int> overhang(n, kNoRow);
  std::vector<int> ceiling(n, kNoRow);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* c = cols.column(i);
    if (g.kind[i] == Kind::kGround) {
      if (g.row[i] > ground_cap) {
        g.kind[i] = Kind::kObstacle;
        continue;
      }
      int z = g.row[i] + 1;
      while (z < rows && c[z] != voxel::kFree) ++z;  // the gap up to the free space
      const int top = std::min(rows - 1, g.row[i] + robot_rows);
      for (; z <= top; ++z) {
        if (c[z] == voxel::kOccupied) {
          g.kind[i] = Kind::kObstacle;
          if (z - g.row[i] >= kOverhangMinRows) overhang[i] = z;
          break;
        }
        if (c[z] == voxel::kUnknown && ceiling[i] == kNoRow) ceiling[i] = z;
      }
    } else {
      for (int z = face_lo; z <= face_hi; ++z) {
        if (c[z] == voxel::kOccupied) {
          g.kind[i] = Kind::kObstacle;
          break;
        }
      }
    }
  }
  // 4b. Overhang closing. A table top seen from below only is observed in patches: a thin top
  // that straddles a voxel boundary (0.69-0.72 m) puts its hits in the row under the boundary,
  // which the rays passing under the top also cross, so patches of it read free with nothing
  // observed above; a top seen from afar at a grazing angle gets sparse hits (one every few
  // decimeters along the view) and the columns between them were observed only near the floor
  // (rays to the floor under the top). A ground column whose observed free space ends (unknown
  // above) at or below the height of overhangs on both sides of it, along one of the four axes
  // within kOverhangFillCells, could not have seen that top: it is under it, an obstacle. The
  // way to each overhang runs through columns that are unobserved at its height too (ground
  // with a ceiling at most one row above it, or nothing observed at all). Both sides, so that
  // the unobserved shadow behind a top's far edge (one side only) stays floor.
  {
    std::vector<std::size_t> closed;
    for (int y = 0; y < g.h; ++y) {
      for (int x = 0; x < g.w; ++x) {
        const std::size_t i = g.at(x, y);
        if (g.kind[i] != Kind::kGround || ceiling[i] == kNoRow) continue;
        const auto reaches = [&](int dx, int dy) {
          int highest_ceiling = ceiling[i];
          for (int k = 1; k <= kOverhangFillCells; ++k) {
            if (!g.inside(x + k * dx, y + k * dy)) return false;
            const std::size_t j = g.at(x + k * dx, y + k * dy);
            if (overhang[j] != kNoRow) {
              return overhang[j] >= highest_ceiling - 1 && overhang[j] - g.row[i] <= robot_rows;
            }
            if (g.kind[j] == Kind::kUnknown) continue;
            if (g.kind[j] != Kind::kGround || ceiling[j] == kNoRow) return false;
            highest_ceiling = std::max(highest_ceiling, ceiling[j]);
          }
          return false;
        };
        for (std::size_t k = 0; k < kNbr8.size(); k += 2) {  // each axis once (+/- pairs)
          const int dx = kNbr8[k].dx;
          const int dy = kNbr8[k].dy;
          if (reaches(dx, dy) && reaches(-dx, -dy)) {
            closed.push_back(i);
            break;
          }
        }
      }
    }
    for (std::size_t i : closed) g.kind[i] = Kind::kObstacle;
  }
  // 5. Faces: a cell strictly between a lower and a higher neighbour on opposite sides that
  // differ by more than a step is part of the step's face (a face on a voxel boundary leaves
  // such strips), not ground.
  std::vector<std::size_t> faces;
  for (int y = 0; y < g.h; ++y) {
    for (int x = 0; x < g.w; ++x) {
      const std::size_t i = g.at(x, y);
      if (g.kind[i] != Kind::kGround) continue;
      for (std::size_t k = 0; k < kNbr8.size(); k += 2) {  // each axis once (+/- pairs)
        const int dx = kNbr8[k].dx;
        const int dy = kNbr8[k].dy;
        if (!g.inside(x + dx, y + dy) || !g.inside(x - dx, y - dy)) continue;
        const std::size_t a = g.at(x - dx, y - dy);
        const std::size_t b = g.at(x + dx, y + dy);
        if (g.kind[a] != Kind::kGround || g.kind[b] != Kind::kGround) continue;
        const int lo = std::min(g.row[a], g.row[b]);
        const int hi = std::max(g.row[a], g.row[b]);
        if (hi - lo > g.step_rows && g.row[i] > lo && g.row[i] < hi) {
          faces.push_back(i);
          break;
        }
      }
    }
  }
  for (std::size_t i : faces) g.kind[i] = Kind::kFace;
  g.compute_links();
  return g;
}

// Multi-source geodesic distance over ground cells (Dial's algorithm, weights 10/14), moving
// only between cells on one surface (no step) and only into cells where allowed(j) (or from i
// into j where allowed(i, j)).
class Geodesic {
 public:
  explicit Geodesic(const Ground& g)
      : g_(g),
        dist_(static_cast<std::size_t>(g.w * g.h), kInf),
        source_(static_cast<std::size_t>(g.w * g.h), 0) {}

  /// Per cell reached by the last run(): the seed whose wave reached it first.
  [[nodiscard]] const std::vector<std::size_t>& source() const { return source_; }
  /// The distances of the last run() (kInf where it did not reach).
  [[nodiscard]] const std::vector<int>& run_result() const { return dist_; }
  /// The cells the last run() reached.
  [[nodiscard]] const std::vector<std::size_t>& reached() const { return touched_; }

  template <class Allowed>
  const std::vector<int>& run(const std::vector<std::size_t>& seeds, int max_dist,
                              Allowed allowed) {
    for (std::size_t i : touched_) dist_[i] = kInf;
    touched_.clear();
    for (auto& b : buckets_) b.clear();
    for (std::size_t s : seeds) {
      if (dist_[s] == 0) continue;
      dist_[s] = 0;
      source_[s] = s;
      touched_.push_back(s);
      buckets_[0].push_back(s);
    }
    std::size_t pending = seeds.size();
    for (int d = 0; pending > 0 && d <= max_dist; ++d) {
      auto& bucket = buckets_[static_cast<std::size_t>(d % kBuckets)];
      for (std::size_t b = 0; b < bucket.size(); ++b) {
        const std::size_t i = bucket[b];
        --pending;
        if (dist_[i] != d) continue;
        const int x = static_cast<int>(i % static_cast<std::size_t>(g_.w));
        const int y = static_cast<int>(i / static_cast<std::size_t>(g_.w));
        for (std::size_t k = 0; k < kNbr8.size(); ++k) {
          if (!g_.linked(i, k)) continue;
          const Nbr& nb = kNbr8[k];
          const std::size_t j = g_.at(x + nb.dx, y + nb.dy);
          const int nd = d + nb.w;
          if (nd >= dist_[j] || nd > max_dist) continue;
          if constexpr (std::is_invocable_v<Allowed, std::size_t, std::size_t>) {
            if (!allowed(i, j)) continue;
          } else {
            if (!allowed(j)) continue;
          }
          if (dist_[j] == kInf) touched_.push_back(j);
          dist_[j] = nd;
          source_[j] = source_[i];
          buckets_[static_cast<std::size_t>(nd % kBuckets)].push_back(j);
          ++pending;
        }
      }
      bucket.clear();
    }
    return dist_;
  }

 private:
  static constexpr int kBuckets = 16;  // > the largest edge weight
  const Ground& g_;
  std::vector<int> dist_;
  std::vector<std::size_t> source_;
  std::vector<std::size_t> touched_;
  std::array<std::vector<std::size_t>, kBuckets> buckets_;
};

int floor_div(int a, int b) {
  return a >= 0 ? a / b : -((-a + b - 1) / b);
}

// Least-squares plane h = a·x + b·y + c over cells; returns (a, b) in metres per metre.
struct PlaneFit {
  double sx = 0, sy = 0, sz = 0, sxx = 0, syy = 0, sxy = 0, sxz = 0, syz = 0, n = 0;
  void add(double x, double y, double z) {
    sx += x;
    sy += y;
    sz += z;
    sxx += x * x;
    syy += y * y;
    sxy += x * y;
    sxz += x * z;
    syz += y * z;
    n += 1;
  }
  bool solve(double& a, double& b) const {
    if (n < 3) return false;
    const double mx = sx / n;
    const double my = sy / n;
    const double mz = sz / n;
    const double cxx = sxx / n - mx * mx;
    const double cyy = syy / n - my * my;
    const double cxy = sxy / n - mx * my;
    const double cxz = sxz / n - mx * mz;
    const double cyz = syz / n - my * mz;
    const double det = cxx * cyy - cxy * cxy;
    if (std::abs(det) < 1e-12) return false;
    a = (cxz * cyy - cyz * cxy) / det;
    b = (cyz * cxx - cxz * cxy) / det;
    return true;
  }
};

struct Classifier {
  const VoxelColumns& cols;
  const TraverseOptions& o;
  Ground& g;
  double r;
  int m;     // layer spacing in voxel rows
  double d;  // layer spacing, metres
  std::vector<CellReason> reason;
  std::vector<float> alpha;  // radians, NaN where no closed stack
  std::vector<float> height;

  Classifier(const VoxelColumns& c, const TraverseOptions& opt, Ground& gr)
      : cols(c), o(opt), g(gr), r(c.resolution()) {
    m = std::max(
        1, static_cast<int>(std::lround((o.layer_spacing_m > 0 ? o.layer_spacing_m : r) / r)));
    d = m * r;
  }

  [[nodiscard]] std::size_t size() const { return g.kind.size(); }
  // The floor is the lowest surface of the storey: a patch of it one row lower (a surface on a
  // voxel boundary, seen at a grazing angle) is floor, not a contour.
  [[nodiscard]] int level(std::size_t i) const {
    return std::max(0, floor_div(g.row[i] - g.base_row, m));
  }
  void cell_xy(std::size_t i, int& x, int& y) const {
    x = static_cast<int>(i % static_cast<std::size_t>(g.w));
    y = static_cast<int>(i / static_cast<std::size_t>(g.w));
  }
  // Calls f(j) for each 8-neighbour j of cell i inside the grid.
  template <class F>
  void for_each_nbr8(std::size_t i, F f) const {
    int x = 0;
    int y = 0;
    cell_xy(i, x, y);
    for (const Nbr& nb : kNbr8) {
      if (g.inside(x + nb.dx, y + nb.dy)) f(g.at(x + nb.dx, y + nb.dy));
    }
  }

  // Eqs. (1)-(2) over stacks of N layers: alpha[i] = the steepest stack through cell i.
  void slopes() {
    const std::size_t n = size();
    alpha.assign(n, std::nanf(""));
    int lmin = std::numeric_limits<int>::max();
    int lmax = std::numeric_limits<int>::min();
    for (std::size_t i = 0; i < n; ++i) {
      if (!g.ground(i)) continue;
      lmin = std::min(lmin, level(i));
      lmax = std::max(lmax, level(i));
    }
    if (lmin > lmax) return;
    const int span = o.layers - 1;
    const int max_dist = static_cast<int>(std::ceil(o.max_slope_search_m / r)) * kOrtho;
    Geodesic below(g);
    Geodesic above(g);
    std::vector<std::size_t> seeds_lo;
    std::vector<std::size_t> seeds_hi;
    std::vector<std::uint8_t> seeded(n, 0);
    // A cell is on a slope only if its own level's band is: the band between the nearest lower
    // and the nearest higher level through it is at most kMaxLevelRun·d/tan(kMinSlope) wide. A
    // plateau (a platform top split between two voxel rows, the far part one row higher) is
    // one level wide over metres, and a stack through it would average its few centimetres
    // with the ramp below into a "gentle slope" across the whole platform.
    std::vector<std::uint8_t> on_slope(n, 0);
    {
      for (std::size_t i = 0; i < n; ++i) {
        if (!g.ground(i)) continue;
        for_each_nbr8(i, [&](std::size_t j) {
          if (!g.joined(i, j)) return;
          if (level(j) < level(i)) seeds_lo.push_back(i);
          if (level(j) > level(i)) seeds_hi.push_back(i);
        });
      }
      const int band = static_cast<int>(std::ceil(d / std::tan(kMinSlopeRad) / r)) * kOrtho;
      const auto same_level = [&](std::size_t i, std::size_t j) { return level(i) == level(j); };
      const auto& dl = below.run(seeds_lo, band, same_level);
      const auto& dh = above.run(seeds_hi, band, same_level);
      for (std::size_t i = 0; i < n; ++i) {
        if (dl[i] != kInf && dh[i] != kInf && dl[i] + dh[i] <= band) on_slope[i] = 1;
      }
      seeds_lo.clear();
      seeds_hi.clear();
    }
    for (int L = lmin + 1; L + span <= lmax; ++L) {
      const int top = L + span;  // contour of the stack's top layer
      const auto in_band = [&](std::size_t i) {
        const int lv = level(i);
        return lv >= L && lv < top;
      };
      seeds_lo.clear();
      seeds_hi.clear();
      // Seeds: cells just outside the band on either side, joined to a band cell.
      for (std::size_t i = 0; i < n; ++i) {
        if (!g.ground(i) || !in_band(i)) continue;
        for_each_nbr8(i, [&](std::size_t j) {
          if (!g.joined(i, j) || seeded[j] != 0) return;
          const int lv = level(j);
          if (lv < L) {
            seeds_lo.push_back(j);
            seeded[j] = 1;
          } else if (lv >= top) {
            seeds_hi.push_back(j);
            seeded[j] = 1;
          }
        });
      }
      for (std::size_t s : seeds_lo) seeded[s] = 0;
      for (std::size_t s : seeds_hi) seeded[s] = 0;
      if (seeds_lo.empty() || seeds_hi.empty()) continue;
      const auto& dlo = below.run(seeds_lo, max_dist, in_band);
      const auto& dhi = above.run(seeds_hi, max_dist, in_band);
      const double rise = span * d;
      for (std::size_t i = 0; i < n; ++i) {
        if (dlo[i] == kInf || dhi[i] == kInf || !g.ground(i) || !in_band(i)) continue;
        if (on_slope[i] == 0) continue;
        if (dlo[i] + dhi[i] > max_dist) continue;
        // Centre-to-centre distance between the last cell below and the first above the stack,
        // minus one cell: the contours run between cells.
        const double l = std::max((dlo[i] + dhi[i]) / static_cast<double>(kOrtho) * r - r, 1e-3);
        const auto a = static_cast<float>(std::atan(rise / l));
        if (std::isnan(alpha[i]) || a > alpha[i]) alpha[i] = a;
      }
    }
  }

  void run() {
    const std::size_t n = size();
    reason.assign(n, CellReason::kUnknown);
    for (std::size_t i = 0; i < n; ++i) {
      if (g.kind[i] == Kind::kObstacle) reason[i] = CellReason::kObstacle;
      if (g.kind[i] == Kind::kFace) reason[i] = CellReason::kStep;
      if (g.kind[i] == Kind::kGround) reason[i] = CellReason::kFree;
    }
    slopes();
    const auto theta = static_cast<float>(o.theta_rad);
    std::vector<std::uint8_t> steep(n, 0);
    std::vector<std::uint8_t> gentle(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (std::isnan(alpha[i])) continue;
      (alpha[i] >= theta ? steep : gentle)[i] = 1;
    }
    std::vector<std::uint8_t> narrow(n, 0);
    narrow_patches(narrow);
    std::vector<std::uint8_t> tread(n, 0);
    std::vector<std::uint8_t> step(n, 0);
    std::vector<std::uint8_t> stair_top(n, 0);
    steps(tread, step, stair_top);
    // Stairs are not slopes: keep them out of the slope regions (their stacks can read gentle
    // between risers).
    for (std::size_t i = 0; i < n; ++i) {
      if (tread[i] != 0 || narrow[i] != 0) gentle[i] = steep[i] = 0;
    }
    // Cells already untraversable for another reason: a slope's side that reads as a step,
    // steep or stairs is an edge without the band.
    std::vector<std::uint8_t> blocked(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      blocked[i] = static_cast<std::uint8_t>(
          g.kind[i] == Kind::kObstacle || g.kind[i] == Kind::kFace || tread[i] != 0 ||
          narrow[i] != 0 || steep[i] != 0 || step[i] != 0 || stair_top[i] != 0);
    }
    std::vector<std::uint8_t> slope_edge(n, 0);
    slope_regions(gentle, steep, blocked, slope_edge);

    for (std::size_t i = 0; i < n; ++i) {
      if (!g.ground(i)) continue;
      if (tread[i] != 0) {
        reason[i] = CellReason::kStairs;
      } else if (narrow[i] != 0) {
        reason[i] = CellReason::kNarrowPatch;
      } else if (steep[i] != 0) {
        reason[i] = CellReason::kSteep;
      } else if (stair_top[i] != 0) {
        reason[i] = CellReason::kStairTop;
      } else if (step[i] != 0) {
        reason[i] = CellReason::kStep;
      } else if (slope_edge[i] != 0) {
        reason[i] = CellReason::kSlopeEdge;
      } else if (gentle[i] != 0) {
        reason[i] = CellReason::kSlope;
      }
    }
  }

  // Cliff-bounded surface patches that cannot hold the robot's footprint (stair treads, small
  // box tops): components of ground joined without steps, whose largest distance to a step or
  // an obstacle is below the footprint radius.
  void narrow_patches(std::vector<std::uint8_t>& narrow) {
    const std::size_t n = size();
    std::vector<std::uint8_t> boundary(n, 0);
    for (std::size_t i = 0; i < n; ++i) {
      if (g.kind[i] == Kind::kObstacle || g.kind[i] == Kind::kFace) {
        boundary[i] = 1;
        continue;
      }
      if (!g.ground(i)) continue;
      for_each_nbr8(i, [&](std::size_t j) {
        if (g.ground(j) && !g.joined(i, j)) boundary[i] = 1;
      });
    }
    DistanceField df(cols.geometry());
    df.compute_from_mask(boundary.data());
    std::vector<int> comp(n, -1);
    std::vector<std::size_t> stack;
    std::vector<std::size_t> members;
    int next = 0;
    for (std::size_t s = 0; s < n; ++s) {
      if (!g.ground(s) || comp[s] >= 0) continue;
      flood8(s, next++, comp, stack, members,
             [&](std::size_t i, std::size_t j) { return g.joined(i, j); });
      float widest = 0.0f;
      for (std::size_t i : members) widest = std::max(widest, df.data()[i]);
      // The disc reaches half a cell past the boundary cell's centre.
      if (static_cast<double>(widest) + 0.5 * r < o.footprint_radius_m) {
        for (std::size_t i : members) narrow[i] = 1;
      }
    }
  }

  // Steps. A step is where the ground drops by more than max_step from a cell to its neighbour
  // or to the cell after it (a one-cell strip of intermediate height along a face does not hide
  // the step); the higher cell is a drop-top, the lower one a rise-foot. Treads: ground between
  // a drop-top and a rise-foot of its own surface closer than the footprint's diameter (the
  // robot fits on neither side of such a stair), the two falling the same way with the foot
  // behind the top: on a staircase the rise is behind the tread and the drop ahead of it.
  // Bands: step_edge_band_m on the upper side of every drop, stair_top_band_m where the drop
  // lands on a tread (the top of a staircase).
  void steps(std::vector<std::uint8_t>& tread, std::vector<std::uint8_t>& step,
             std::vector<std::uint8_t>& stair_top) {
    const std::size_t n = size();
    std::vector<std::uint8_t> drop_top(n, 0);
    std::vector<std::uint8_t> rise_foot(n, 0);
    std::vector<std::pair<std::size_t, std::size_t>> pairs;  // (upper, lower)
    // Per drop-top and per rise-foot: the sum of its steps' fall directions (upper to lower).
    std::vector<std::array<int, 2>> fall_top(n, {0, 0});
    std::vector<std::array<int, 2>> fall_foot(n, {0, 0});
    for (int y = 0; y < g.h; ++y) {
      for (int x = 0; x < g.w; ++x) {
        const std::size_t i = g.at(x, y);
        if (!g.ground(i)) continue;
        for (std::size_t k = 0; k < kNbr8.size(); ++k) {
          const int dx = kNbr8[k].dx;
          const int dy = kNbr8[k].dy;
          for (int reach = 1; reach <= 2; ++reach) {
            if (!g.inside(x + reach * dx, y + reach * dy)) break;
            const std::size_t j = g.at(x + reach * dx, y + reach * dy);
            if (!g.ground(j)) continue;
            if (g.row[i] - g.row[j] > g.step_rows) {
              drop_top[i] = 1;
              rise_foot[j] = 1;
              pairs.emplace_back(i, j);
              fall_top[i][0] += dx;
              fall_top[i][1] += dy;
              fall_foot[j][0] += dx;
              fall_foot[j][1] += dy;
              break;
            }
          }
        }
      }
    }
    std::vector<std::size_t> tops;
    std::vector<std::size_t> feet;
    for (std::size_t i = 0; i < n; ++i) {
      if (drop_top[i] != 0) tops.push_back(i);
      if (rise_foot[i] != 0) feet.push_back(i);
    }
    const auto all = [](std::size_t) { return true; };
    const int diameter = static_cast<int>(std::lround(2.0 * o.footprint_radius_m / r * kOrtho));
    Geodesic geo(g);
    // Distances along the seeds' own surface level (within a step of the seed's height), so
    // that a rise's foot on the floor does not reach round the end of a ramp's side drop. A
    // tread is between a drop-top and a rise-foot of one surface: the two within a step of each
    // other's height. A ramp's low side, where its drop to the floor grows from one step to two,
    // has cells within a step of both a drop-top (two rows up) and that drop's own foot (on the
    // floor): not a tread, since the top and the foot are a step apart.
    //
    // A tread lies between a drop-top (its edge ahead) and a rise-foot (its edge behind) whose
    // steps fall the same way, the foot behind the top: on a staircase falling along d, the
    // foot lies from the top against d. Tops and feet are grouped by row and by the octant of
    // their fall (kNoFall: steps that cancel out), so that the nearest top is one of the tread's
    // own front edge rather than its side; groups pair when their rows are within a step and
    // their octants within 45 degrees. Along a slope's side the two kinds of edge lie side by
    // side instead: where a tilted floor beside a ramp crosses a voxel row, the ramp's side
    // drops two rows to the floor on one side of the contour and rises two rows from it on the
    // other, both falling away from the ramp (its cells between them read as a tread,
    // TraverseRobustness).
    constexpr int kNoFall = 8;
    const auto octant = [](const std::array<int, 2>& f) {
      if (f[0] == 0 && f[1] == 0) return kNoFall;
      const double a = std::atan2(static_cast<double>(f[1]), static_cast<double>(f[0]));
      return static_cast<int>((std::lround(a / (std::numbers::pi / 4.0)) + 8) % 8);
    };
    const auto unit = [](int oct) -> std::array<double, 2> {
      if (oct == kNoFall) return {0.0, 0.0};
      return {std::cos(oct * std::numbers::pi / 4.0), std::sin(oct * std::numbers::pi / 4.0)};
    };
    const auto compatible = [](int a, int b) {
      if (a == kNoFall || b == kNoFall) return true;
      const int diff = std::abs(a - b) % 8;
      return std::min(diff, 8 - diff) <= 1;
    };
    const auto xy = [&](std::size_t i) {
      std::array<int, 2> c{};
      cell_xy(i, c[0], c[1]);
      return c;
    };
    const auto foot_behind_top = [&](std::size_t t, std::size_t f, int ot, int of) {
      if (t == f) return true;
      const auto [ax, ay] = unit(ot);
      const auto [bx, by] = unit(of);
      const double fx = ax + bx;
      const double fy = ay + by;
      const double fl = std::hypot(fx, fy);
      if (fl < 1e-9) return true;  // no fall direction to compare with
      const auto [txi, tyi] = xy(t);
      const auto [fxi, fyi] = xy(f);
      const double vx = fxi - txi;
      const double vy = fyi - tyi;
      // Within 60 degrees of the way back up the fall.
      return -(vx * fx + vy * fy) > 0.5 * std::hypot(vx, vy) * fl;
    };
    using Group = std::pair<int, int>;  // (row, fall octant)
    const auto groups = [&](const std::vector<std::size_t>& seeds,
                            const std::vector<std::array<int, 2>>& fall) {
      std::map<Group, std::vector<std::size_t>> out;
      for (std::size_t i : seeds) out[{g.row[i], octant(fall[i])}].push_back(i);
      return out;
    };
    const auto top_groups = groups(tops, fall_top);
    const auto foot_groups = groups(feet, fall_foot);
    Geodesic geo_foot(g);
    const auto run_group = [&](Geodesic& on, const std::vector<std::size_t>& seeds, int z) {
      on.run(seeds, diameter, [&](std::size_t j) { return std::abs(g.row[j] - z) <= g.step_rows; });
    };
    for (const auto& [tk, tseeds] : top_groups) {
      const auto [zt, ot] = tk;
      run_group(geo, tseeds, zt);
      const std::vector<int>& dt = geo.run_result();
      const std::vector<std::size_t>& st = geo.source();
      for (const auto& [fk, fseeds] : foot_groups) {
        const auto [zf, of] = fk;
        if (std::abs(zf - zt) > g.step_rows || !compatible(ot, of)) continue;
        run_group(geo_foot, fseeds, zf);
        const std::vector<int>& df = geo_foot.run_result();
        const std::vector<std::size_t>& sf = geo_foot.source();
        for (std::size_t i : geo.reached()) {
          // Centre-to-centre between the edge cells, plus one cell: edge to edge.
          if (g.ground(i) && df[i] != kInf && dt[i] + df[i] + kOrtho < diameter &&
              foot_behind_top(st[i], sf[i], ot, of)) {
            tread[i] = 1;
          }
        }
      }
    }
    // Treads of a few cells are noise at the foot of a face, not a staircase to guard.
    std::vector<std::uint8_t> big_tread(n, 0);
    {
      std::vector<int> comp(n, -1);
      std::vector<std::size_t> stack;
      std::vector<std::size_t> members;
      int next = 0;
      for (std::size_t s0 = 0; s0 < n; ++s0) {
        if (tread[s0] == 0 || comp[s0] >= 0) continue;
        flood8(s0, next++, comp, stack, members,
               [&](std::size_t, std::size_t j) { return tread[j] != 0; });
        if (members.size() >= kMinSlopeCells) {
          for (std::size_t i : members) big_tread[i] = 1;
        }
      }
    }
    std::vector<std::size_t> drop;
    std::vector<std::size_t> stair;
    std::vector<std::uint8_t> onto_tread(n, 0);
    for (const auto& [hi, lo] : pairs) {
      if (big_tread[lo] != 0 && tread[hi] == 0) {
        onto_tread[hi] = 1;
      }
    }
    for (std::size_t i : tops) (onto_tread[i] != 0 ? stair : drop).push_back(i);
    const auto mark = [&](const std::vector<std::size_t>& seeds, double band_m,
                          std::vector<std::uint8_t>& out) {
      if (seeds.empty() || band_m <= 0.0) return;
      const int units = static_cast<int>(std::lround(band_m / r * kOrtho));
      const auto& dist = geo.run(seeds, units, all);
      for (std::size_t i = 0; i < n; ++i) {
        if (dist[i] < units) out[i] = 1;
      }
    };
    mark(drop, o.step_edge_band_m, step);
    mark(stair, o.stair_top_band_m, stair_top);
  }

  // The 8-connected component of `seed` over the cells joins(i, j) admits from a member i, each
  // labelled `id` in `label` (a labelled cell is not entered again). `members` receives the
  // component in visiting order; `stack` is scratch.
  template <class Joins>
  void flood8(std::size_t seed, int id, std::vector<int>& label, std::vector<std::size_t>& stack,
              std::vector<std::size_t>& members, Joins joins) const {
    members.clear();
    stack.push_back(seed);
    label[seed] = id;
    while (!stack.empty()) {
      const std::size_t i = stack.back();
      stack.pop_back();
      members.push_back(i);
      for_each_nbr8(i, [&](std::size_t j) {
        if (label[j] >= 0 || !joins(i, j)) return;
        label[j] = id;
        stack.push_back(j);
      });
    }
  }

  // A slope region under construction: its cells in `members` are the component itself
  // [0, n_core), then its downhill extension [n_core, n_downhill), then the uphill one.
  struct SlopeRegion {
    int id = 0;
    double ux = 0.0;  // uphill unit vector
    double uy = 0.0;
    double run_m = 0.0;  // one layer's run along the fall line
    std::size_t n_core = 0;
    std::size_t n_downhill = 0;
  };

  // Slope regions: components of gentle (or steep) stack cells, extended by one layer's run
  // along the fall line (gentle: downhill only, to the foot of the slope; steep: both ways);
  // the gentle regions' lateral boundary gets the side-edge band.
  void slope_regions(std::vector<std::uint8_t>& gentle, std::vector<std::uint8_t>& steep,
                     const std::vector<std::uint8_t>& blocked,
                     std::vector<std::uint8_t>& slope_edge) {
    const std::size_t n = size();
    std::vector<int> comp(n, -1);
    std::vector<int> region(n, -1);
    std::vector<std::size_t> stack;
    std::vector<std::size_t> members;
    Geodesic geo(g);
    int next = 0;
    for (int pass = 0; pass < 2; ++pass) {
      std::vector<std::uint8_t>& mask = pass == 0 ? gentle : steep;
      const bool is_steep = pass == 1;
      for (std::size_t s = 0; s < n; ++s) {
        if (mask[s] == 0 || comp[s] >= 0) continue;
        SlopeRegion sr;
        sr.id = next++;
        flood8(s, sr.id, comp, stack, members,
               [&](std::size_t i, std::size_t j) { return mask[j] != 0 && g.joined(i, j); });
        // Components of a few cells are noise on a surface, not a slope with sides and a foot.
        if (members.size() < kMinSlopeCells) continue;
        PlaneFit fit;
        for (std::size_t i : members) {
          int x = 0;
          int y = 0;
          cell_xy(i, x, y);
          fit.add(x * r, y * r, g.row[i] * r);
        }
        double a = 0;
        double b = 0;
        if (!fit.solve(a, b)) continue;
        const double grad = std::hypot(a, b);
        if (grad < 1e-3) continue;
        sr.ux = a / grad;
        sr.uy = b / grad;
        sr.run_m = std::min(d / grad, 1.0);
        for (std::size_t i : members) region[i] = sr.id;
        extend_along_fall_line(sr, gentle, steep, region, members);
        for (std::size_t i : members) mask[i] = 1;
        if (!is_steep) mark_side_band(sr, members, region, blocked, geo, slope_edge);
      }
    }
  }

  // Extends a region from its component's cells along the fall line, by one layer's run each
  // way. Gentle regions are extended uphill too, to the top of the slope (its last layer, in the
  // row of the surface it climbs to, is invisible to stacks as well: 0.36 m of the café's ramp
  // when its top lies 3 cm into that row); the part of that extension on the surface beyond the
  // top is flat ground of the same row, and gets no side edges there.
  void extend_along_fall_line(SlopeRegion& sr, const std::vector<std::uint8_t>& gentle,
                              const std::vector<std::uint8_t>& steep, std::vector<int>& region,
                              std::vector<std::size_t>& members) const {
    sr.n_core = members.size();
    for (int dir = -1; dir <= 1; dir += 2) {
      if (dir > 0) sr.n_downhill = members.size();
      // By index over the component's cells: the loop appends to `members`, which would
      // invalidate a range-for's iterators.
      for (std::size_t k = 0; k < sr.n_core; ++k) {
        const std::size_t i = members[k];
        int x = 0;
        int y = 0;
        cell_xy(i, x, y);
        std::size_t prev = i;
        for (int half_steps = 1; half_steps * 0.5 * r <= sr.run_m; ++half_steps) {
          const double t = half_steps * 0.5 * r;
          const int qx = static_cast<int>(std::floor(x + 0.5 + dir * sr.ux * t / r));
          const int qy = static_cast<int>(std::floor(y + 0.5 + dir * sr.uy * t / r));
          if (!g.inside(qx, qy)) break;
          const std::size_t q = g.at(qx, qy);
          if (q == prev) continue;
          if (!g.joined(prev, q)) break;
          if (region[q] == sr.id) {
            prev = q;
            continue;
          }
          if (region[q] >= 0 || gentle[q] != 0 || steep[q] != 0) break;
          // Downhill the ground must not rise, uphill not fall.
          if (dir < 0 ? g.row[q] > g.row[prev] : g.row[q] < g.row[prev]) break;
          region[q] = sr.id;
          members.push_back(q);
          prev = q;
        }
      }
    }
  }

  // How many of the band's `band_cells` a lateral side of member `m_i` already covers with
  // untraversable cells (band_cells when it has no lateral side). A side is a neighbour outside
  // the region across the fall line; for the uphill extension, one that is not ground of the
  // same surface (a side, not the plateau); for the downhill extension, one with no cell of the
  // region a few cells further out that way (a notch in the region's foot, where the extensions
  // of neighbouring rows reach the floor at different places, is not a side).
  [[nodiscard]] int side_cover(const SlopeRegion& sr, const std::vector<std::size_t>& members,
                               std::size_t m_i, const std::vector<int>& region,
                               const std::vector<std::uint8_t>& blocked, int band_cells) const {
    const std::size_t i = members[m_i];
    const bool uphill_part = m_i >= sr.n_downhill;
    const bool downhill_part = m_i >= sr.n_core && !uphill_part;
    int x = 0;
    int y = 0;
    cell_xy(i, x, y);
    int cover = band_cells;
    for (std::size_t k = 0; k < 4; ++k) {  // the 4-neighbours
      const Nbr& nb = kNbr8[k];
      if (std::abs(nb.dx * sr.ux + nb.dy * sr.uy) >= 0.5) continue;
      if (!g.inside(x + nb.dx, y + nb.dy)) {
        cover = 0;
        continue;
      }
      const std::size_t j = g.at(x + nb.dx, y + nb.dy);
      if (region[j] == sr.id) continue;
      if (uphill_part && g.joined(i, j)) continue;
      if (downhill_part && notch_beyond(sr.id, x, y, nb, region)) continue;
      // Blocked cells of the slope's own surface only (joined to it, ground): not a wall or the
      // floor beside a raised slope.
      int c = 0;
      std::size_t prev = i;
      while (c < band_cells) {
        const int qx = x + (c + 1) * nb.dx;
        const int qy = y + (c + 1) * nb.dy;
        if (!g.inside(qx, qy)) break;
        const std::size_t q = g.at(qx, qy);
        if (blocked[q] == 0 || !g.ground(q) || !g.joined(prev, q)) break;
        prev = q;
        ++c;
      }
      cover = std::min(cover, c);
    }
    return cover;
  }

  // Whether the region resumes 2..kNotchCells cells from (x, y) in direction nb.
  [[nodiscard]] bool notch_beyond(int id, int x, int y, const Nbr& nb,
                                  const std::vector<int>& region) const {
    for (int k = 2; k <= kNotchCells; ++k) {
      if (!g.inside(x + k * nb.dx, y + k * nb.dy)) return false;
      if (region[g.at(x + k * nb.dx, y + k * nb.dy)] == id) return true;
    }
    return false;
  }

  // The side-edge band of a gentle region, measured from the slope's actual side: cells outside
  // it that are already untraversable (its side reads as a step, steep or stairs there) count
  // towards the band's width.
  void mark_side_band(const SlopeRegion& sr, const std::vector<std::size_t>& members,
                      const std::vector<int>& region, const std::vector<std::uint8_t>& blocked,
                      Geodesic& geo, std::vector<std::uint8_t>& slope_edge) const {
    const int units = static_cast<int>(std::lround(o.slope_edge_band_m / r * kOrtho));
    if (units <= 0) return;
    const int band_cells = (units + kOrtho - 1) / kOrtho;
    // Seeds by how much of the band their side already covers: each gets the rest.
    std::vector<std::vector<std::size_t>> edge(static_cast<std::size_t>(band_cells));
    for (std::size_t m_i = 0; m_i < members.size(); ++m_i) {
      const int cover = side_cover(sr, members, m_i, region, blocked, band_cells);
      if (cover < band_cells) edge[static_cast<std::size_t>(cover)].push_back(members[m_i]);
    }
    for (int c = 0; c < band_cells; ++c) {
      const auto& seeds = edge[static_cast<std::size_t>(c)];
      const int reach = units - c * kOrtho;
      if (seeds.empty() || reach <= 0) continue;
      const auto& dist = geo.run(seeds, reach, [&](std::size_t j) { return region[j] == sr.id; });
      for (std::size_t i : members) {
        if (dist[i] < reach) slope_edge[i] = 1;
      }
    }
  }

  // Ground heights for the costmap: the top voxel's centre, averaged over same-surface cells
  // of a 5x5 window.
  void ground_heights() {
    const std::size_t n = size();
    height.assign(n, std::nanf(""));
    for (int y = 0; y < g.h; ++y) {
      for (int x = 0; x < g.w; ++x) {
        const std::size_t i = g.at(x, y);
        if (!g.ground(i)) continue;
        double sum = 0;
        int k = 0;
        for (int dy = -2; dy <= 2; ++dy) {
          for (int dx = -2; dx <= 2; ++dx) {
            if (!g.inside(x + dx, y + dy)) continue;
            const std::size_t j = g.at(x + dx, y + dy);
            if (!g.ground(j) || std::abs(g.row[j] - g.row[i]) > g.step_rows) continue;
            sum += cols.row_centre_m(g.row[j]);
            ++k;
          }
        }
        height[i] = static_cast<float>(sum / k);
      }
    }
  }
};

std::vector<LayerMap> cut_layers(const VoxelColumns& cols, const Ground& g, int m, int count) {
  std::vector<LayerMap> layers;
  const std::size_t n = cols.geometry().size();
  for (int L = 0; L < count; ++L) {
    LayerMap lm;
    const int lo = g.base_row + 1 + L * m;
    const int hi = lo + m;
    lm.z_min_m = cols.row_bottom_m(lo);
    lm.z_max_m = cols.row_bottom_m(hi);
    lm.grid = OccupancyGrid(cols.geometry(), cell::kUnknown);
    for (std::size_t i = 0; i < n; ++i) {
      const std::uint8_t* c = cols.column(i);
      bool free = false;
      bool occ = false;
      for (int z = std::max(lo, 0); z < std::min(hi, cols.rows()); ++z) {
        occ = occ || c[z] == voxel::kOccupied;
        free = free || c[z] == voxel::kFree;
      }
      lm.grid.data()[i] = occ ? cell::kOccupied : (free ? cell::kFree : cell::kUnknown);
    }
    layers.push_back(std::move(lm));
  }
  return layers;
}

// The comparison method: a 2.5D elevation map (top occupied voxel below robot height) with a
// slope threshold (plane fit over a square window) and a step threshold (8-neighbours).
void heightmap_method(const VoxelColumns& cols, const TraverseOptions& o, const Ground& g,
                      std::vector<CellReason>& reason, std::vector<float>& height,
                      std::vector<float>& slope) {
  const double r = cols.resolution();
  const std::size_t n = cols.geometry().size();
  const int robot_rows = static_cast<int>(std::ceil(o.robot_height_m / r - 1e-6));
  const int cap = std::min(cols.rows() - 1, g.base_row + robot_rows);
  std::vector<int> elev(n, kNoRow);
  for (std::size_t i = 0; i < n; ++i) {
    const std::uint8_t* c = cols.column(i);
    for (int z = cap; z >= 0; --z) {
      if (c[z] == voxel::kOccupied) {
        elev[i] = z;
        break;
      }
    }
  }
  const int w = g.w;
  const int h = g.h;
  const int win = std::max(1, static_cast<int>(std::lround(o.heightmap_window_m / r)));
  // Integral images of the plane-fit sums (cell coordinates relative to the window centre
  // are recovered from the absolute ones).
  const std::size_t W = static_cast<std::size_t>(w) + 1;
  std::array<std::vector<double>, 9> S;
  for (auto& s : S) s.assign(W * static_cast<std::size_t>(h + 1), 0.0);
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = g.at(x, y);
      double v[9] = {0, 0, 0, 0, 0, 0, 0, 0, 0};
      if (elev[i] != kNoRow) {
        const double z = elev[i] * r;
        v[0] = 1;
        v[1] = x;
        v[2] = y;
        v[3] = z;
        v[4] = x * static_cast<double>(x);
        v[5] = y * static_cast<double>(y);
        v[6] = x * static_cast<double>(y);
        v[7] = x * z;
        v[8] = y * z;
      }
      const std::size_t a = static_cast<std::size_t>(y + 1) * W + static_cast<std::size_t>(x + 1);
      for (std::size_t k = 0; k < 9; ++k) {
        S[k][a] = v[k] + S[k][a - 1] + S[k][a - W] - S[k][a - W - 1];
      }
    }
  }
  const auto box = [&](std::size_t k, int x0, int y0, int x1, int y1) {
    const auto& s = S[k];
    const auto A = [&](int x, int y) {
      return s[static_cast<std::size_t>(y) * W + static_cast<std::size_t>(x)];
    };
    return A(x1 + 1, y1 + 1) - A(x0, y1 + 1) - A(x1 + 1, y0) + A(x0, y0);
  };
  const int min_cells = (2 * win + 1) * (2 * win + 1) / 3;
  for (int y = 0; y < h; ++y) {
    for (int x = 0; x < w; ++x) {
      const std::size_t i = g.at(x, y);
      if (elev[i] == kNoRow) {
        reason[i] = CellReason::kUnknown;
        continue;
      }
      height[i] = static_cast<float>(cols.row_centre_m(elev[i]));
      bool is_step = false;
      for (const Nbr& nb : kNbr8) {
        if (!g.inside(x + nb.dx, y + nb.dy)) continue;
        const int e = elev[g.at(x + nb.dx, y + nb.dy)];
        if (e != kNoRow && std::abs(e - elev[i]) > g.step_rows) is_step = true;
      }
      const int x0 = std::max(0, x - win);
      const int y0 = std::max(0, y - win);
      const int x1 = std::min(w - 1, x + win);
      const int y1 = std::min(h - 1, y + win);
      PlaneFit f;
      f.n = box(0, x0, y0, x1, y1);
      f.sx = box(1, x0, y0, x1, y1) * r;
      f.sy = box(2, x0, y0, x1, y1) * r;
      f.sz = box(3, x0, y0, x1, y1);
      f.sxx = box(4, x0, y0, x1, y1) * r * r;
      f.syy = box(5, x0, y0, x1, y1) * r * r;
      f.sxy = box(6, x0, y0, x1, y1) * r * r;
      f.sxz = box(7, x0, y0, x1, y1) * r;
      f.syz = box(8, x0, y0, x1, y1) * r;
      double a = 0;
      double b = 0;
      float s = 0.0f;
      if (f.n >= min_cells && f.solve(a, b)) s = static_cast<float>(std::atan(std::hypot(a, b)));
      slope[i] = s;
      if (is_step) {
        reason[i] = CellReason::kStep;
      } else if (static_cast<double>(s) >= o.theta_rad) {
        reason[i] = CellReason::kSteep;
      } else {
        reason[i] = CellReason::kFree;
      }
    }
  }
}

bool untraversable(CellReason r) {
  return r != CellReason::kFree && r != CellReason::kSlope && r != CellReason::kUnknown;
}

}  // namespace

core::Expected<TraversableMap> build_traversable_map(const octomap::OcTree& tree,
                                                     const TraverseOptions& o) {
  if (const auto why = o.validate(tree.getResolution()); !why.empty()) {
    return core::Error{"traverse options: " + why};
  }
  const auto t0 = Clock::now();
  auto cols_or = VoxelColumns::extract(tree, o.min_z_m, o.max_z_m);
  if (!cols_or) return core::Error{cols_or.error()};
  const VoxelColumns& cols = *cols_or;
  TraversableMap out;
  out.method = o.method;
  out.stats.extract_ms = ms_since(t0);
  const auto t1 = Clock::now();

  Ground g = analyse_columns(cols, o);
  const std::size_t n = cols.geometry().size();
  if (std::none_of(g.kind.begin(), g.kind.end(), [](Kind k) { return k == Kind::kGround; })) {
    return core::Error{"octree has no observed ground (no occupied voxel with free space above)"};
  }
  Classifier cls(cols, o, g);
  out.stats.base_height_m = cols.row_bottom_m(g.base_row + 1);
  out.stats.layer_spacing_m = cls.d;
  const int levels = floor_div(g.max_row - g.base_row, cls.m) + 1;
  out.layers = cut_layers(cols, g, cls.m, std::max(o.layers, levels));

  out.ground.geometry = cols.geometry();
  out.ground.height_m.assign(n, std::nanf(""));
  out.ground.slope_rad.assign(n, std::nanf(""));
  if (o.method == TraverseMethod::kLayers) {
    cls.run();
    cls.ground_heights();
    out.reason = std::move(cls.reason);
    out.ground.height_m = std::move(cls.height);
    for (std::size_t i = 0; i < n; ++i) {
      if (!g.ground(i)) continue;
      out.ground.slope_rad[i] = std::isnan(cls.alpha[i]) ? 0.0f : cls.alpha[i];
    }
  } else {
    out.reason.assign(n, CellReason::kUnknown);
    heightmap_method(cols, o, g, out.reason, out.ground.height_m, out.ground.slope_rad);
  }

  out.grid = OccupancyGrid(cols.geometry(), cell::kUnknown);
  for (std::size_t i = 0; i < n; ++i) {
    const CellReason r = out.reason[i];
    if (r == CellReason::kUnknown) {
      ++out.stats.cells_unknown;
    } else if (untraversable(r)) {
      out.grid.data()[i] = cell::kOccupied;
      ++out.stats.cells_occupied;
    } else {
      out.grid.data()[i] = cell::kFree;
      ++out.stats.cells_free;
    }
  }
  out.stats.classify_ms = ms_since(t1);
  return out;
}

}  // namespace incline::maps
