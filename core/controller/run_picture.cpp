#include "core/controller/run_picture.h"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <numbers>
#include <variant>

#include <cairo.h>

namespace incline::core::controller {
namespace {

struct Canvas {
  double px_per_m = 60.0;
  double margin = 20.0;
  double x0 = 0.0;  // world origin of the drawing
  double y0 = 0.0;
  double height_m = 0.0;
  [[nodiscard]] double px(double x) const { return margin + (x - x0) * px_per_m; }
  [[nodiscard]] double py(double y) const { return margin + (height_m - (y - y0)) * px_per_m; }
};

void line_to(cairo_t* cr, const Canvas& c, double x, double y, bool move) {
  if (move) {
    cairo_move_to(cr, c.px(x), c.py(y));
  } else {
    cairo_line_to(cr, c.px(x), c.py(y));
  }
}

void outline_polygon(cairo_t* cr, const Canvas& c, const std::vector<Point2D>& pts) {
  for (std::size_t i = 0; i < pts.size(); ++i) line_to(cr, c, pts[i].x_m, pts[i].y_m, i == 0);
  cairo_close_path(cr);
  cairo_stroke(cr);
}

std::vector<Point2D> strip(const Point2D& a, const Point2D& b, double width) {
  const double dx = b.x_m - a.x_m;
  const double dy = b.y_m - a.y_m;
  const double len = std::hypot(dx, dy);
  const double nx = -dy / len * width / 2.0;
  const double ny = dx / len * width / 2.0;
  return {{a.x_m + nx, a.y_m + ny},
          {b.x_m + nx, b.y_m + ny},
          {b.x_m - nx, b.y_m - ny},
          {a.x_m - nx, a.y_m - ny}};
}

void draw_primitives(cairo_t* cr, const Canvas& c, const drivers::sim::World& w) {
  using namespace drivers::sim;
  cairo_set_line_width(cr, 1.0);
  for (const auto& p : w.primitives) {
    if (const auto* b = std::get_if<Box>(&p.shape)) {
      const double cx = 0.5 * (b->min[0] + b->max[0]);
      const double cy = 0.5 * (b->min[1] + b->max[1]);
      const double hx = 0.5 * (b->max[0] - b->min[0]);
      const double hy = 0.5 * (b->max[1] - b->min[1]);
      const double cs = std::cos(b->yaw_rad);
      const double sn = std::sin(b->yaw_rad);
      std::vector<Point2D> pts;
      for (const auto& [sx, sy] : {std::pair{-1.0, -1.0}, {1.0, -1.0}, {1.0, 1.0}, {-1.0, 1.0}}) {
        pts.push_back({cx + cs * sx * hx - sn * sy * hy, cy + sn * sx * hx + cs * sy * hy});
      }
      cairo_set_source_rgba(cr, 0.35, 0.35, 0.6, 0.8);
      outline_polygon(cr, c, pts);
    } else if (const auto* r = std::get_if<Ramp>(&p.shape)) {
      cairo_set_source_rgba(cr, 0.1, 0.6, 0.2, 0.9);
      outline_polygon(cr, c, strip(r->start, r->end, r->width_m));
    } else if (const auto* s = std::get_if<Stairs>(&p.shape)) {
      cairo_set_source_rgba(cr, 0.8, 0.1, 0.1, 0.9);
      outline_polygon(cr, c, strip(s->start, s->end, s->width_m));
      for (int k = 1; k < s->steps; ++k) {
        const double f = static_cast<double>(k) / s->steps;
        const Point2D a{s->start.x_m + f * (s->end.x_m - s->start.x_m),
                        s->start.y_m + f * (s->end.y_m - s->start.y_m)};
        const auto st = strip(a, s->end, s->width_m);
        line_to(cr, c, st[0].x_m, st[0].y_m, true);
        line_to(cr, c, st[3].x_m, st[3].y_m, false);
        cairo_stroke(cr);
      }
    } else if (const auto* cy = std::get_if<Cylinder>(&p.shape)) {
      cairo_set_source_rgba(cr, 0.35, 0.35, 0.6, 0.8);
      cairo_arc(cr, c.px(cy->centre.x_m), c.py(cy->centre.y_m), cy->radius_m * c.px_per_m, 0,
                2 * std::numbers::pi);
      cairo_stroke(cr);
    } else if (const auto* t = std::get_if<Table>(&p.shape)) {
      cairo_set_source_rgba(cr, 0.55, 0.35, 0.1, 0.8);
      const double hx = t->size_x_m / 2;
      const double hy = t->size_y_m / 2;
      outline_polygon(cr, c,
                      {{t->centre.x_m - hx, t->centre.y_m - hy},
                       {t->centre.x_m + hx, t->centre.y_m - hy},
                       {t->centre.x_m + hx, t->centre.y_m + hy},
                       {t->centre.x_m - hx, t->centre.y_m + hy}});
    }
  }
}

void text(cairo_t* cr, double x, double y, const std::string& s, double size = 12.0) {
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, s.c_str());
}

}  // namespace

Expected<void> write_run_picture(const std::string& path, const drivers::sim::Task& task,
                                 const MapBundle& maps, const NavRunResult& res) {
  const auto& g = maps.traversable.geometry();
  Canvas c;
  c.x0 = g.origin.x_m;
  c.y0 = g.origin.y_m;
  const double w_m = g.width * g.resolution_m;
  c.height_m = g.height * g.resolution_m;
  c.px_per_m = std::clamp(900.0 / std::max(w_m, 1.0), 10.0, 80.0);
  const int legend_h = 120;
  const int W = static_cast<int>(2 * c.margin + w_m * c.px_per_m);
  const int H = static_cast<int>(2 * c.margin + c.height_m * c.px_per_m) + legend_h;
  cairo_surface_t* surf = cairo_image_surface_create(CAIRO_FORMAT_RGB24, W, H);
  cairo_t* cr = cairo_create(surf);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);

  // The traversable map.
  const double cell = g.resolution_m * c.px_per_m;
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const auto v = maps.traversable.at(x, y);
      if (v >= 0 && v < 50) continue;
      if (v < 0) {
        cairo_set_source_rgb(cr, 0.78, 0.78, 0.78);
      } else {
        cairo_set_source_rgb(cr, 0.15, 0.15, 0.15);
      }
      double wx = 0.0;
      double wy = 0.0;
      g.cell_to_world({x, y}, wx, wy);
      cairo_rectangle(cr, c.px(wx) - cell / 2, c.py(wy) - cell / 2, cell + 0.5, cell + 0.5);
      cairo_fill(cr);
    }
  }
  draw_primitives(cr, c, task.world);

  // RRT trees.
  cairo_set_line_width(cr, 0.7);
  for (const auto& p : res.plans) {
    for (int t = 0; t < 2; ++t) {
      if (t == 0) {
        cairo_set_source_rgba(cr, 0.2, 0.4, 0.9, 0.5);
      } else {
        cairo_set_source_rgba(cr, 0.95, 0.55, 0.1, 0.5);
      }
      for (const auto& [a, b] : p.tree_segments[t]) {
        line_to(cr, c, a.x_m, a.y_m, true);
        line_to(cr, c, b.x_m, b.y_m, false);
      }
      cairo_stroke(cr);
    }
  }
  // Global paths: replans thin, the first thick.
  for (std::size_t i = res.plans.size(); i-- > 0;) {
    const auto& p = res.plans[i];
    if (p.path.size() < 2) continue;
    const bool first = i == 0;
    cairo_set_line_width(cr, first ? 3.0 : 1.5);
    cairo_set_source_rgba(cr, 0.0, 0.65, 0.2, first ? 0.95 : 0.7);
    for (std::size_t k = 0; k < p.path.size(); ++k) {
      line_to(cr, c, p.path[k].x_m, p.path[k].y_m, k == 0);
    }
    cairo_stroke(cr);
  }
  // Trajectories: truth solid red, estimate dashed blue; safety stops as red dots.
  cairo_set_line_width(cr, 2.0);
  cairo_set_source_rgb(cr, 0.85, 0.05, 0.05);
  for (std::size_t k = 0; k < res.trace.size(); ++k) {
    line_to(cr, c, res.trace[k].truth.x_m, res.trace[k].truth.y_m, k == 0);
  }
  cairo_stroke(cr);
  const double dash[] = {5.0, 3.0};
  cairo_set_dash(cr, dash, 2, 0);
  cairo_set_line_width(cr, 1.3);
  cairo_set_source_rgb(cr, 0.1, 0.2, 0.95);
  bool started = false;
  for (const auto& s : res.trace) {
    if (!s.tracking) {
      started = false;
      continue;
    }
    line_to(cr, c, s.estimate.x_m, s.estimate.y_m, !started);
    started = true;
  }
  cairo_stroke(cr);
  cairo_set_dash(cr, nullptr, 0, 0);
  bool was_stopped = false;
  for (const auto& s : res.trace) {
    if (s.stopped_by_safety && !was_stopped && s.t_s > 1.0) {
      cairo_set_source_rgb(cr, 1.0, 0.0, 0.6);
      cairo_arc(cr, c.px(s.truth.x_m), c.py(s.truth.y_m), 5, 0, 2 * std::numbers::pi);
      cairo_fill(cr);
    }
    was_stopped = s.stopped_by_safety;
  }
  for (const auto& e : res.safety_events) {
    cairo_set_source_rgb(cr, 1.0, 0.0, 0.0);
    cairo_set_line_width(cr, 2.5);
    const double x = c.px(e.where.x_m);
    const double y = c.py(e.where.y_m);
    cairo_move_to(cr, x - 7, y - 7);
    cairo_line_to(cr, x + 7, y + 7);
    cairo_move_to(cr, x - 7, y + 7);
    cairo_line_to(cr, x + 7, y - 7);
    cairo_stroke(cr);
  }
  // Start and goals.
  if (task.navigation) {
    const auto& nav = *task.navigation;
    cairo_set_source_rgb(cr, 0.0, 0.0, 0.0);
    cairo_set_line_width(cr, 2.0);
    const auto& s = nav.start;
    cairo_arc(cr, c.px(s.x_m), c.py(s.y_m), 6, 0, 2 * std::numbers::pi);
    cairo_stroke(cr);
    line_to(cr, c, s.x_m, s.y_m, true);
    line_to(cr, c, s.x_m + 0.4 * std::cos(s.yaw_rad), s.y_m + 0.4 * std::sin(s.yaw_rad), false);
    cairo_stroke(cr);
    for (const auto& gl : nav.goals) {
      cairo_set_source_rgb(cr, 0.0, 0.55, 0.0);
      cairo_arc(cr, c.px(gl.pose.x_m), c.py(gl.pose.y_m), gl.tolerance_xy_m * c.px_per_m + 4, 0,
                2 * std::numbers::pi);
      cairo_stroke(cr);
    }
  }

  // Legend.
  const auto& r = res.report;
  const double ly = 2 * c.margin + c.height_m * c.px_per_m + 8;
  cairo_set_source_rgb(cr, 0, 0, 0);
  char buf[512];
  std::snprintf(buf, sizeof buf, "%s (seed %llu): %s, %s — %.1f s, %.2f m, %.2f m/s",
                r.task.c_str(), static_cast<unsigned long long>(r.seed),
                service::report_success(r) ? "success" : "FAILED", service::to_string(r.outcome),
                r.time_s, r.distance_m, r.avg_speed_mps);
  text(cr, c.margin, ly + 12, buf, 14);
  std::snprintf(buf, sizeof buf,
                "plans %llu (median %.2f ms, max %.2f ms, %llu replans) | collisions %llu, stair "
                "entries %llu | localization RMS %.1f cm / %.2f deg | deadline misses %llu",
                static_cast<unsigned long long>(r.planning.count), r.planning.median_ms,
                r.planning.max_ms, static_cast<unsigned long long>(r.planning.replans),
                static_cast<unsigned long long>(r.safety.collisions),
                static_cast<unsigned long long>(r.safety.stair_entries),
                100.0 * r.localization.rms_xy_m,
                r.localization.rms_yaw_rad * 180.0 / std::numbers::pi,
                static_cast<unsigned long long>(r.rt.deadline_misses));
  text(cr, c.margin, ly + 32, buf, 11);
  struct Key {
    double r, g, b;
    const char* label;
  };
  const Key keys[] = {{0.0, 0.65, 0.2, "global path (VSS-RRT)"},
                      {0.2, 0.4, 0.9, "start tree"},
                      {0.95, 0.55, 0.1, "goal tree"},
                      {0.85, 0.05, 0.05, "driven (truth)"},
                      {0.1, 0.2, 0.95, "AMCL estimate"},
                      {1.0, 0.0, 0.6, "safety stop"}};
  double kx = c.margin;
  for (const auto& k : keys) {
    cairo_set_source_rgb(cr, k.r, k.g, k.b);
    cairo_rectangle(cr, kx, ly + 48, 18, 8);
    cairo_fill(cr);
    cairo_set_source_rgb(cr, 0, 0, 0);
    text(cr, kx + 22, ly + 56, k.label, 11);
    kx += 24 + 7.0 * static_cast<double>(std::string(k.label).size()) + 12;
  }
  text(cr, c.margin, ly + 80,
       "map: black untraversable, grey unknown, white free; outlines: ramp green, stairs red, "
       "tables brown, solids blue",
       10);

  cairo_surface_flush(surf);
  const auto st = cairo_surface_write_to_png(surf, path.c_str());
  cairo_destroy(cr);
  cairo_surface_destroy(surf);
  if (st != CAIRO_STATUS_SUCCESS) {
    return Error{path + ": cannot write the PNG (" + cairo_status_to_string(st) + ")"};
  }
  return {};
}

}  // namespace incline::core::controller
