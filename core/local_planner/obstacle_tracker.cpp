#include "core/local_planner/obstacle_tracker.h"

#include <algorithm>
#include <cmath>
#include <limits>

namespace incline::core {

Expected<void> ObstacleTracker::init(const ObstacleTrackerOptions& o) {
  auto pos = [](double v) { return std::isfinite(v) && v > 0.0; };
  if (!pos(o.max_range_m) || !pos(o.jump_m) || !pos(o.max_width_m)) {
    return Error{"obstacle_tracker: max_range_m, jump_m and max_width_m must be > 0"};
  }
  if (o.min_points < 2) return Error{"obstacle_tracker: min_points must be >= 2"};
  if (!pos(o.gate_m) || !pos(o.expire_s) || !pos(o.history_s) || !pos(o.min_age_s)) {
    return Error{"obstacle_tracker: gate_m, expire_s, history_s and min_age_s must be > 0"};
  }
  if (o.min_age_s > o.history_s) {
    return Error{"obstacle_tracker: min_age_s must be at most history_s"};
  }
  if (!pos(o.min_speed_mps) || !pos(o.max_speed_mps) || o.max_speed_mps <= o.min_speed_mps) {
    return Error{"obstacle_tracker: need 0 < min_speed_mps < max_speed_mps"};
  }
  if (!(std::isfinite(o.min_displacement_m) && o.min_displacement_m >= 0.0) ||
      !pos(o.max_residual_m) || !pos(o.mover_radius_m)) {
    return Error{
        "obstacle_tracker: min_displacement_m must be >= 0, max_residual_m and mover_radius_m "
        "> 0"};
  }
  o_ = o;
  reset();
  return {};
}

void ObstacleTracker::reset() noexcept {
  for (Track& t : tracks_) t = Track{};
  out_count_ = 0;
  last_t_s_ = 0.0;
}

std::size_t ObstacleTracker::segment(const LaserScan& scan, const Pose2D& laser) noexcept {
  std::size_t n = 0;
  const int count = std::clamp(scan.count, 0, LaserScan::kMaxBeams);
  const auto range = [&](int i) -> double {
    if (i < 0 || i >= count || !scan.valid(i)) return std::numeric_limits<double>::infinity();
    return static_cast<double>(scan.ranges_m[static_cast<std::size_t>(i)]);
  };
  int i = 0;
  while (i < count) {
    const double r0 = range(i);
    if (!(r0 <= o_.max_range_m)) {
      ++i;
      continue;
    }
    int j = i;
    while (j + 1 < count && std::fabs(range(j + 1) - range(j)) < o_.jump_m) ++j;
    // Beams i..j: one cluster. Foreground at both ends (a neighbour farther or invalid).
    const double before = range(i - 1);
    const double after = range(j + 1);
    const bool front = !(before < range(i)) && !(after < range(j));
    const int points = j - i + 1;
    if (front && points >= o_.min_points && n < kMaxClusters) {
      double sx = 0.0;
      double sy = 0.0;
      double ax = 0.0, ay = 0.0, bx = 0.0, by = 0.0;
      for (int k = i; k <= j; ++k) {
        const double a = laser.yaw_rad + static_cast<double>(scan.angle(k));
        const double r = range(k);
        const double x = laser.x_m + r * std::cos(a);
        const double y = laser.y_m + r * std::sin(a);
        sx += x;
        sy += y;
        if (k == i) {
          ax = x;
          ay = y;
        }
        if (k == j) {
          bx = x;
          by = y;
        }
      }
      const double width = std::hypot(bx - ax, by - ay);
      if (width <= o_.max_width_m) {
        const double mx = sx / points;
        const double my = sy / points;
        const double dx = mx - laser.x_m;
        const double dy = my - laser.y_m;
        const double d = std::hypot(dx, dy);
        const double push = d > 1e-6 ? 0.5 * width / d : 0.0;
        clusters_[n++] = {{mx + push * dx, my + push * dy}, false};
      }
    }
    i = j + 1;
  }
  return n;
}

void ObstacleTracker::fit(Track& tr, double now_s) const noexcept {
  // Least squares x(t) = x0 + v·(t − t̄) over the samples inside the window.
  std::size_t m = 0;
  double st = 0.0, sx = 0.0, sy = 0.0;
  for (std::size_t k = 0; k < tr.count; ++k) {
    const std::size_t idx = (tr.head + kHistory - 1 - k) % kHistory;
    if (now_s - tr.t_s[idx] > o_.history_s + 1e-9) break;
    st += tr.t_s[idx];
    sx += tr.p[idx].x_m;
    sy += tr.p[idx].y_m;
    ++m;
  }
  tr.velocity = {};
  tr.moving = false;
  if (m < 3) return;
  const double md = static_cast<double>(m);
  const double tm = st / md;
  const double xm = sx / md;
  const double ym = sy / md;
  double stt = 0.0, stx = 0.0, sty = 0.0;
  double t_old = now_s;
  Point2D p_old = tr.last();
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t idx = (tr.head + kHistory - 1 - k) % kHistory;
    const double dt = tr.t_s[idx] - tm;
    stt += dt * dt;
    stx += dt * (tr.p[idx].x_m - xm);
    sty += dt * (tr.p[idx].y_m - ym);
    t_old = tr.t_s[idx];
    p_old = tr.p[idx];
  }
  if (!(stt > 1e-12)) return;
  const Point2D v{stx / stt, sty / stt};
  double res = 0.0;
  for (std::size_t k = 0; k < m; ++k) {
    const std::size_t idx = (tr.head + kHistory - 1 - k) % kHistory;
    const double dt = tr.t_s[idx] - tm;
    const double ex = tr.p[idx].x_m - (xm + v.x_m * dt);
    const double ey = tr.p[idx].y_m - (ym + v.y_m * dt);
    res += ex * ex + ey * ey;
  }
  const double rms = std::sqrt(res / md);
  const double speed = std::hypot(v.x_m, v.y_m);
  const Point2D& p_new = tr.last();
  const double moved = std::hypot(p_new.x_m - p_old.x_m, p_new.y_m - p_old.y_m);
  tr.velocity = v;
  tr.moving = tr.last_t() - tr.first_seen_s >= o_.min_age_s - 1e-9 &&
              tr.last_t() - t_old >= o_.min_age_s - 1e-9 && speed >= o_.min_speed_mps &&
              speed <= o_.max_speed_mps && moved >= o_.min_displacement_m &&
              rms <= o_.max_residual_m;
}

void ObstacleTracker::start_track(const Point2D& c, double t_s, const Pose2D& laser) noexcept {
  Track* slot = nullptr;
  for (Track& t : tracks_) {
    if (!t.live) {
      slot = &t;
      break;
    }
  }
  if (slot == nullptr) {
    // Full: the farthest non-moving track makes room, if it is farther than this cluster.
    double far = std::hypot(c.x_m - laser.x_m, c.y_m - laser.y_m);
    for (Track& t : tracks_) {
      if (t.moving) continue;
      const double d = std::hypot(t.last().x_m - laser.x_m, t.last().y_m - laser.y_m);
      if (d > far) {
        far = d;
        slot = &t;
      }
    }
    if (slot == nullptr) return;
  }
  *slot = Track{};
  slot->live = true;
  slot->id = next_id_++;
  slot->first_seen_s = t_s;
  slot->t_s[0] = t_s;
  slot->p[0] = c;
  slot->head = 1;
  slot->count = 1;
}

int ObstacleTracker::update(const LaserScan& scan, const Pose2D& laser, double t_s) noexcept {
  if (!std::isfinite(t_s) || !std::isfinite(laser.x_m) || !std::isfinite(laser.y_m) ||
      !std::isfinite(laser.yaw_rad)) {
    return 0;
  }
  if (t_s < last_t_s_) reset();  // time jump
  last_t_s_ = t_s;
  for (Track& t : tracks_) {
    if (t.live && t_s - t.last_t() > o_.expire_s) t.live = false;
  }
  const std::size_t n = segment(scan, laser);

  // Gated nearest neighbour, closest pairs first.
  std::array<bool, kMaxTracks> matched{};
  for (;;) {
    double best = o_.gate_m;
    std::size_t bt = kMaxTracks;
    std::size_t bc = kMaxClusters;
    for (std::size_t ti = 0; ti < kMaxTracks; ++ti) {
      const Track& tr = tracks_[ti];
      if (!tr.live || matched[ti]) continue;
      const double dt = t_s - tr.last_t();
      const Point2D pred{tr.last().x_m + tr.velocity.x_m * dt,
                         tr.last().y_m + tr.velocity.y_m * dt};
      for (std::size_t ci = 0; ci < n; ++ci) {
        if (clusters_[ci].used) continue;
        const double d =
            std::hypot(clusters_[ci].centre.x_m - pred.x_m, clusters_[ci].centre.y_m - pred.y_m);
        if (d < best) {
          best = d;
          bt = ti;
          bc = ci;
        }
      }
    }
    if (bt == kMaxTracks) break;
    matched[bt] = true;
    clusters_[bc].used = true;
    Track& tr = tracks_[bt];
    tr.t_s[tr.head] = t_s;
    tr.p[tr.head] = clusters_[bc].centre;
    tr.head = (tr.head + 1) % kHistory;
    tr.count = std::min(tr.count + 1, kHistory);
    fit(tr, t_s);
  }
  for (std::size_t ci = 0; ci < n; ++ci) {
    if (!clusters_[ci].used) start_track(clusters_[ci].centre, t_s, laser);
  }

  out_count_ = 0;
  for (const Track& tr : tracks_) {
    if (!tr.live) continue;
    TrackedObstacle& o = out_[out_count_++];
    o.id = tr.id;
    o.position = tr.last();
    o.velocity = tr.velocity;
    o.radius_m = o_.mover_radius_m;
    o.first_seen_s = tr.first_seen_s;
    o.last_seen_s = tr.last_t();
    o.moving = tr.moving;
  }
  return static_cast<int>(n);
}

std::size_t ObstacleTracker::movers(std::span<TrackedObstacle> out) const noexcept {
  std::size_t k = 0;
  for (std::size_t i = 0; i < out_count_ && k < out.size(); ++i) {
    if (out_[i].moving) out[k++] = out_[i];
  }
  return k;
}

}  // namespace incline::core
