#include "drivers/sim/raycaster.h"

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>

namespace incline::drivers::sim {
namespace {

using Piece = RayCaster::Piece;

constexpr double kTiny = 1e-12;
constexpr double kInf = std::numeric_limits<double>::infinity();

// A prism in the frame of a centre line start→end (stairs steps, ramps) or a box's centre.
Piece prism(double ox, double oy, double yaw, double u0, double u1, double v0, double v1, double z0,
            double z1) {
  Piece p;
  p.kind = Piece::Kind::kPrism;
  p.ox = ox;
  p.oy = oy;
  p.c = std::cos(yaw);
  p.s = std::sin(yaw);
  p.u0 = u0;
  p.u1 = u1;
  p.v0 = v0;
  p.v1 = v1;
  p.z0 = z0;
  p.z1 = z1;
  return p;
}

Piece cylinder(double cx, double cy, double r, double z0, double z1) {
  Piece p;
  p.kind = Piece::Kind::kCylinder;
  p.ox = cx;
  p.oy = cy;
  p.u1 = r;
  p.z0 = z0;
  p.z1 = z1;
  return p;
}

void bound(Piece& p) {
  if (p.kind == Piece::Kind::kCylinder) {
    p.lo = {p.ox - p.u1, p.oy - p.u1, p.z0};
    p.hi = {p.ox + p.u1, p.oy + p.u1, p.z1};
    return;
  }
  p.lo = {kInf, kInf, p.z0};
  p.hi = {-kInf, -kInf, p.z1};
  for (double u : {p.u0, p.u1}) {
    for (double v : {p.v0, p.v1}) {
      const double x = p.ox + p.c * u - p.s * v;
      const double y = p.oy + p.s * u + p.c * v;
      p.lo.x() = std::min(p.lo.x(), x);
      p.lo.y() = std::min(p.lo.y(), y);
      p.hi.x() = std::max(p.hi.x(), x);
      p.hi.y() = std::max(p.hi.y(), y);
    }
  }
}

void decompose(const Primitive& prim, int index, std::vector<Piece>& out) {
  const std::size_t first = out.size();
  if (const auto* b = std::get_if<Box>(&prim.shape)) {
    const double cx = 0.5 * (b->min[0] + b->max[0]);
    const double cy = 0.5 * (b->min[1] + b->max[1]);
    const double hx = 0.5 * (b->max[0] - b->min[0]);
    const double hy = 0.5 * (b->max[1] - b->min[1]);
    out.push_back(prism(cx, cy, b->yaw_rad, -hx, hx, -hy, hy, b->min[2], b->max[2]));
  } else if (const auto* r = std::get_if<Ramp>(&prim.shape)) {
    const double len = r->length_m();
    const double yaw = std::atan2(r->end.y_m - r->start.y_m, r->end.x_m - r->start.x_m);
    Piece p = prism(r->start.x_m, r->start.y_m, yaw, 0.0, len, -r->width_m / 2, r->width_m / 2, 0.0,
                    std::max(r->z0_m, r->z1_m));
    p.sloped = true;
    p.a = r->z0_m;
    p.k = (r->z1_m - r->z0_m) / len;
    out.push_back(p);
  } else if (const auto* st = std::get_if<Stairs>(&prim.shape)) {
    const double len = st->length_m();
    const double run = len / st->steps;
    const double rise = std::abs(st->rise_m());
    const double yaw = std::atan2(st->end.y_m - st->start.y_m, st->end.x_m - st->start.x_m);
    for (int k = 0; k < st->steps; ++k) {
      // Same tread heights as world_truth's stair_height().
      const double top =
          st->z1_m > st->z0_m ? st->z0_m + (k + 1) * rise : st->z1_m + (st->steps - k) * rise;
      Piece p = prism(st->start.x_m, st->start.y_m, yaw, k * run, (k + 1) * run, -st->width_m / 2,
                      st->width_m / 2, 0.0, top);
      p.part = static_cast<std::int16_t>(k);
      out.push_back(p);
    }
  } else if (const auto* c = std::get_if<Cylinder>(&prim.shape)) {
    out.push_back(cylinder(c->centre.x_m, c->centre.y_m, c->radius_m, c->z_min_m, c->z_max_m));
  } else if (const auto* t = std::get_if<Table>(&prim.shape)) {
    const double dx = t->size_x_m / 2 - t->leg_radius_m;
    const double dy = t->size_y_m / 2 - t->leg_radius_m;
    const double under = t->height_m - t->top_m;
    const std::array<std::array<double, 2>, 4> corners{
        {{-dx, -dy}, {dx, -dy}, {dx, dy}, {-dx, dy}}};
    for (std::size_t k = 0; k < corners.size(); ++k) {
      Piece p = cylinder(t->centre.x_m + corners[k][0], t->centre.y_m + corners[k][1],
                         t->leg_radius_m, 0.0, under);
      p.part = static_cast<std::int16_t>(k);
      out.push_back(p);
    }
    Piece top = prism(t->centre.x_m, t->centre.y_m, 0.0, -t->size_x_m / 2, t->size_x_m / 2,
                      -t->size_y_m / 2, t->size_y_m / 2, under, t->height_m);
    top.part = 4;
    out.push_back(top);
  }
  for (std::size_t i = first; i < out.size(); ++i) {
    out[i].primitive = index;
    out[i].see_through = prim.see_through;
    bound(out[i]);
  }
}

// Clips [t0, t1] by the half-space  o + t·d  ≤ h  along one coordinate (den = d, num = h - o).
inline bool clip(double num, double den, double& t0, double& t1) noexcept {
  if (std::abs(den) < kTiny) return num >= 0.0;
  const double t = num / den;
  if (den > 0.0) {
    t1 = std::min(t1, t);
  } else {
    t0 = std::max(t0, t);
  }
  return t0 <= t1;
}

// Slab lo <= o + t·d <= hi.
inline bool slab(double o, double d, double lo, double hi, double& t0, double& t1) noexcept {
  if (std::abs(d) < kTiny) return o >= lo && o <= hi;
  const double inv = 1.0 / d;
  double ta = (lo - o) * inv;
  double tb = (hi - o) * inv;
  if (ta > tb) std::swap(ta, tb);
  t0 = std::max(t0, ta);
  t1 = std::min(t1, tb);
  return t0 <= t1;
}

// Entry range of the ray into a vertical cylinder, if below `best`.
inline bool hit_cylinder(double cx, double cy, double r, double z0, double z1,
                         const Eigen::Vector3d& o, const Eigen::Vector3d& d, double best,
                         double& t_out) noexcept {
  double t0 = 0.0;
  double t1 = best;
  if (!slab(o.z(), d.z(), z0, z1, t0, t1)) return false;
  const double px = o.x() - cx;
  const double py = o.y() - cy;
  const double a = d.x() * d.x() + d.y() * d.y();
  const double cc = px * px + py * py - r * r;
  if (a < kTiny) {
    if (cc > 0.0) return false;
  } else {
    const double b = px * d.x() + py * d.y();
    const double disc = b * b - a * cc;
    if (disc < 0.0) return false;
    const double sq = std::sqrt(disc);
    t0 = std::max(t0, (-b - sq) / a);
    t1 = std::min(t1, (-b + sq) / a);
    if (t0 > t1) return false;
  }
  t_out = t0;
  return true;
}

// Entry range of the ray into a piece, if below `best`.
inline bool hit_piece(const Piece& p, const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                      double best, double& t_out) noexcept {
  if (p.kind == Piece::Kind::kCylinder) {
    return hit_cylinder(p.ox, p.oy, p.u1, p.z0, p.z1, o, d, best, t_out);
  }
  double t0 = 0.0;
  double t1 = best;
  const double px = o.x() - p.ox;
  const double py = o.y() - p.oy;
  const double ou = px * p.c + py * p.s;
  const double ov = -px * p.s + py * p.c;
  const double du = d.x() * p.c + d.y() * p.s;
  const double dv = -d.x() * p.s + d.y() * p.c;
  if (!slab(o.z(), d.z(), p.z0, p.z1, t0, t1)) return false;
  if (!slab(ou, du, p.u0, p.u1, t0, t1)) return false;
  if (!slab(ov, dv, p.v0, p.v1, t0, t1)) return false;
  // Sloped top: z - k·u <= a.
  if (p.sloped && !clip(p.a - (o.z() - p.k * ou), d.z() - p.k * du, t0, t1)) return false;
  t_out = t0;
  return true;
}

}  // namespace

ActorSet::ActorSet(const World& world)
    : ActorSet(world, [&] {
        std::vector<int> all(world.actors.size());
        std::iota(all.begin(), all.end(), 0);
        return all;
      }()) {}

ActorSet::ActorSet(const World& world, std::vector<int> active)
    : world_(&world), active_(std::move(active)), discs_(active_.size()) {}

core::Expected<ActorSet> ActorSet::with_active(const World& world,
                                               const std::vector<std::string>& ids) {
  std::vector<int> active;
  for (const auto& id : ids) {
    int found = -1;
    for (std::size_t i = 0; i < world.actors.size(); ++i) {
      if (world.actors[i].id == id) found = static_cast<int>(i);
    }
    if (found < 0)
      return core::Error{"unknown actor '" + id + "' (not in world " + world.name + ")"};
    if (std::find(active.begin(), active.end(), found) == active.end()) active.push_back(found);
  }
  return ActorSet(world, std::move(active));
}

ActorSet ActorSet::none(const World& world) {
  return ActorSet(world, {});
}

void ActorSet::update(double t_s) noexcept {
  present_ = 0;
  for (int i : active_) {
    const Actor& a = world_->actors[static_cast<std::size_t>(i)];
    const auto pos = a.position_at(t_s);
    if (!pos) continue;
    discs_[present_++] = ActorDisc{pos->x_m, pos->y_m, a.radius_m, a.height_m, i};
  }
}

bool ActorSet::is_active(int actor_index) const noexcept {
  return std::find(active_.begin(), active_.end(), actor_index) != active_.end();
}

RayCaster::RayCaster(const World& world, const Options& options)
    : extent_x_m_(world.extent[0]), extent_y_m_(world.extent[1]) {
  for (std::size_t i = 0; i < world.primitives.size(); ++i) {
    decompose(world.primitives[i], static_cast<int>(i), pieces_);
  }
  brute_force_ = pieces_.size() <= options.brute_force_max_pieces;
  cell_m_ = options.cell_m > 0.0 ? options.cell_m : 0.5;
  auto cells = [&](double h, double extent) {
    return std::max(1, static_cast<int>(std::ceil(extent / h - 1e-9)));
  };
  while (static_cast<double>(cells(cell_m_, extent_x_m_)) * cells(cell_m_, extent_y_m_) >
         std::max(1, options.max_cells)) {
    cell_m_ *= 2.0;
  }
  nx_ = cells(cell_m_, extent_x_m_);
  ny_ = cells(cell_m_, extent_y_m_);

  // Count, then fill (compressed rows). A piece goes into every cell its box overlaps.
  auto range = [&](const Piece& p, int& x0, int& x1, int& y0, int& y1) {
    x0 = std::clamp(static_cast<int>(std::floor(p.lo.x() / cell_m_)), 0, nx_ - 1);
    x1 = std::clamp(static_cast<int>(std::floor(p.hi.x() / cell_m_)), 0, nx_ - 1);
    y0 = std::clamp(static_cast<int>(std::floor(p.lo.y() / cell_m_)), 0, ny_ - 1);
    y1 = std::clamp(static_cast<int>(std::floor(p.hi.y() / cell_m_)), 0, ny_ - 1);
  };
  const auto n_cells = static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  cell_start_.assign(n_cells + 1, 0);
  for (const Piece& p : pieces_) {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    range(p, x0, x1, y0, y1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) ++cell_start_[static_cast<std::size_t>(y * nx_ + x) + 1];
    }
  }
  for (std::size_t i = 0; i < n_cells; ++i) cell_start_[i + 1] += cell_start_[i];
  cell_pieces_.resize(cell_start_[n_cells]);
  std::vector<std::uint32_t> fill(cell_start_.begin(), cell_start_.end() - 1);
  for (std::size_t i = 0; i < pieces_.size(); ++i) {
    int x0 = 0, x1 = 0, y0 = 0, y1 = 0;
    range(pieces_[i], x0, x1, y0, y1);
    for (int y = y0; y <= y1; ++y) {
      for (int x = x0; x <= x1; ++x) {
        cell_pieces_[fill[static_cast<std::size_t>(y * nx_ + x)]++] = static_cast<std::uint32_t>(i);
      }
    }
  }
  // Chebyshev distance (in cells, capped) from each cell to the nearest non-empty one, by two
  // chamfer passes: what a ray may skip without looking.
  constexpr int kCap = 255;
  std::vector<int> dist(n_cells, kCap);
  for (std::size_t i = 0; i < n_cells; ++i) {
    if (cell_start_[i + 1] > cell_start_[i]) dist[i] = 0;
  }
  auto at = [&](int x, int y) -> int& { return dist[static_cast<std::size_t>(y * nx_ + x)]; };
  for (int y = 0; y < ny_; ++y) {
    for (int x = 0; x < nx_; ++x) {
      int& v = at(x, y);
      if (x > 0) v = std::min(v, at(x - 1, y) + 1);
      if (y > 0) v = std::min(v, at(x, y - 1) + 1);
      if (x > 0 && y > 0) v = std::min(v, at(x - 1, y - 1) + 1);
      if (x + 1 < nx_ && y > 0) v = std::min(v, at(x + 1, y - 1) + 1);
    }
  }
  for (int y = ny_ - 1; y >= 0; --y) {
    for (int x = nx_ - 1; x >= 0; --x) {
      int& v = at(x, y);
      if (x + 1 < nx_) v = std::min(v, at(x + 1, y) + 1);
      if (y + 1 < ny_) v = std::min(v, at(x, y + 1) + 1);
      if (x + 1 < nx_ && y + 1 < ny_) v = std::min(v, at(x + 1, y + 1) + 1);
      if (x > 0 && y + 1 < ny_) v = std::min(v, at(x - 1, y + 1) + 1);
    }
  }
  cell_skip_.resize(n_cells);
  for (std::size_t i = 0; i < n_cells; ++i) cell_skip_[i] = static_cast<std::uint8_t>(dist[i]);
}

void RayCaster::walk(const Eigen::Vector3d& o, const Eigen::Vector3d& d, std::uint8_t mask,
                     double& best_t, RayHit& best) const noexcept {
  // The part of the ray over the grid's rectangle.
  double t_in = 0.0;
  double t_out = best_t;
  const double gx = nx_ * cell_m_;
  const double gy = ny_ * cell_m_;
  if (!slab(o.x(), d.x(), 0.0, gx, t_in, t_out) || !slab(o.y(), d.y(), 0.0, gy, t_in, t_out)) {
    return;
  }
  const double px = o.x() + t_in * d.x();
  const double py = o.y() + t_in * d.y();
  int ix = std::clamp(static_cast<int>(std::floor(px / cell_m_)), 0, nx_ - 1);
  int iy = std::clamp(static_cast<int>(std::floor(py / cell_m_)), 0, ny_ - 1);
  const int step_x = d.x() > 0.0 ? 1 : -1;
  const int step_y = d.y() > 0.0 ? 1 : -1;
  const bool move_x = std::abs(d.x()) >= kTiny;
  const bool move_y = std::abs(d.y()) >= kTiny;
  double next_x = move_x ? ((ix + (step_x > 0 ? 1 : 0)) * cell_m_ - o.x()) / d.x() : kInf;
  double next_y = move_y ? ((iy + (step_y > 0 ? 1 : 0)) * cell_m_ - o.y()) / d.y() : kInf;
  const double delta_x = move_x ? cell_m_ / std::abs(d.x()) : kInf;
  const double delta_y = move_y ? cell_m_ / std::abs(d.y()) : kInf;

  // Pieces already tested (a piece spanning several cells is intersected once); pieces past
  // the first 512 are simply re-tested, which is correct, only slower.
  std::array<std::uint64_t, 8> tested{};
  for (;;) {
    const std::size_t cell = static_cast<std::size_t>(iy * nx_ + ix);
    const int skip = cell_skip_[cell];
    if (skip >= 2) {
      // Every cell within Chebyshev distance skip - 1 is empty: jump to where the ray leaves
      // that square and continue from the cell it enters there.
      const int r = skip - 1;
      const double tx =
          move_x ? ((ix + step_x * r + (step_x > 0 ? 1 : 0)) * cell_m_ - o.x()) / d.x() : kInf;
      const double ty =
          move_y ? ((iy + step_y * r + (step_y > 0 ? 1 : 0)) * cell_m_ - o.y()) / d.y() : kInf;
      const double t_jump = std::min(tx, ty);
      if (t_jump >= best_t || t_jump >= t_out) return;
      if (tx <= ty) {
        ix += step_x * (r + 1);
        if (ix < 0 || ix >= nx_) return;
        iy = std::clamp(static_cast<int>(std::floor((o.y() + t_jump * d.y()) / cell_m_)), iy - r,
                        iy + r);
      } else {
        iy += step_y * (r + 1);
        if (iy < 0 || iy >= ny_) return;
        ix = std::clamp(static_cast<int>(std::floor((o.x() + t_jump * d.x()) / cell_m_)), ix - r,
                        ix + r);
      }
      next_x = move_x ? ((ix + (step_x > 0 ? 1 : 0)) * cell_m_ - o.x()) / d.x() : kInf;
      next_y = move_y ? ((iy + (step_y > 0 ? 1 : 0)) * cell_m_ - o.y()) / d.y() : kInf;
      continue;
    }
    for (std::uint32_t j = cell_start_[cell]; j < cell_start_[cell + 1]; ++j) {
      const std::uint32_t pi = cell_pieces_[j];
      if (pi < 512) {
        const std::uint64_t bit = std::uint64_t{1} << (pi & 63u);
        std::uint64_t& word = tested[pi >> 6];
        if ((word & bit) != 0) continue;
        word |= bit;
      }
      const Piece& p = pieces_[pi];
      if ((p.see_through & mask) != 0) continue;
      double t = 0.0;
      if (hit_piece(p, o, d, best_t, t) && t <= best_t) {
        best_t = t;
        best = RayHit{HitKind::kPrimitive, t, p.primitive, p.part};
      }
    }
    const double t_exit = std::min(next_x, next_y);
    if (t_exit >= best_t || t_exit >= t_out) return;
    if (next_x < next_y) {
      ix += step_x;
      next_x += delta_x;
      if (ix < 0 || ix >= nx_) return;
    } else {
      iy += step_y;
      next_y += delta_y;
      if (iy < 0 || iy >= ny_) return;
    }
  }
}

void RayCaster::floor_and_actors(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                 std::span<const ActorDisc> actors, double& best_t,
                                 RayHit& best) const noexcept {
  if (d.z() < -kTiny && o.z() >= 0.0) {
    const double t = -o.z() / d.z();
    const double x = o.x() + t * d.x();
    const double y = o.y() + t * d.y();
    if (t <= best_t && x >= 0.0 && y >= 0.0 && x <= extent_x_m_ && y <= extent_y_m_) {
      best_t = t;
      best = RayHit{HitKind::kFloor, t, -1, -1};
    }
  }
  for (const ActorDisc& a : actors) {
    double t = 0.0;
    if (hit_cylinder(a.x_m, a.y_m, a.radius_m, 0.0, a.height_m, o, d, best_t, t) && t <= best_t) {
      best_t = t;
      best = RayHit{HitKind::kActor, t, a.actor, 0};
    }
  }
}

RayHit RayCaster::cast(const Ray& ray, double max_range_m, Visibility visibility,
                       std::span<const ActorDisc> actors) const noexcept {
  RayHit best;
  double best_t = max_range_m;
  // The floor and the actors first: most downward rays end there, and their range shortens
  // the walk.
  floor_and_actors(ray.origin, ray.direction, actors, best_t, best);
  const auto mask = static_cast<std::uint8_t>(visibility);
  if (brute_force_) {
    for (const Piece& p : pieces_) {
      if ((p.see_through & mask) != 0) continue;
      double t = 0.0;
      if (hit_piece(p, ray.origin, ray.direction, best_t, t) && t <= best_t) {
        best_t = t;
        best = RayHit{HitKind::kPrimitive, t, p.primitive, p.part};
      }
    }
  } else if (!pieces_.empty()) {
    walk(ray.origin, ray.direction, mask, best_t, best);
  }
  return best;
}

std::size_t RayCaster::gather(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi,
                              Visibility visibility, std::span<std::uint32_t> out) const noexcept {
  const auto mask = static_cast<std::uint8_t>(visibility);
  std::size_t n = 0;
  if (pieces_.empty()) return 0;
  const int x0 = std::clamp(static_cast<int>(std::floor(lo.x() / cell_m_)), 0, nx_ - 1);
  const int x1 = std::clamp(static_cast<int>(std::floor(hi.x() / cell_m_)), 0, nx_ - 1);
  const int y0 = std::clamp(static_cast<int>(std::floor(lo.y() / cell_m_)), 0, ny_ - 1);
  const int y1 = std::clamp(static_cast<int>(std::floor(hi.y() / cell_m_)), 0, ny_ - 1);
  for (int y = y0; y <= y1; ++y) {
    for (int x = x0; x <= x1; ++x) {
      const std::size_t cell = static_cast<std::size_t>(y * nx_ + x);
      for (std::uint32_t j = cell_start_[cell]; j < cell_start_[cell + 1]; ++j) {
        const std::uint32_t pi = cell_pieces_[j];
        const Piece& p = pieces_[pi];
        if ((p.see_through & mask) != 0) continue;
        if (p.lo.x() > hi.x() || p.hi.x() < lo.x() || p.lo.y() > hi.y() || p.hi.y() < lo.y() ||
            p.lo.z() > hi.z() || p.hi.z() < lo.z()) {
          continue;
        }
        const std::size_t seen = std::min(n, out.size());
        if (std::find(out.begin(), out.begin() + static_cast<std::ptrdiff_t>(seen), pi) !=
            out.begin() + static_cast<std::ptrdiff_t>(seen)) {
          continue;
        }
        if (n < out.size()) out[n] = pi;
        ++n;
        if (n > out.size()) return n;
      }
    }
  }
  return n;
}

RayHit RayCaster::cast_among(const Ray& ray, double max_range_m,
                             std::span<const std::uint32_t> pieces,
                             std::span<const ActorDisc> actors) const noexcept {
  RayHit best;
  double best_t = max_range_m;
  floor_and_actors(ray.origin, ray.direction, actors, best_t, best);
  for (const std::uint32_t pi : pieces) {
    const Piece& p = pieces_[pi];
    double t = 0.0;
    if (hit_piece(p, ray.origin, ray.direction, best_t, t) && t <= best_t) {
      best_t = t;
      best = RayHit{HitKind::kPrimitive, t, p.primitive, p.part};
    }
  }
  return best;
}

}  // namespace incline::drivers::sim
