#include "maps/traverse/map_outputs.h"

#include <cairo.h>

#include <algorithm>
#include <array>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <system_error>

#include "maps/grid/map_io.h"

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

struct Rgb {
  double r, g, b;
};

Rgb cell_colour(std::int8_t v) {
  if (v < 0) return {0.80, 0.80, 0.80};
  if (v >= 50) return {0.0, 0.0, 0.0};
  return {1.0, 1.0, 1.0};
}

Rgb reason_colour(CellReason r) {
  switch (r) {
    case CellReason::kUnknown: return {0.80, 0.80, 0.80};
    case CellReason::kFree: return {1.0, 1.0, 1.0};
    case CellReason::kSlope: return {0.55, 0.85, 0.55};
    case CellReason::kObstacle: return {0.0, 0.0, 0.0};
    case CellReason::kSteep: return {0.85, 0.20, 0.20};
    case CellReason::kStep: return {0.20, 0.35, 0.85};
    case CellReason::kStairTop: return {0.60, 0.20, 0.75};
    case CellReason::kNarrowPatch: return {0.95, 0.55, 0.10};
    case CellReason::kSlopeEdge: return {0.10, 0.55, 0.25};
    case CellReason::kStairs: return {0.55, 0.30, 0.10};
  }
  return {1, 0, 1};
}

// Draws a w x h cell image at (x0, y0) with `scale` pixels per cell, row 0 at the bottom.
template <class Colour>
void draw_cells(cairo_t* cr, int w, int h, double x0, double y0, double scale, Colour colour) {
  cairo_surface_t* img = cairo_image_surface_create(CAIRO_FORMAT_RGB24, w, h);
  cairo_surface_flush(img);
  unsigned char* data = cairo_image_surface_get_data(img);
  const int stride = cairo_image_surface_get_stride(img);
  for (int y = 0; y < h; ++y) {
    auto* row = reinterpret_cast<std::uint32_t*>(data + static_cast<std::ptrdiff_t>(h - 1 - y) * stride);
    for (int x = 0; x < w; ++x) {
      const Rgb c = colour(static_cast<std::size_t>(y) * static_cast<std::size_t>(w) +
                           static_cast<std::size_t>(x));
      const auto q = [](double v) { return static_cast<std::uint32_t>(std::lround(v * 255.0)); };
      row[x] = (q(c.r) << 16) | (q(c.g) << 8) | q(c.b);
    }
  }
  cairo_surface_mark_dirty(img);
  cairo_save(cr);
  cairo_translate(cr, x0, y0);
  cairo_scale(cr, scale, scale);
  cairo_set_source_surface(cr, img, 0, 0);
  cairo_pattern_set_filter(cairo_get_source(cr), CAIRO_FILTER_NEAREST);
  cairo_paint(cr);
  cairo_restore(cr);
  cairo_surface_destroy(img);
  cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
  cairo_set_line_width(cr, 1.0);
  cairo_rectangle(cr, x0 - 0.5, y0 - 0.5, w * scale + 1, h * scale + 1);
  cairo_stroke(cr);
}

void label(cairo_t* cr, double x, double y, const std::string& text, double size) {
  cairo_set_source_rgb(cr, 0.1, 0.1, 0.1);
  cairo_select_font_face(cr, "sans-serif", CAIRO_FONT_SLANT_NORMAL, CAIRO_FONT_WEIGHT_NORMAL);
  cairo_set_font_size(cr, size);
  cairo_move_to(cr, x, y);
  cairo_show_text(cr, text.c_str());
}

}  // namespace

core::Expected<void> write_traverse_png(const TraversableMap& map, const std::string& path) {
  const int w = map.grid.width();
  const int h = map.grid.height();
  if (w <= 0 || h <= 0) return core::Error{path + ": empty map"};
  // Layers as thumbnails in a grid on the left; the traversable map and the reasons at twice
  // the thumbnail scale on the right.
  const double big = std::clamp(900.0 / std::max(w, h), 1.0, 4.0);
  const double small = big / 2.0;
  const int k = static_cast<int>(map.layers.size());
  const int cols = std::max(1, static_cast<int>(std::ceil(std::sqrt(std::max(k, 1)))));
  const int rows_n = k > 0 ? (k + cols - 1) / cols : 0;
  const double pad = 10.0;
  const double title = 18.0;
  const double lw = w * small;
  const double lh = h * small;
  const double left_w = k > 0 ? cols * (lw + pad) + pad : 0.0;
  const double bw = w * big;
  const double bh = h * big;
  const double width = left_w + 2 * (bw + pad) + pad;
  const double height = std::max(rows_n * (lh + title + pad) + pad, bh + title + 2 * pad + 60.0);
  cairo_surface_t* surface = cairo_image_surface_create(
      CAIRO_FORMAT_RGB24, static_cast<int>(std::ceil(width)), static_cast<int>(std::ceil(height)));
  cairo_t* cr = cairo_create(surface);
  cairo_set_antialias(cr, CAIRO_ANTIALIAS_NONE);
  cairo_set_source_rgb(cr, 1, 1, 1);
  cairo_paint(cr);
  for (int i = 0; i < k; ++i) {
    const auto& layer = map.layers[static_cast<std::size_t>(i)];
    const double x0 = pad + (i % cols) * (lw + pad);
    const double y0 = pad + (i / cols) * (lh + title + pad) + title;
    char text[96];
    std::snprintf(text, sizeof text, "layer %d: z %.2f-%.2f m", i, layer.z_min_m, layer.z_max_m);
    label(cr, x0, y0 - 5, text, 11);
    draw_cells(cr, w, h, x0, y0, small,
               [&](std::size_t c) { return cell_colour(layer.grid.data()[c]); });
  }
  const double tx = left_w + pad;
  const double ty = pad + title;
  label(cr, tx, ty - 5, std::string("traversable map (") + to_string(map.method) + ")", 13);
  draw_cells(cr, w, h, tx, ty, big, [&](std::size_t c) { return cell_colour(map.grid.data()[c]); });
  const double rx = tx + bw + pad;
  label(cr, rx, ty - 5, "why", 13);
  draw_cells(cr, w, h, rx, ty, big, [&](std::size_t c) { return reason_colour(map.reason[c]); });
  // Legend of the reasons.
  const std::array<CellReason, 10> all = {
      CellReason::kFree,     CellReason::kSlope,       CellReason::kObstacle, CellReason::kSteep,
      CellReason::kStep,     CellReason::kStairs,      CellReason::kStairTop,
      CellReason::kNarrowPatch, CellReason::kSlopeEdge, CellReason::kUnknown};
  double lx = rx;
  const double ly = ty + bh + 2 * pad;
  for (CellReason r : all) {
    const Rgb c = reason_colour(r);
    cairo_set_source_rgb(cr, c.r, c.g, c.b);
    cairo_rectangle(cr, lx, ly, 12, 12);
    cairo_fill_preserve(cr);
    cairo_set_source_rgb(cr, 0.3, 0.3, 0.3);
    cairo_stroke(cr);
    label(cr, lx + 16, ly + 10, to_string(r), 11);
    lx += 22 + 7.0 * static_cast<double>(std::string(to_string(r)).size());
    if (lx > rx + bw - 60) {
      lx = rx;
    }
  }
  cairo_destroy(cr);
  const cairo_status_t st = cairo_surface_write_to_png(surface, path.c_str());
  cairo_surface_destroy(surface);
  if (st != CAIRO_STATUS_SUCCESS) {
    return core::Error{path + ": cannot write PNG (" + cairo_status_to_string(st) + ")"};
  }
  return {};
}

core::Expected<void> write_map_dir(const TraversableMap& map, const std::string& dir) {
  std::error_code ec;
  fs::create_directories(dir, ec);
  if (ec) return core::Error{dir + ": cannot create directory (" + ec.message() + ")"};
  const fs::path d(dir);
  if (auto r = save_map(map.grid, (d / "traversable.yaml").string()); !r) return r;
  for (std::size_t i = 0; i < map.layers.size(); ++i) {
    const auto p = d / ("layer_" + std::to_string(i) + ".yaml");
    if (auto r = save_map(map.layers[i].grid, p.string()); !r) return r;
  }
  return write_traverse_png(map, (d / "map.png").string());
}

}  // namespace incline::maps
