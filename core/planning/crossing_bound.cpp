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
  const int n = std::clamp(static_cast<int>(std::ceil(x1 - x0)), 1,
                           std::clamp(max_samples, 1, kMaxCrossingSamples));
  // A crossing farther out than enough / 2 already makes the bound reach enough (each of the
  // two legs is at least as long as the offset); farther walks could not raise it usefully.
  const double reach = std::max(0.0, 0.5 * enough) + 1.0;
  const auto legs = [&](double x, double r_a, double r_b) {
    const double y = length - x;
    return std::sqrt(x * x + r_a * r_a) + std::sqrt(y * y + r_b * r_b);
  };
  // Gates: axis positions x[i] (increasing) with the blocked run to the left (up) and right.
  double xs[kMaxCrossingSamples];
  double up[kMaxCrossingSamples];
  double down[kMaxCrossingSamples];
  int m = 0;
  bool all_blocked = true;
  double bound = length;
  for (int i = 0; i < n; ++i) {
    const double x = x0 + (i + 0.5) * (x1 - x0) / n;
    const GridPoint p{a.u + x * du, a.v + x * dv};
    if (map.point_free(p)) {  // between two obstacles: no constraint here
      all_blocked = false;
      continue;
    }
    xs[m] = x;
    up[m] = blocked_run(map, p, -dv, du, reach);
    down[m] = blocked_run(map, p, dv, -du, reach);
    // One gate alone: the path crosses it on the nearer side at best.
    const double r = std::min(up[m], down[m]);
    bound = std::max(bound, legs(x, r, r));
    ++m;
  }
  if (bound >= enough || m < 2 || !all_blocked) return bound;
  // All gates together, where the axis is blocked from the first to the last: the path's
  // first crossings of the gates come in order. If all lie on one side, the path is at least
  // the taut string over the gates' run ends on that side (the convex hull chain from a to
  // b). If they do not, the path crosses the axis between two of them, which it can only do
  // beside the blocked stretch, so it crosses some gate i on one side and then again on the
  // other: at least legs to that gate plus up[i] + down[i] between its two crossings.
  const GridPoint p0{a.u + xs[0] * du, a.v + xs[0] * dv};
  const double span = xs[m - 1] - xs[0];
  if (blocked_run(map, p0, du, dv, span + 1.0) < span) return bound;
  const auto hull = [&](const double* r) {
    // Upper convex hull of (0, 0), (xs[i], r[i]), (length, 0): monotone chain.
    double hx[kMaxCrossingSamples + 2];
    double hy[kMaxCrossingSamples + 2];
    int k = 0;
    const auto add = [&](double px, double py) {
      while (k >= 2 && (hx[k - 1] - hx[k - 2]) * (py - hy[k - 2]) -
                               (hy[k - 1] - hy[k - 2]) * (px - hx[k - 2]) >=
                           0.0) {
        --k;
      }
      hx[k] = px;
      hy[k] = py;
      ++k;
    };
    add(0.0, 0.0);
    for (int i = 0; i < m; ++i) add(xs[i], r[i]);
    add(length, 0.0);
    double len = 0.0;
    for (int i = 1; i < k; ++i) len += std::hypot(hx[i] - hx[i - 1], hy[i] - hy[i - 1]);
    return len;
  };
  double mixed = std::numeric_limits<double>::infinity();
  for (int i = 0; i < m; ++i) {
    const double between = up[i] + down[i];
    mixed = std::min(mixed,
                     std::min(legs(xs[i], up[i], down[i]), legs(xs[i], down[i], up[i])) + between);
  }
  return std::max(bound, std::min({hull(up), hull(down), mixed}));
}

}  // namespace incline::core::planning
