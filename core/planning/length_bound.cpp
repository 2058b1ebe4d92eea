#include "core/planning/length_bound.h"

#include <algorithm>
#include <bit>
#include <cmath>
#include <limits>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

namespace incline::core::planning {
namespace {

constexpr float kInf = std::numeric_limits<float>::infinity();
// dist_ holds this for a landmark that does not reach a cell (another component): finite, so
// that two unreached cells differ by exactly 0 and the heuristic's loop needs no tests.
constexpr float kUnreached = 1e30f;
constexpr float kReachedBelow = 1e29f;

// The 16 moves: (dx, dy), and the cells (relative) the segment between the two centres
// crosses besides its ends. A diagonal needs both side cells (as the supercover walk does at a
// corner); a knight move (2, 1) crosses (1, 0) and (1, 1).
struct Move {
  int dx, dy;
  int n;  // side cells
  int sx[2], sy[2];
  float cost;
};

constexpr float kSqrt2 = 1.41421356f;
constexpr float kSqrt5 = 2.23606798f;

constexpr Move kMoves[16] = {
    {1, 0, 0, {0, 0}, {0, 0}, 1.0f},      {-1, 0, 0, {0, 0}, {0, 0}, 1.0f},
    {0, 1, 0, {0, 0}, {0, 0}, 1.0f},      {0, -1, 0, {0, 0}, {0, 0}, 1.0f},
    {1, 1, 2, {1, 0}, {0, 1}, kSqrt2},    {1, -1, 2, {1, 0}, {0, -1}, kSqrt2},
    {-1, 1, 2, {-1, 0}, {0, 1}, kSqrt2},  {-1, -1, 2, {-1, 0}, {0, -1}, kSqrt2},
    {2, 1, 2, {1, 1}, {0, 1}, kSqrt5},    {2, -1, 2, {1, 1}, {0, -1}, kSqrt5},
    {-2, 1, 2, {-1, -1}, {0, 1}, kSqrt5}, {-2, -1, 2, {-1, -1}, {0, -1}, kSqrt5},
    {1, 2, 2, {0, 1}, {1, 1}, kSqrt5},    {-1, 2, 2, {0, -1}, {1, 1}, kSqrt5},
    {1, -2, 2, {0, 1}, {-1, -1}, kSqrt5}, {-1, -2, 2, {0, -1}, {-1, -1}, kSqrt5},
};

double centre_offset(const GridPoint& p) noexcept {
  const double du = p.u - (std::floor(p.u) + 0.5);
  const double dv = p.v - (std::floor(p.v) + 0.5);
  return std::sqrt(du * du + dv * dv);
}

}  // namespace

LengthBound::LengthBound(const LengthBoundOptions& options, const maps::GridGeometry& geometry)
    : options_(options), geometry_(geometry) {
  options_.landmarks = std::clamp(options_.landmarks, 0, kMaxLandmarks);
  const std::size_t cells = geometry.size();
  stride_ = (options_.landmarks + 3) / 4 * 4;
  dist_.assign(cells * static_cast<std::size_t>(stride_), kUnreached);
  landmark_cells_.assign(static_cast<std::size_t>(options_.landmarks), -1);
  nearest_.assign(cells, kInf);
  row_.assign(cells, kInf);
  label_.assign(cells, 0);
  label_size_.assign(cells + 1, 0);
  heap_.assign(cells, HeapEntry{0.0f, 0});
  heap_pos_.assign(cells, -1);
  free_.assign(cells, 0);
  nodes_.assign(cells, SearchNode{});
  moves_.assign(cells, 0);
}

void LengthBound::heap_push(std::int32_t cell, float key) noexcept {
  auto i = heap_pos_[static_cast<std::size_t>(cell)];
  if (i < 0) i = heap_size_++;
  while (i > 0) {  // sift up
    const int parent = (i - 1) / 2;
    const HeapEntry pe = heap_[static_cast<std::size_t>(parent)];
    if (!(key < pe.key)) break;
    heap_[static_cast<std::size_t>(i)] = pe;
    heap_pos_[static_cast<std::size_t>(pe.cell)] = i;
    i = parent;
  }
  heap_[static_cast<std::size_t>(i)] = {key, cell};
  heap_pos_[static_cast<std::size_t>(cell)] = i;
}

std::int32_t LengthBound::heap_pop() noexcept {
  const std::int32_t top = heap_[0].cell;
  heap_pos_[static_cast<std::size_t>(top)] = -1;
  --heap_size_;
  if (heap_size_ == 0) return top;
  const HeapEntry last = heap_[static_cast<std::size_t>(heap_size_)];
  int i = 0;
  while (true) {  // sift down
    const int l = 2 * i + 1;
    if (l >= heap_size_) break;
    int c = l;
    if (l + 1 < heap_size_ &&
        heap_[static_cast<std::size_t>(l) + 1].key < heap_[static_cast<std::size_t>(l)].key) {
      c = l + 1;
    }
    const HeapEntry ce = heap_[static_cast<std::size_t>(c)];
    if (!(ce.key < last.key)) break;
    heap_[static_cast<std::size_t>(i)] = ce;
    heap_pos_[static_cast<std::size_t>(ce.cell)] = i;
    i = c;
  }
  heap_[static_cast<std::size_t>(i)] = last;
  heap_pos_[static_cast<std::size_t>(last.cell)] = i;
  return top;
}

void LengthBound::dijkstra(std::int32_t source, float* row) noexcept {
  const int w = geometry_.width;
  std::fill(row, row + geometry_.size(), kInf);
  clear_heap();
  search_active_ = false;
  row[source] = 0.0f;
  heap_push(source, 0.0f);
  while (heap_size_ > 0) {
    const std::int32_t c = heap_pop();
    const int cx = c % w;
    const int cy = c / w;
    const float dc = row[c];
    const unsigned mask = moves_[static_cast<std::size_t>(c)];
    for (int i = 0; i < 16; ++i) {
      if ((mask & (1u << i)) == 0) continue;
      const Move& m = kMoves[i];
      const int nx = cx + m.dx;
      const int ny = cy + m.dy;
      const std::int32_t ni = ny * w + nx;
      const float nd = dc + m.cost;
      if (nd < row[ni]) {
        row[ni] = nd;
        heap_push(ni, nd);
      }
    }
  }
}

bool LengthBound::build(const FootprintMap& map) noexcept {
  built_revision_ = 0;
  landmark_count_ = 0;
  clear_heap();  // a search's open cells: the labelling below uses heap_ as its queue
  search_active_ = false;
  if (!map.ready() || !(map.geometry() == geometry_) || options_.landmarks == 0) return false;
  const int w = geometry_.width;
  const auto cells = static_cast<std::int32_t>(geometry_.size());
  for (std::int32_t c = 0; c < cells; ++c) {
    free_[static_cast<std::size_t>(c)] = map.static_cell_free(c % w, c / w) ? 1 : 0;
  }
  // Which of the 16 moves each free cell allows, tabulated once for every search.
  for (std::int32_t c = 0; c < cells; ++c) {
    std::uint16_t mask = 0;
    const int cx = c % w;
    const int cy = c / w;
    if (free_[static_cast<std::size_t>(c)] != 0) {
      for (int i = 0; i < 16; ++i) {
        const Move& m = kMoves[i];
        bool ok = free_cell(cx + m.dx, cy + m.dy);
        for (int k = 0; k < m.n && ok; ++k) ok = free_cell(cx + m.sx[k], cy + m.sy[k]);
        if (ok) mask = static_cast<std::uint16_t>(mask | (1u << i));
      }
    }
    moves_[static_cast<std::size_t>(c)] = mask;
  }

  // Static components (4-connected, as segments move), to give each sizeable one landmarks.
  std::fill(label_.begin(), label_.end(), 0);
  std::int32_t labels = 0;
  std::int32_t free_cells = 0;
  for (std::int32_t c0 = 0; c0 < cells; ++c0) {
    if (label_[static_cast<std::size_t>(c0)] != 0 || free_[static_cast<std::size_t>(c0)] == 0) {
      continue;
    }
    ++labels;
    std::int32_t size = 0;
    int head = 0;
    int tail = 0;
    heap_[static_cast<std::size_t>(tail++)].cell = c0;  // the heap's storage serves as the queue
    label_[static_cast<std::size_t>(c0)] = labels;
    while (head < tail) {
      const std::int32_t c = heap_[static_cast<std::size_t>(head++)].cell;
      ++size;
      const int cx = c % w;
      const int cy = c / w;
      static constexpr int kDx[4] = {1, -1, 0, 0};
      static constexpr int kDy[4] = {0, 0, 1, -1};
      for (int k = 0; k < 4; ++k) {
        const int nx = cx + kDx[k];
        const int ny = cy + kDy[k];
        if (!free_cell(nx, ny)) continue;
        const std::int32_t ni = ny * w + nx;
        if (label_[static_cast<std::size_t>(ni)] != 0) continue;
        label_[static_cast<std::size_t>(ni)] = labels;
        heap_[static_cast<std::size_t>(tail++)].cell = ni;
      }
    }
    label_size_[static_cast<std::size_t>(labels)] = size;
    free_cells += size;
  }
  if (free_cells == 0) return false;
  const double min_size = options_.min_component_share * static_cast<double>(free_cells);

  // Farthest-point landmarks: each next one is the cell farthest from all chosen so far; a
  // sizeable component no landmark reaches yet comes first (largest first). The first one is
  // the cell farthest from the largest component's first cell.
  std::fill(nearest_.begin(), nearest_.end(), kInf);
  const auto pick = [&]() -> std::int32_t {
    std::int32_t best = -1;
    double best_score = -1.0;
    for (std::int32_t c = 0; c < cells; ++c) {
      const std::int32_t l = label_[static_cast<std::size_t>(c)];
      if (l == 0) continue;
      const double size = label_size_[static_cast<std::size_t>(l)];
      const float d = nearest_[static_cast<std::size_t>(c)];
      double score = 0.0;
      if (std::isinf(d)) {
        if (size < min_size) continue;
        score = 1e12 + size;  // above any distance (cells), larger components first
      } else {
        score = static_cast<double>(d);
      }
      if (score > best_score) {
        best_score = score;
        best = c;
      }
    }
    return best_score > 0.0 ? best : -1;
  };
  float* row0 = row_.data();
  {
    const std::int32_t seed = pick();  // the largest component's first cell
    if (seed < 0) return false;
    dijkstra(seed, row0);
    std::int32_t far = seed;
    for (std::int32_t c = 0; c < cells; ++c) {
      if (std::isfinite(row0[c]) && row0[c] > row0[far]) far = c;
    }
    landmark_cells_[0] = far;
  }
  for (int k = 0; k < options_.landmarks; ++k) {
    if (k > 0) {
      const std::int32_t c = pick();
      if (c < 0) break;
      landmark_cells_[static_cast<std::size_t>(k)] = c;
    }
    float* row = row_.data();
    dijkstra(landmark_cells_[static_cast<std::size_t>(k)], row);
    const auto kk = static_cast<std::size_t>(stride_);
    for (std::int32_t c = 0; c < cells; ++c) {
      const auto cu = static_cast<std::size_t>(c);
      nearest_[cu] = std::min(nearest_[cu], row[c]);
      // Cell-major: a cell's K distances share a cache line.
      dist_[cu * kk + static_cast<std::size_t>(k)] = std::isinf(row[c]) ? kUnreached : row[c];
    }
    landmark_count_ = k + 1;
  }
  built_revision_ = map.revision();
  return landmark_count_ > 0;
}

double LengthBound::lower_bound(const GridPoint& a, const GridPoint& b) const noexcept {
  const double straight = distance(a, b);
  if (built_revision_ == 0) return straight;
  const int ax = static_cast<int>(std::floor(a.u));
  const int ay = static_cast<int>(std::floor(a.v));
  const int bx = static_cast<int>(std::floor(b.u));
  const int by = static_cast<int>(std::floor(b.v));
  const int w = geometry_.width;
  if (ax < 0 || ay < 0 || bx < 0 || by < 0 || ax >= w || bx >= w || ay >= geometry_.height ||
      by >= geometry_.height) {
    return straight;
  }
  const std::size_t ia =
      static_cast<std::size_t>(ay) * static_cast<std::size_t>(w) + static_cast<std::size_t>(ax);
  const std::size_t ib =
      static_cast<std::size_t>(by) * static_cast<std::size_t>(w) + static_cast<std::size_t>(bx);
  double grid = 0.0;
  const auto kk = static_cast<std::size_t>(stride_);
  for (int k = 0; k < landmark_count_; ++k) {
    const float da = dist_[ia * kk + static_cast<std::size_t>(k)];
    const float db = dist_[ib * kk + static_cast<std::size_t>(k)];
    if (!(da < kReachedBelow) || !(db < kReachedBelow)) continue;
    grid = std::max(grid, static_cast<double>(std::fabs(da - db)));
  }
  // From the cell centres the grid distances start at, to the points themselves.
  const double bound = grid / kGridStretch - centre_offset(a) - centre_offset(b) - kSlackCells;
  return std::max(straight, bound);
}

float LengthBound::heuristic(std::int32_t c, const float* to_goal) const noexcept {
  // Over all landmarks: one that reaches neither the cell nor the goal adds |U - U| = 0, and
  // so does the padding up to stride_.
  const float* dc = dist_.data() + static_cast<std::size_t>(c) * static_cast<std::size_t>(stride_);
#if defined(__SSE2__)
  const __m128 sign = _mm_set1_ps(-0.0f);
  __m128 h = _mm_setzero_ps();
  for (int k = 0; k < stride_; k += 4) {
    const __m128 d = _mm_sub_ps(_mm_loadu_ps(dc + k), _mm_load_ps(to_goal + k));
    h = _mm_max_ps(h, _mm_andnot_ps(sign, d));
  }
  h = _mm_max_ps(h, _mm_movehl_ps(h, h));
  h = _mm_max_ss(h, _mm_shuffle_ps(h, h, 1));
  return _mm_cvtss_f32(h);
#else
  float h = 0.0f;
  for (int k = 0; k < stride_; ++k) h = std::max(h, std::fabs(dc[k] - to_goal[k]));
  return h;
#endif
}

void LengthBound::clear_heap() noexcept {
  for (int i = 0; i < heap_size_; ++i) {
    heap_pos_[static_cast<std::size_t>(heap_[static_cast<std::size_t>(i)].cell)] = -1;
  }
  heap_size_ = 0;
}

bool LengthBound::begin_search(const GridPoint& a, const GridPoint& b) noexcept {
  search_active_ = false;
  search_reached_ = false;
  expansions_ = 0;
  clear_heap();
  if (built_revision_ == 0) return false;
  const int w = geometry_.width;
  const int ax = static_cast<int>(std::floor(a.u));
  const int ay = static_cast<int>(std::floor(a.v));
  const int bx = static_cast<int>(std::floor(b.u));
  const int by = static_cast<int>(std::floor(b.v));
  if (!free_cell(ax, ay) || !free_cell(bx, by)) return false;
  const std::int32_t start = ay * w + ax;
  const std::int32_t goal = by * w + bx;
  const auto kk = static_cast<std::size_t>(stride_);
  for (int k = 0; k < stride_; ++k) {
    const float dg = dist_[static_cast<std::size_t>(goal) * kk + static_cast<std::size_t>(k)];
    const float ds = dist_[static_cast<std::size_t>(start) * kk + static_cast<std::size_t>(k)];
    // A landmark reaching one end only: different components, no path, nothing to tighten
    // (the planner answers those as unreachable before asking).
    if ((dg < kReachedBelow) != (ds < kReachedBelow)) return false;
    to_goal_[k] = dg;
  }
  search_start_ = start;
  search_goal_ = goal;
  search_offsets_ = centre_offset(a) + centre_offset(b) + kSlackCells;
  if (++search_id_ == 0) {  // wrapped: clear the stamps once
    for (auto& n : nodes_) n.stamp = 0;
    search_id_ = 1;
  }
  const auto su = static_cast<std::size_t>(start);
  const double du = ax - bx;
  const double dv = ay - by;
  nodes_[su].g = 0.0f;
  nodes_[su].f =
      std::max(heuristic(start, to_goal_), static_cast<float>(std::sqrt(du * du + dv * dv)));
  nodes_[su].stamp = search_id_;
  nodes_[su].came_from = -1;
  heap_push(start, nodes_[su].f);
  search_active_ = true;
  return true;
}

void LengthBound::run_search(double enough, int max_expansions) noexcept {
  const int w = geometry_.width;
  const int bx = search_goal_ % w;
  const int by = search_goal_ / w;
  // The heuristic: the larger of the landmarks' bound and the straight line between centres
  // (each move costs its Euclidean length), both consistent, so f never decreases along the
  // expansion order and the f about to be expanded is a lower bound on the grid distance.
  const auto h = [&](std::int32_t c, int cx, int cy) {
    const float hl = heuristic(c, to_goal_);
    const auto du = static_cast<float>(cx - bx);
    const auto dv = static_cast<float>(cy - by);
    const float d2 = du * du + dv * dv;
    return hl * hl >= d2 ? hl : std::sqrt(d2);  // the root only when the line is the larger
  };
  std::int32_t offset[16];  // each move's step in the row-major cell index
  for (int i = 0; i < 16; ++i) offset[i] = kMoves[i].dy * w + kMoves[i].dx;
  const std::uint32_t id = search_id_;
  while (heap_size_ > 0) {
    // Peek, so that a search stopped here resumes with this cell still open.
    const std::int32_t c = heap_[0].cell;
    const auto cu = static_cast<std::size_t>(c);
    search_bound_ =
        std::max(search_bound_, static_cast<double>(nodes_[cu].f) / kGridStretch - search_offsets_);
    if (c == search_goal_) {
      search_reached_ = true;
      break;
    }
    if (search_bound_ >= enough || expansions_ >= max_expansions) break;
    (void)heap_pop();
    ++expansions_;
    const int cx = c % w;
    const int cy = c / w;
    const float gc = nodes_[cu].g;
    // The allowed moves only (set bits of the mask, lowest first: the same order as before).
    for (unsigned mask = moves_[cu]; mask != 0; mask &= mask - 1) {
      const int i = std::countr_zero(mask);
      const Move& m = kMoves[i];
      const std::int32_t ni = c + offset[i];
      const auto nu = static_cast<std::size_t>(ni);
      // No closed set: with a consistent heuristic an expanded cell's g is final, so the
      // test below skips it.
      const float ng = gc + m.cost;
      float hn = 0.0f;
      if (nodes_[nu].stamp == id) {
        if (!(ng < nodes_[nu].g)) continue;
        hn = nodes_[nu].f - nodes_[nu].g;  // seen before: its heuristic is already in f
      } else {
        hn = h(ni, cx + m.dx, cy + m.dy);
      }
      nodes_[nu].g = ng;
      nodes_[nu].f = ng + hn;
      nodes_[nu].stamp = id;
      nodes_[nu].came_from = c;
      heap_push(ni, ng + hn);
    }
  }
}

double LengthBound::tighten(const GridPoint& a, const GridPoint& b, double enough) noexcept {
  const double base = lower_bound(a, b);
  search_bound_ = base;
  expansions_ = 0;
  search_active_ = false;
  if (built_revision_ == 0 || base >= enough) return base;
  if (!begin_search(a, b)) return base;
  search_bound_ = base;
  run_search(enough, options_.max_expansions);
  return search_bound_;
}

int LengthBound::shortest_path(const GridPoint& a, const GridPoint& b, GridPoint* out,
                               int capacity) noexcept {
  const int w = geometry_.width;
  const auto cell_of = [&](const GridPoint& p) {
    return static_cast<std::int32_t>(std::floor(p.v)) * w +
           static_cast<std::int32_t>(std::floor(p.u));
  };
  // Resume tighten()'s search when it ran between the same cells (offsets may differ by the
  // points within them: recompute the bound's with these).
  if (!(search_active_ && search_start_ == cell_of(a) && search_goal_ == cell_of(b))) {
    search_bound_ = lower_bound(a, b);
    if (!begin_search(a, b)) return 0;
  }
  search_offsets_ = centre_offset(a) + centre_offset(b) + kSlackCells;
  const int cap = options_.max_path_expansions > 0
                      ? options_.max_path_expansions
                      : static_cast<int>(std::min<std::size_t>(geometry_.size(), 1u << 30));
  if (!search_reached_) run_search(std::numeric_limits<double>::infinity(), cap);
  if (!search_reached_ || capacity < 2) return 0;
  // Turning cells, walked back from the goal: a cell is kept when the move into it differs
  // from the move out of it (collinear moves are one straight segment over the same cells).
  const auto turns = [&](auto&& emit) {
    std::int32_t next = -1;
    for (std::int32_t c = search_goal_; c >= 0; c = nodes_[static_cast<std::size_t>(c)].came_from) {
      const std::int32_t prev =
          c == search_start_ ? -1 : nodes_[static_cast<std::size_t>(c)].came_from;
      const bool keep = next < 0 || prev < 0 || (c - prev) != (next - c);
      if (keep) emit(c);
      next = c;
    }
  };
  int n = 2;  // a and b
  turns([&](std::int32_t) { ++n; });
  if (n > capacity) return 0;
  out[0] = a;
  out[n - 1] = b;
  int k = n - 2;
  turns([&](std::int32_t c) {
    const std::int32_t row = c / w;  // the cell's row: integer division intended
    out[k--] = GridPoint{static_cast<double>(c % w) + 0.5, static_cast<double>(row) + 0.5};
  });
  return n;
}

}  // namespace incline::core::planning
