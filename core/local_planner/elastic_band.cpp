#include "core/local_planner/elastic_band.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <string>

namespace incline::core {
namespace {

double dist(Point2D a, Point2D b) noexcept {
  return std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
}

bool finite(Point2D p) noexcept {
  return std::isfinite(p.x_m) && std::isfinite(p.y_m);
}

// Spacing of the collision samples along a path segment being connected (and of the
// sideways search around a blocked point).
constexpr double kConnectSample_m = 0.05;
// A detour stops searching at the first point with this much free radius.
constexpr double kComfortableRadius_m = 0.15;
// Largest step of a bubble in collision, per deformation pass.
constexpr double kEscape_m = 0.1;
// Detours per connect() call: bounds the work in front of a long obstacle.
constexpr int kMaxDetours = 16;

}  // namespace

Expected<void> ElasticBand::init(const ElasticBandOptions& o) {
  auto bad = [](const std::string& what) { return Error{"elastic band: " + what}; };
  if (o.max_bubbles < 2) return bad("max_bubbles must be at least 2");
  if (o.max_path_points < 1) return bad("max_path_points must be at least 1");
  if (!(o.robot_radius_m >= 0.0)) return bad("robot_radius_m must be >= 0");
  if (!(o.min_bubble_radius_m > 0.0)) return bad("min_bubble_radius_m must be > 0");
  if (!(o.min_turn_in_place_radius_m >= 0.0 &&
        o.min_turn_in_place_radius_m <= o.min_bubble_radius_m)) {
    return bad("min_turn_in_place_radius_m must be in [0, min_bubble_radius_m]");
  }
  if (!(o.max_bubble_radius_m > o.min_bubble_radius_m)) {
    return bad("max_bubble_radius_m must exceed min_bubble_radius_m");
  }
  if (!(o.lookahead_m > 0.0)) return bad("lookahead_m must be > 0");
  if (!(o.overlap > 0.0 && o.overlap < 1.0)) return bad("overlap must be in (0, 1)");
  if (!(o.remove_overlap > 0.0 && o.remove_overlap < o.overlap)) {
    return bad("remove_overlap must be in (0, overlap)");
  }
  if (!(o.contraction_gain >= 0.0) || !(o.repulsion_gain >= 0.0) || !(o.influence_m >= 0.0)) {
    return bad("gains and influence_m must be >= 0");
  }
  if (!(o.max_step_fraction > 0.0 && o.max_step_fraction <= 1.0)) {
    return bad("max_step_fraction must be in (0, 1]");
  }
  if (o.iterations < 0) return bad("iterations must be >= 0");
  if (!(o.gradient_step_m > 0.0)) return bad("gradient_step_m must be > 0");
  o_ = o;
  bubbles_.assign(static_cast<std::size_t>(o.max_bubbles), Bubble{});
  path_.assign(static_cast<std::size_t>(o.max_path_points), Point2D{});
  clear();
  return {};
}

void ElasticBand::clear() noexcept {
  count_ = 0;
  path_count_ = 0;
  next_path_ = 0;
  blocked_ = false;
  status_ = BandStatus::kNoPath;
}

double ElasticBand::bubble_radius(const ClearanceMap& c, Point2D p) const noexcept {
  return std::min(o_.max_bubble_radius_m, c.clearance_m(p.x_m, p.y_m) - o_.robot_radius_m);
}

bool ElasticBand::detour(const ClearanceMap& c, Point2D q, double dx, double dy,
                         Point2D& out) const noexcept {
  const double l = std::hypot(dx, dy);
  if (!(l > 0.0)) return false;
  const double nx = -dy / l;
  const double ny = dx / l;
  // The nearest point with a comfortable bubble, else the roomiest one found: a detour
  // barely out of collision would need a swarm of tiny bubbles to get past.
  const double comfortable = std::min(o_.max_bubble_radius_m, kComfortableRadius_m);
  double best_r = -1.0;
  for (double off = kConnectSample_m; off <= o_.max_detour_m + 1e-9; off += kConnectSample_m) {
    for (const double side : {1.0, -1.0}) {
      const Point2D d{q.x_m + side * off * nx, q.y_m + side * off * ny};
      if (!c.covers(d.x_m, d.y_m)) continue;
      const double r = bubble_radius(c, d);
      if (r >= comfortable) {
        out = d;
        return true;
      }
      if (r >= o_.min_bubble_radius_m && r > best_r) {
        best_r = r;
        out = d;
      }
    }
  }
  return best_r >= 0.0;
}

bool ElasticBand::insert(int at, const Bubble& b) noexcept {
  if (count_ >= o_.max_bubbles) return false;
  for (int i = count_; i > at; --i) {
    bubbles_[static_cast<std::size_t>(i)] = bubbles_[static_cast<std::size_t>(i - 1)];
  }
  bubbles_[static_cast<std::size_t>(at)] = b;
  ++count_;
  return true;
}

void ElasticBand::erase(int at) noexcept {
  for (int i = at; i + 1 < count_; ++i) {
    bubbles_[static_cast<std::size_t>(i)] = bubbles_[static_cast<std::size_t>(i + 1)];
  }
  --count_;
}

double band_length_m(std::span<const Bubble> band) noexcept {
  double l = 0.0;
  for (std::size_t i = 1; i < band.size(); ++i) l += dist(band[i - 1].center, band[i].center);
  return l;
}

double ElasticBand::length_m() const noexcept {
  return band_length_m(bubbles());
}

bool ElasticBand::reaches_path_end() const noexcept {
  return path_count_ > 0 && count_ > 0 && next_path_ >= path_count_ && !blocked_ &&
         dist(bubbles_[static_cast<std::size_t>(count_ - 1)].center,
              path_[static_cast<std::size_t>(path_count_ - 1)]) < 1e-9;
}

BandStatus ElasticBand::set_path(std::span<const Point2D> path, const Pose2D& robot,
                                 const ClearanceMap& c) noexcept {
  clear();
  if (path.empty()) return status_ = BandStatus::kNoPath;
  if (path.size() > static_cast<std::size_t>(o_.max_path_points)) {
    return status_ = BandStatus::kPathTooLong;
  }
  const Point2D r{robot.x_m, robot.y_m};
  if (!finite(r) || !std::isfinite(robot.yaw_rad)) return status_ = BandStatus::kInvalidInput;
  for (const auto& p : path) {
    if (!finite(p)) return status_ = BandStatus::kInvalidInput;
  }
  std::copy(path.begin(), path.end(), path_.begin());
  path_count_ = static_cast<int>(path.size());
  return status_ = rebuild(robot, c, nearest_vertex_join(r));
}

int ElasticBand::nearest_vertex_join(Point2D r) const noexcept {
  // The path's point nearest to the robot, or the next one if the robot is already past it
  // along the path (a new path starts at the robot).
  int nearest = 0;
  double best = dist(r, path_[0]);
  for (int i = 1; i < path_count_; ++i) {
    const double d = dist(r, path_[static_cast<std::size_t>(i)]);
    if (d < best) {
      best = d;
      nearest = i;
    }
  }
  if (nearest + 1 < path_count_) {
    const Point2D a = path_[static_cast<std::size_t>(nearest)];
    const Point2D b = path_[static_cast<std::size_t>(nearest + 1)];
    const double along = (r.x_m - a.x_m) * (b.x_m - a.x_m) + (r.y_m - a.y_m) * (b.y_m - a.y_m);
    if (along > 0.0) ++nearest;
  }
  return nearest;
}

int ElasticBand::band_segment_join(Point2D r) const noexcept {
  // The band ends on the segment into path_[last]; it is at most lookahead_m long, so the robot
  // is on the path within lookahead_m back from that end. Of the segments there, the one
  // nearest the robot is its own (later ones win ties: at a vertex the robot goes on); the band
  // joins at that segment's end. Nearest vertex (nearest_vertex_join) is not enough where the
  // path doubles back: on task4's ramp the path's start, across the ramp's edge, was 2.07 m
  // from the robot and the next vertex up the ramp 2.2 m, and the band was laid backwards.
  const int last = std::min(next_path_, path_count_ - 1);
  if (last <= 0) return last;
  int first = last - 1;
  double back_m = count_ > 0 ? dist(bubbles_[static_cast<std::size_t>(count_ - 1)].center,
                                    path_[static_cast<std::size_t>(first)])
                             : 0.0;
  while (first > 0 && back_m < o_.lookahead_m) {
    back_m +=
        dist(path_[static_cast<std::size_t>(first - 1)], path_[static_cast<std::size_t>(first)]);
    --first;
  }
  int join = last;
  double best = std::numeric_limits<double>::infinity();
  for (int i = first; i < last; ++i) {
    const Point2D a = path_[static_cast<std::size_t>(i)];
    const Point2D b = path_[static_cast<std::size_t>(i + 1)];
    const double dx = b.x_m - a.x_m;
    const double dy = b.y_m - a.y_m;
    const double l2 = dx * dx + dy * dy;
    const double u =
        l2 > 0.0 ? std::clamp(((r.x_m - a.x_m) * dx + (r.y_m - a.y_m) * dy) / l2, 0.0, 1.0) : 0.0;
    const double d = dist(r, {a.x_m + u * dx, a.y_m + u * dy});
    if (d <= best) {
      best = d;
      join = i + 1;
    }
  }
  return join;
}

BandStatus ElasticBand::rebuild(const Pose2D& robot, const ClearanceMap& c,
                                int join_index) noexcept {
  const Point2D r{robot.x_m, robot.y_m};
  next_path_ = std::clamp(join_index, 0, path_count_);
  blocked_ = false;
  bubbles_[0] = {r, bubble_radius(c, r)};
  count_ = 1;
  if (bubbles_[0].radius_m < o_.min_bubble_radius_m) return BandStatus::kStartInCollision;
  BandStatus s = connect(c);
  if (s == BandStatus::kOk) s = refine(c);
  return s;
}

BandStatus ElasticBand::connect(const ClearanceMap& c) noexcept {
  double length = length_m();
  int detours = 0;
  while (next_path_ < path_count_ && length < o_.lookahead_m) {
    const Point2D a = bubbles_[static_cast<std::size_t>(count_ - 1)].center;
    const Point2D p = path_[static_cast<std::size_t>(next_path_)];
    const double seg = dist(a, p);
    const double remaining = o_.lookahead_m - length;
    const bool partial = seg > remaining;
    const double reach = partial ? remaining : seg;
    // Walk the segment: stop at the window's edge; go around a point in collision.
    Point2D last = a;
    bool edge = false;
    bool detoured = false;
    Point2D side{};
    const int steps = std::max(1, static_cast<int>(std::ceil(reach / kConnectSample_m)));
    for (int k = 1; k <= steps; ++k) {
      const double t = seg > 0.0 ? (reach * k / steps) / seg : 1.0;
      const Point2D q{a.x_m + t * (p.x_m - a.x_m), a.y_m + t * (p.y_m - a.y_m)};
      if (!c.covers(q.x_m, q.y_m)) {
        edge = true;
        break;
      }
      if (bubble_radius(c, q) < o_.min_bubble_radius_m) {
        if (++detours > kMaxDetours || !detour(c, q, p.x_m - a.x_m, p.y_m - a.y_m, side)) {
          blocked_ = true;
          edge = true;
        } else {
          detoured = true;
        }
        break;
      }
      last = q;
    }
    if (dist(last, a) > 1e-6) {
      if (!insert(count_, Bubble{last, bubble_radius(c, last)})) return BandStatus::kFull;
      length += dist(last, a);
    }
    if (detoured) {
      if (!insert(count_, Bubble{side, bubble_radius(c, side)})) return BandStatus::kFull;
      length += dist(side, last);
      // Path points inside the obstacle's reach are skipped: the band heads from beside it
      // for the first free point after it (within max_skip_m along the path).
      double skipped = 0.0;
      while (next_path_ < path_count_ &&
             bubble_radius(c, path_[static_cast<std::size_t>(next_path_)]) <
                 o_.min_bubble_radius_m) {
        if (next_path_ + 1 < path_count_) {
          skipped += dist(path_[static_cast<std::size_t>(next_path_)],
                          path_[static_cast<std::size_t>(next_path_ + 1)]);
        }
        ++next_path_;
        if (skipped > o_.max_skip_m || next_path_ >= path_count_) {
          blocked_ = true;
          return BandStatus::kOk;
        }
      }
      continue;
    }
    if (edge || partial) break;
    // The bubble is exactly the path point: later cycles continue from the next one.
    bubbles_[static_cast<std::size_t>(count_ - 1)].center = p;
    ++next_path_;
  }
  return BandStatus::kOk;
}

void ElasticBand::follow_robot(const Pose2D& robot, const ClearanceMap& c) noexcept {
  const Point2D r{robot.x_m, robot.y_m};
  bubbles_[0] = {r, bubble_radius(c, r)};
  // Bubbles the robot has passed: it already sits inside the one after them, or on them.
  while (count_ >= 3) {
    const auto& b1 = bubbles_[1];
    const auto& b2 = bubbles_[2];
    if (dist(r, b2.center) < b2.radius_m || dist(r, b1.center) < std::min(0.1, b1.radius_m)) {
      erase(1);
    } else {
      break;
    }
  }
}

void ElasticBand::deform(const ClearanceMap& c) noexcept {
  const double h = o_.gradient_step_m;
  for (int it = 0; it < o_.iterations; ++it) {
    for (int i = 1; i + 1 < count_; ++i) {
      auto& b = bubbles_[static_cast<std::size_t>(i)];
      const auto& a = bubbles_[static_cast<std::size_t>(i - 1)];
      const auto& d = bubbles_[static_cast<std::size_t>(i + 1)];
      const double la = dist(a.center, b.center);
      const double ld = dist(d.center, b.center);
      double fx = 0.0;
      double fy = 0.0;
      // Contraction: unit vectors towards both neighbours.
      if (la > 1e-9) {
        fx += o_.contraction_gain * (a.center.x_m - b.center.x_m) / la;
        fy += o_.contraction_gain * (a.center.y_m - b.center.y_m) / la;
      }
      if (ld > 1e-9) {
        fx += o_.contraction_gain * (d.center.x_m - b.center.x_m) / ld;
        fy += o_.contraction_gain * (d.center.y_m - b.center.y_m) / ld;
      }
      // Repulsion: along the clearance gradient, by the deficit below the influence distance.
      const double edge = c.clearance_m(b.center.x_m, b.center.y_m) - o_.robot_radius_m;
      if (edge < o_.influence_m) {
        const double gx = (c.clearance_m(b.center.x_m + h, b.center.y_m) -
                           c.clearance_m(b.center.x_m - h, b.center.y_m)) /
                          (2 * h);
        const double gy = (c.clearance_m(b.center.x_m, b.center.y_m + h) -
                           c.clearance_m(b.center.x_m, b.center.y_m - h)) /
                          (2 * h);
        fx += o_.repulsion_gain * (o_.influence_m - edge) * gx;
        fy += o_.repulsion_gain * (o_.influence_m - edge) * gy;
      }
      // Only the part across the band: sliding along it would bunch the bubbles up.
      const double tx = d.center.x_m - a.center.x_m;
      const double ty = d.center.y_m - a.center.y_m;
      const double tl = std::hypot(tx, ty);
      if (tl > 1e-9) {
        const double along = (fx * tx + fy * ty) / (tl * tl);
        fx -= along * tx;
        fy -= along * ty;
      }
      // Step in proportion to the bubble (Quinlan & Khatib), never out of it; a bubble an
      // obstacle moved onto has no free space to stay in and moves by up to kEscape_m.
      const bool trapped = b.radius_m < o_.min_bubble_radius_m;
      const double r = trapped ? kEscape_m : b.radius_m;
      double sx = fx * r;
      double sy = fy * r;
      const double sl = std::hypot(sx, sy);
      const double cap = trapped ? kEscape_m : o_.max_step_fraction * r;
      if (sl > cap) {
        sx *= cap / sl;
        sy *= cap / sl;
      }
      if (std::hypot(sx, sy) < 1e-6) continue;
      const Point2D q{b.center.x_m + sx, b.center.y_m + sy};
      if (!c.covers(q.x_m, q.y_m)) continue;
      const double rq = bubble_radius(c, q);
      const bool valid = rq >= o_.min_bubble_radius_m || rq > b.radius_m;
      const bool joined =
          dist(q, a.center) <= a.radius_m + rq && dist(q, d.center) <= d.radius_m + rq;
      if (valid && joined) b = {q, rq};
    }
  }
}

BandStatus ElasticBand::refine(const ClearanceMap& c) noexcept {
  // Remove bubbles whose neighbours overlap enough without them.
  for (int i = 1; i + 1 < count_;) {
    const auto& a = bubbles_[static_cast<std::size_t>(i - 1)];
    const auto& d = bubbles_[static_cast<std::size_t>(i + 1)];
    if (dist(a.center, d.center) < o_.remove_overlap * (a.radius_m + d.radius_m)) {
      erase(i);
    } else {
      ++i;
    }
  }
  // Fill gaps with bubbles in the middle.
  for (int i = 0; i + 1 < count_;) {
    const auto& a = bubbles_[static_cast<std::size_t>(i)];
    const auto& d = bubbles_[static_cast<std::size_t>(i + 1)];
    if (dist(a.center, d.center) <= o_.overlap * (a.radius_m + d.radius_m)) {
      ++i;
      continue;
    }
    Point2D m{0.5 * (a.center.x_m + d.center.x_m), 0.5 * (a.center.y_m + d.center.y_m)};
    double rm = bubble_radius(c, m);
    if (rm < o_.min_bubble_radius_m) {
      Point2D side{};
      if (!detour(c, m, d.center.x_m - a.center.x_m, d.center.y_m - a.center.y_m, side)) {
        return BandStatus::kBroken;
      }
      m = side;
      rm = bubble_radius(c, m);
    }
    if (!insert(i + 1, Bubble{m, rm})) return BandStatus::kFull;
  }
  for (int i = 0; i < count_; ++i) {
    if (bubbles_[static_cast<std::size_t>(i)].radius_m < o_.min_bubble_radius_m) {
      return i == 0 ? BandStatus::kStartInCollision : BandStatus::kBroken;
    }
  }
  return BandStatus::kOk;
}

BandStatus ElasticBand::update(const Pose2D& robot, const ClearanceMap& c) noexcept {
  if (path_count_ == 0 || count_ == 0) return status_ = BandStatus::kNoPath;
  if (!std::isfinite(robot.x_m) || !std::isfinite(robot.y_m) || !std::isfinite(robot.yaw_rad)) {
    return status_ = BandStatus::kInvalidInput;
  }
  follow_robot(robot, c);
  for (int i = 1; i < count_; ++i) {
    auto& b = bubbles_[static_cast<std::size_t>(i)];
    b.radius_m = bubble_radius(c, b.center);  // the costmap changes under the band
  }
  if (bubbles_[0].radius_m < o_.min_bubble_radius_m) {
    return status_ = BandStatus::kStartInCollision;
  }
  blocked_ = false;
  status_ = connect(c);
  if (status_ != BandStatus::kOk) return status_;
  deform(c);
  bool trapped = false;
  for (int i = 1; i < count_; ++i) {
    trapped = trapped || bubbles_[static_cast<std::size_t>(i)].radius_m < o_.min_bubble_radius_m;
  }
  // An obstacle landed on the band and deforming did not free it: lay the band anew along
  // the path from the robot (going around what blocks it) rather than patch a tangle.
  if (trapped) return status_ = rebuild(robot, c, band_segment_join({robot.x_m, robot.y_m}));
  return status_ = refine(c);
}

BandStatus ElasticBand::hold(const Pose2D& robot, const ClearanceMap& c, double roll_m) noexcept {
  if (path_count_ == 0) return status_ = BandStatus::kNoPath;
  const Point2D r{robot.x_m, robot.y_m};
  if (!finite(r) || !std::isfinite(robot.yaw_rad) || !std::isfinite(roll_m)) {
    return status_ = BandStatus::kInvalidInput;
  }
  const Point2D end = path_[static_cast<std::size_t>(path_count_ - 1)];
  // Two bubbles even where they coincide: update() moves the first with the robot, and the
  // band must still end at the path's end when it takes over.
  bubbles_[0] = {r, bubble_radius(c, r)};
  bubbles_[1] = {end, bubble_radius(c, end)};
  count_ = 2;
  next_path_ = path_count_;
  blocked_ = false;
  // Turning in place needs no room beyond the footprint (only an obstacle inside it counts),
  // braking to a stop the distance it still rolls.
  if (bubbles_[0].radius_m < o_.min_turn_in_place_radius_m + std::max(0.0, roll_m)) {
    return status_ = BandStatus::kStartInCollision;
  }
  return status_ = BandStatus::kOk;
}

}  // namespace incline::core
