#include "core/planning/footprint_map.h"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstring>
#include <limits>

namespace incline::core::planning {
namespace {

// Squared distances between cell centres are integers in grid units; the field stores them as
// float metres. Rounding the square back recovers the integer exactly well past any footprint
// radius, so the threshold test below has no float fuzz: a blocked cell exactly one radius
// away blocks, one a hair farther does not.
constexpr double kTieTolerance = 1e-6;
constexpr double kSqrt2 = 1.4142135623730951;

// The jump allowed from a cell whose centre is `clear_cells` from the footprint boundary:
// a point p in the cell and a cell touched at x, |x - p| <= s, have centres at most
// s + sqrt(2) apart, so s < clear - sqrt(2) keeps every touched cell free.
std::uint8_t skip_for(double clear_cells, int max_skip) noexcept {
  const double s = std::floor(clear_cells - kSqrt2 - 1e-9);
  if (!(s >= 1.0)) return 0;
  return static_cast<std::uint8_t>(std::min<double>(s, max_skip));
}

}  // namespace

const char* to_string(PointValidity v) noexcept {
  switch (v) {
    case PointValidity::kFree:
      return "free";
    case PointValidity::kOutsideMap:
      return "outside the map";
    case PointValidity::kOccupied:
      return "in an occupied cell";
    case PointValidity::kUnknown:
      return "in unknown space";
    case PointValidity::kTooClose:
      return "too close to an obstacle for the footprint";
  }
  return "?";
}

const char* to_string(MapStatus s) noexcept {
  switch (s) {
    case MapStatus::kOk:
      return "ok";
    case MapStatus::kEmptyMap:
      return "the map has no cells";
    case MapStatus::kBadResolution:
      return "the map resolution is not a positive number";
    case MapStatus::kBadRadius:
      return "the footprint radius is negative or not finite";
    case MapStatus::kGeometryMismatch:
      return "the distance field does not match the map";
    case MapStatus::kFieldNotBlocking:
      return "the distance field was not computed with occupied and unknown cells as obstacles";
  }
  return "?";
}

MapStatus FootprintMap::set_map(const maps::OccupancyGrid& grid) {
  if (grid.width() <= 0 || grid.height() <= 0) return MapStatus::kEmptyMap;
  maps::DistanceField field(grid.geometry());
  field.compute(grid, maps::DistanceFieldOptions{.unknown_is_obstacle = true});
  return set_map(grid, field);
}

MapStatus FootprintMap::set_map(const maps::OccupancyGrid& grid, const maps::DistanceField& field) {
  const auto& g = grid.geometry();
  if (g.width <= 0 || g.height <= 0) return MapStatus::kEmptyMap;
  if (!std::isfinite(g.resolution_m) || g.resolution_m <= 0.0) return MapStatus::kBadResolution;
  if (!std::isfinite(options_.footprint_radius_m) || options_.footprint_radius_m < 0.0) {
    return MapStatus::kBadRadius;
  }
  if (!(field.geometry() == g)) return MapStatus::kGeometryMismatch;
  // Planning treats unknown as blocked: a field computed otherwise (e.g. AMCL's) would let the
  // robot plan through unknown space.
  for (std::size_t i = 0; i < g.size(); ++i) {
    const auto v = grid.data()[i];
    if ((v < 0 || v >= 50) && field.data()[i] != 0.0f) return MapStatus::kFieldNotBlocking;
  }

  geometry_ = g;
  cos_yaw_ = std::cos(g.origin.yaw_rad);
  sin_yaw_ = std::sin(g.origin.yaw_rad);
  const double r_cells = options_.footprint_radius_m / g.resolution_m;
  radius_cells_ = r_cells;
  radius_cells_sq_ = r_cells * r_cells + kTieTolerance;
  radius_cells_floor_ = static_cast<int>(std::floor(std::sqrt(radius_cells_sq_)));
  const int max_skip = std::clamp(options_.max_skip_cells, 0, 255);

  const std::size_t n = g.size();
  raw_ = grid.data();
  static_distance_m_ = field.data();
  static_blocked_.assign(n, 1);
  blocked_.assign(n, 1);
  static_skip_.assign(n, 0);
  skip_.assign(n, 0);
  overlay_.assign(n, 0);
  // The jumps an overlay obstacle allows around it depend only on the offset: tabulate them.
  skip_stamp_r_ = static_cast<int>(std::ceil(r_cells + kSqrt2 + max_skip + 1.0));
  const int side = 2 * skip_stamp_r_ + 1;
  skip_stamp_.assign(static_cast<std::size_t>(side) * static_cast<std::size_t>(side), 0);
  for (int dy = -skip_stamp_r_; dy <= skip_stamp_r_; ++dy) {
    for (int dx = -skip_stamp_r_; dx <= skip_stamp_r_; ++dx) {
      skip_stamp_[static_cast<std::size_t>((dy + skip_stamp_r_) * side + dx + skip_stamp_r_)] =
          skip_for(std::sqrt(static_cast<double>(dx * dx + dy * dy)) - r_cells, max_skip);
    }
  }
  labels_.assign(n, 0);
  queue_.assign(n, 0);
  comp_cells_.assign(n, 0);
  comp_offset_.assign(n + 2, 0);

  const double inv_res = 1.0 / g.resolution_m;
  for (int cy = 0; cy < g.height; ++cy) {
    for (int cx = 0; cx < g.width; ++cx) {
      const std::size_t i = index(cx, cy);
      bool blocked = false;
      double clear = std::numeric_limits<double>::infinity();  // centre to nearest obstacle
      const float d = static_distance_m_[i];
      if (std::isfinite(d)) {
        const double dc = static_cast<double>(d) * inv_res;
        const double k = std::round(dc * dc);
        blocked = k <= radius_cells_sq_;
        clear = std::sqrt(k);
      }
      // Off the map counts as unknown: the nearest outside cell centre is one cell past the
      // border.
      const int edge = std::min(std::min(cx + 1, cy + 1), std::min(g.width - cx, g.height - cy));
      if (static_cast<double>(edge) * edge <= radius_cells_sq_) blocked = true;
      clear = std::min(clear, static_cast<double>(edge));
      static_blocked_[i] = blocked ? 1 : 0;
      static_skip_[i] = blocked ? 0 : skip_for(clear - r_cells, max_skip);
    }
  }
  find_narrow_cells();
  // Process-wide, so a new map in a FootprintMap at a recycled address never matches an old one.
  static std::atomic<std::uint64_t> next_revision{1};
  revision_ = next_revision.fetch_add(1, std::memory_order_relaxed);
  set_overlay({});
  return MapStatus::kOk;
}

void FootprintMap::find_narrow_cells() {
  narrow_cells_.clear();
  const int max_run = options_.narrow_passage_cells;
  if (max_run <= 0) return;
  const auto blocked_at = [&](int x, int y) {
    return !contains(x, y) || static_blocked_[index(x, y)] != 0;
  };
  // The free run through (cx, cy) along x and along y: steps each way to the first blocked
  // cell. Only runs of at most max_run cells matter, so each side stops after max_run steps.
  // (Diagonal runs would flag every cell near a room's corner, not only the passages.)
  static constexpr int kDirs[2][2] = {{1, 0}, {0, 1}};
  for (int cy = 0; cy < geometry_.height; ++cy) {
    for (int cx = 0; cx < geometry_.width; ++cx) {
      if (static_blocked_[index(cx, cy)] != 0) continue;
      for (const auto& d : kDirs) {
        int run = 1;
        for (int s = 1; run <= max_run && !blocked_at(cx + s * d[0], cy + s * d[1]); ++s) ++run;
        for (int s = 1; run <= max_run && !blocked_at(cx - s * d[0], cy - s * d[1]); ++s) ++run;
        if (run <= max_run) {
          narrow_cells_.push_back(static_cast<std::int32_t>(index(cx, cy)));
          break;
        }
      }
    }
  }
}

int FootprintMap::set_overlay(std::span<const core::Point2D> obstacle_points_m) noexcept {
  if (!ready()) return 0;
  std::memcpy(blocked_.data(), static_blocked_.data(), blocked_.size());
  std::memcpy(skip_.data(), static_skip_.data(), skip_.size());
  const auto cell_of = [&](const core::Point2D& p, int& cx, int& cy) {
    const GridPoint g = to_grid(p);
    if (!std::isfinite(g.u) || !std::isfinite(g.v)) return false;
    const double fu = std::floor(g.u);
    const double fv = std::floor(g.v);
    if (fu < 0.0 || fv < 0.0 || fu >= geometry_.width || fv >= geometry_.height) return false;
    cx = static_cast<int>(fu);
    cy = static_cast<int>(fv);
    return true;
  };
  int applied = 0;
  for (const auto& p : obstacle_points_m) {
    int cx = 0;
    int cy = 0;
    if (!cell_of(p, cx, cy)) continue;
    overlay_[index(cx, cy)] = 1;
    stamp(cx, cy);
    ++applied;
  }
  // The jumps: the nearest overlay cell of any cell outside the overlay lies on its border,
  // so only overlay cells with a 4-neighbour outside it need to shorten the jumps around.
  if (options_.max_skip_cells > 0) {
    const auto in_overlay = [&](int x, int y) {
      return contains(x, y) && overlay_[index(x, y)] != 0;
    };
    for (const auto& p : obstacle_points_m) {
      int cx = 0;
      int cy = 0;
      if (!cell_of(p, cx, cy) || overlay_[index(cx, cy)] != 1) continue;
      overlay_[index(cx, cy)] = 2;  // done (duplicates skip)
      if (in_overlay(cx - 1, cy) && in_overlay(cx + 1, cy) && in_overlay(cx, cy - 1) &&
          in_overlay(cx, cy + 1)) {
        continue;
      }
      stamp_skip(cx, cy);
    }
  }
  for (const auto& p : obstacle_points_m) {
    int cx = 0;
    int cy = 0;
    if (cell_of(p, cx, cy)) overlay_[index(cx, cy)] = 0;
  }
  label_components();
  return applied;
}

void FootprintMap::stamp_skip(int cx, int cy) noexcept {
  const int r = skip_stamp_r_;
  const int side = 2 * r + 1;
  const int y0 = std::max(0, cy - r);
  const int y1 = std::min(geometry_.height - 1, cy + r);
  const int x0 = std::max(0, cx - r);
  const int x1 = std::min(geometry_.width - 1, cx + r);
  for (int y = y0; y <= y1; ++y) {
    std::uint8_t* row = &skip_[index(0, y)];
    const std::uint8_t* stamp =
        &skip_stamp_[static_cast<std::size_t>((y - cy + r) * side + (x0 - cx + r))];
    for (int x = x0; x <= x1; ++x, ++stamp) row[x] = std::min(row[x], *stamp);
  }
}

void FootprintMap::stamp(int cx, int cy) noexcept {
  const int r = radius_cells_floor_;
  const int y0 = std::max(0, cy - r);
  const int y1 = std::min(geometry_.height - 1, cy + r);
  for (int y = y0; y <= y1; ++y) {
    const int dy = y - cy;
    const double rem = radius_cells_sq_ - static_cast<double>(dy) * dy;
    const int half = static_cast<int>(std::floor(std::sqrt(std::max(0.0, rem))));
    const int x0 = std::max(0, cx - half);
    const int x1 = std::min(geometry_.width - 1, cx + half);
    if (x0 > x1) continue;
    std::memset(&blocked_[index(x0, y)], 1, static_cast<std::size_t>(x1 - x0 + 1));
  }
}

void FootprintMap::label_components() noexcept {
  // Two-pass raster labelling with union-find (4-connected), cache-friendly and O(cells):
  // provisional labels from the left and lower neighbours, equivalences merged towards the
  // smaller label, then compacted so components are numbered by their first cell in row-major
  // order. queue_ holds the union-find parents.
  const int w = geometry_.width;
  const int h = geometry_.height;
  const auto n = static_cast<std::int32_t>(blocked_.size());
  std::int32_t* parent = queue_.data();
  std::int32_t* label = labels_.data();
  const std::uint8_t* blocked = blocked_.data();
  const auto find = [parent](std::int32_t l) {
    while (parent[l] != l) {
      parent[l] = parent[parent[l]];  // path halving
      l = parent[l];
    }
    return l;
  };
  std::int32_t provisional = 0;
  for (int y = 0; y < h; ++y) {
    const std::int32_t row = y * w;
    for (int x = 0; x < w; ++x) {
      const std::int32_t i = row + x;
      if (blocked[i] != 0) {
        label[i] = 0;
        continue;
      }
      const std::int32_t left = x > 0 ? label[i - 1] : 0;
      const std::int32_t down = y > 0 ? label[i - w] : 0;
      if (left == 0 && down == 0) {
        ++provisional;
        parent[provisional] = provisional;
        label[i] = provisional;
      } else if (left == 0 || down == 0 || left == down) {
        label[i] = left != 0 ? left : down;
      } else {
        const std::int32_t a = find(left);
        const std::int32_t b = find(down);
        const std::int32_t lo = std::min(a, b);
        parent[std::max(a, b)] = lo;
        label[i] = lo;
      }
    }
  }
  // A parent is never larger than its child (merges go towards the smaller label), so in
  // increasing order a label's parent already holds its set's compact label, stored as a
  // negative in place.
  std::int32_t next = 0;
  for (std::int32_t l = 1; l <= provisional; ++l) {
    const std::int32_t p = parent[l];
    parent[l] = p == l ? -(++next) : parent[p];
  }
  for (std::int32_t i = 0; i < n; ++i) {
    if (label[i] != 0) label[i] = -parent[label[i]];
  }
  component_count_ = next;
  // Counting sort of the free cells by label: offsets first, then the cells in index order.
  std::fill(comp_offset_.begin(), comp_offset_.begin() + next + 2, 0);
  for (std::int32_t i = 0; i < n; ++i) {
    const auto l = labels_[static_cast<std::size_t>(i)];
    if (l > 0) ++comp_offset_[static_cast<std::size_t>(l) + 1];
  }
  for (std::int32_t l = 1; l <= next; ++l) {
    comp_offset_[static_cast<std::size_t>(l) + 1] += comp_offset_[static_cast<std::size_t>(l)];
  }
  // queue_ is free again: use it as the write cursor per label.
  for (std::int32_t l = 1; l <= next; ++l) {
    queue_[static_cast<std::size_t>(l)] = comp_offset_[static_cast<std::size_t>(l)];
  }
  for (std::int32_t i = 0; i < n; ++i) {
    const auto l = labels_[static_cast<std::size_t>(i)];
    if (l > 0) comp_cells_[static_cast<std::size_t>(queue_[static_cast<std::size_t>(l)]++)] = i;
  }
}

std::span<const std::int32_t> FootprintMap::component_cells(std::int32_t label) const noexcept {
  if (label <= 0 || label > component_count_) return {};
  const auto b = static_cast<std::size_t>(comp_offset_[static_cast<std::size_t>(label)]);
  const auto e = static_cast<std::size_t>(comp_offset_[static_cast<std::size_t>(label) + 1]);
  return {comp_cells_.data() + b, e - b};
}

std::size_t FootprintMap::free_cell_count() const noexcept {
  if (component_count_ == 0) return 0;
  return static_cast<std::size_t>(comp_offset_[static_cast<std::size_t>(component_count_) + 1]);
}

GridPoint FootprintMap::to_grid(const core::Point2D& p) const noexcept {
  const double dx = p.x_m - geometry_.origin.x_m;
  const double dy = p.y_m - geometry_.origin.y_m;
  const double lx = cos_yaw_ * dx + sin_yaw_ * dy;
  const double ly = -sin_yaw_ * dx + cos_yaw_ * dy;
  return {lx / geometry_.resolution_m, ly / geometry_.resolution_m};
}

core::Point2D FootprintMap::to_world(const GridPoint& g) const noexcept {
  const double lx = g.u * geometry_.resolution_m;
  const double ly = g.v * geometry_.resolution_m;
  return {geometry_.origin.x_m + cos_yaw_ * lx - sin_yaw_ * ly,
          geometry_.origin.y_m + sin_yaw_ * lx + cos_yaw_ * ly};
}

PointValidity FootprintMap::classify(const core::Point2D& p) const noexcept {
  const GridPoint g = to_grid(p);
  if (!ready() || !std::isfinite(g.u) || !std::isfinite(g.v)) return PointValidity::kOutsideMap;
  const double fu = std::floor(g.u);
  const double fv = std::floor(g.v);
  if (fu < 0.0 || fv < 0.0 || fu >= geometry_.width || fv >= geometry_.height) {
    return PointValidity::kOutsideMap;
  }
  const std::size_t i = index(static_cast<int>(fu), static_cast<int>(fv));
  if (raw_[i] < 0) return PointValidity::kUnknown;
  if (raw_[i] >= 50) return PointValidity::kOccupied;
  return blocked_[i] != 0 ? PointValidity::kTooClose : PointValidity::kFree;
}

double FootprintMap::clearance_m(const core::Point2D& p) const noexcept {
  const GridPoint g = to_grid(p);
  if (!ready() || !std::isfinite(g.u) || !std::isfinite(g.v)) return 0.0;
  const double fu = std::floor(g.u);
  const double fv = std::floor(g.v);
  if (fu < 0.0 || fv < 0.0 || fu >= geometry_.width || fv >= geometry_.height) return 0.0;
  return static_cast<double>(static_distance_m_[index(static_cast<int>(fu), static_cast<int>(fv))]);
}

bool FootprintMap::segment_free(const GridPoint& a, const GridPoint& b) const noexcept {
  return first_blocked(a, b) > 1.0;
}

double FootprintMap::first_blocked(const GridPoint& a, const GridPoint& b) const noexcept {
  // Reject non-finite or far-off input before walking (the walk is bounded by its extent).
  if (!std::isfinite(a.u) || !std::isfinite(a.v) || !std::isfinite(b.u) || !std::isfinite(b.v)) {
    return 0.0;
  }
  if (a.u < 0.0 || a.v < 0.0 || a.u >= geometry_.width || a.v >= geometry_.height) return 0.0;
  constexpr double kFar = 1e9;  // keeps the cell indices of an off-map end inside int
  if (std::abs(b.u) > kFar || std::abs(b.v) > kFar) return 0.0;
  const int w = geometry_.width;
  const int h = geometry_.height;
  const auto width = static_cast<std::size_t>(w);
  const auto* blocked = blocked_.data();
  const auto* skip = skip_.data();
  const auto at = [&](int cx, int cy) {
    return static_cast<std::size_t>(cy) * width + static_cast<std::size_t>(cx);
  };

  const double du = b.u - a.u;
  const double dv = b.v - a.v;
  const double len = std::sqrt(du * du + dv * dv);
  int cx = static_cast<int>(std::floor(a.u));
  int cy = static_cast<int>(std::floor(a.v));
  if (blocked[at(cx, cy)] != 0) return 0.0;
  // Invariant: every cell the segment touches on [0, t] is free, and (cx, cy) is a free cell
  // whose closed square holds the point at t.
  double t = 0.0;
  std::uint8_t jump = skip[at(cx, cy)];
  while (true) {
    if (jump > 0 && len > 0.0) {
      t += jump / len;
      if (t >= 1.0) return 2.0;
      const double pu = a.u + t * du;
      const double pv = a.v + t * dv;
      cx = static_cast<int>(std::floor(pu));
      cy = static_cast<int>(std::floor(pv));
      // The jump guarantees this cell (touched at t) free; it may allow another jump.
      jump = (cx >= 0 && cy >= 0 && cx < w && cy < h) ? skip[at(cx, cy)] : 0;
      continue;
    }
    // Near obstacles: walk the exact supercover of the rest, cell by cell, until a cell that
    // allows a jump again (never the first one, so the walk always advances).
    const GridPoint p{a.u + t * du, a.v + t * dv};
    const double t0 = t;
    const double rest = 1.0 - t0;
    double hit = 2.0;
    bool first = true;
    bool resumed = false;
    traverse_supercover(p, b, [&](int x, int y, double tl) {
      if (first) {
        first = false;
        return true;
      }
      const double tg = t0 + tl * rest;
      if (x < 0 || y < 0 || x >= w || y >= h || blocked[at(x, y)] != 0) {
        hit = tg;
        return false;
      }
      if (skip[at(x, y)] > 0) {
        t = tg;  // the entry point lies in this cell's closed square
        jump = skip[at(x, y)];
        resumed = true;
        return false;
      }
      return true;
    });
    if (!resumed) return hit;
  }
}

}  // namespace incline::core::planning
