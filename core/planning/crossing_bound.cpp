#include "core/planning/crossing_bound.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace incline::core::planning {
namespace {

// Walks the ray p + t (du, dv) (unit direction) from p's cell, which is blocked, and returns
// the t at which it enters the first free cell: every point of the ray before it lies in a
// closed blocked cell. t_max when it gets that far (or leaves the map, whose outside is
// blocked) without one.
double blocked_run(const FootprintMap& map, const GridPoint& p, double du, double dv,
                   double t_max) noexcept {
  int cx = static_cast<int>(std::floor(p.u));
  int cy = static_cast<int>(std::floor(p.v));
  const int sx = du > 0.0 ? 1 : -1;
  const int sy = dv > 0.0 ? 1 : -1;
  constexpr double kInf = std::numeric_limits<double>::infinity();
  const double adu = std::abs(du);
  const double adv = std::abs(dv);
  // Ray parameters of the next vertical / horizontal grid line, and between two of them.
  double next_x = adu > 0.0 ? ((sx > 0 ? cx + 1.0 - p.u : p.u - cx) / adu) : kInf;
  double next_y = adv > 0.0 ? ((sy > 0 ? cy + 1.0 - p.v : p.v - cy) / adv) : kInf;
  const double step_x = adu > 0.0 ? 1.0 / adu : kInf;
  const double step_y = adv > 0.0 ? 1.0 / adv : kInf;
  while (true) {
    const double t = std::min(next_x, next_y);
    if (t >= t_max) return t_max;
    // Through a corner the ray goes on into the diagonal cell (it only touches the two beside
    // it at the corner point, which the blocked cell holds).
    if (next_x <= next_y) {
      cx += sx;
      next_x += step_x;
    }
    if (next_y <= t) {
      cy += sy;
      next_y += step_y;
    }
    if (!map.contains(cx, cy)) return t_max;
    if (map.cell_free(cx, cy)) return t;
  }
}

}  // namespace

double crossing_bound(const FootprintMap& map, const GridPoint& a, const GridPoint& b,
                      double enough, int max_samples) noexcept {
  const double length = distance(a, b);
  if (!(length > 1e-9) || !map.ready()) return length;
  const double t_first = map.first_blocked(a, b);
  if (t_first > 1.0) return length;  // free: the straight line is the path
  const double t_last = 1.0 - std::min(1.0, map.first_blocked(b, a));
  const double du = (b.u - a.u) / length;
  const double dv = (b.v - a.v) / length;
  // The blocked part of the axis lies within [x0, x1] (from a, grid units).
  const double x0 = t_first * length;
  const double x1 = std::max(x0, t_last * length);
  const int n = std::clamp(static_cast<int>(std::ceil(x1 - x0)), 1, std::max(1, max_samples));
  // A crossing farther out than enough / 2 already makes the bound reach enough (each of the
  // two legs is at least as long as the offset).
  const double reach = std::max(0.0, 0.5 * enough) + 1.0;
  double bound = length;
  // The middle first: for a single obstacle it is usually the tightest position.
  for (int k = 0; k < n && bound < enough; ++k) {
    const int i = (n / 2 + (k % 2 == 0 ? k / 2 : n - 1 - k / 2)) % n;
    const double x = x0 + (i + 0.5) * (x1 - x0) / n;
    const GridPoint p{a.u + x * du, a.v + x * dv};
    if (map.point_free(p)) continue;  // between two obstacles: no constraint here
    const double r = std::min(blocked_run(map, p, -dv, du, reach), blocked_run(map, p, dv, -du, reach));
    const double y = (length - x);
    bound = std::max(bound, std::sqrt(x * x + r * r) + std::sqrt(y * y + r * r));
  }
  return bound;
}

}  // namespace incline::core::planning
