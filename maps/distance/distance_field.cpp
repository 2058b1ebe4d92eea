#include "maps/distance/distance_field.h"

#include <algorithm>
#include <cmath>

namespace incline::maps {
namespace {

constexpr float kBig = 1e20f;

// 1-D squared distance transform of sampled function f (length n) into d.
void edt_1d(const float* f, int n, float* d, int* v, float* z) noexcept {
  int k = 0;
  v[0] = 0;
  z[0] = -kBig;
  z[1] = kBig;
  for (int q = 1; q < n; ++q) {
    const auto fq = f[q];
    const auto qf = static_cast<float>(q);
    float s = 0.0f;
    while (true) {
      const int vk = v[k];
      const auto vkf = static_cast<float>(vk);
      s = ((fq + qf * qf) - (f[vk] + vkf * vkf)) / (2.0f * qf - 2.0f * vkf);
      if (s <= z[k] && k > 0) {
        --k;
      } else {
        break;
      }
    }
    if (s <= z[k]) {  // k == 0 and the new parabola dominates everywhere seen so far
      v[0] = q;
      z[0] = -kBig;
      z[1] = kBig;
      continue;
    }
    ++k;
    v[k] = q;
    z[k] = s;
    z[k + 1] = kBig;
  }
  k = 0;
  for (int q = 0; q < n; ++q) {
    const auto qf = static_cast<float>(q);
    while (z[k + 1] < qf) ++k;
    const auto dq = qf - static_cast<float>(v[k]);
    d[q] = dq * dq + f[v[k]];
  }
}

}  // namespace

void DistanceField::reset(const GridGeometry& geometry) {
  geometry_ = geometry;
  const auto n = geometry.size();
  const auto m = static_cast<std::size_t>(std::max(geometry.width, geometry.height)) + 1;
  distance_m_.assign(n, kInfinity);
  sq_.assign(n, kBig);
  f_.assign(m, 0.0f);
  d_.assign(m, 0.0f);
  v_.assign(m, 0);
  z_.assign(m + 1, 0.0f);
}

bool DistanceField::compute(const OccupancyGrid& grid, const DistanceFieldOptions& o) noexcept {
  if (!(grid.geometry() == geometry_)) return false;
  const auto& cells = grid.data();
  for (std::size_t i = 0; i < cells.size(); ++i) {
    const auto c = cells[i];
    const bool obstacle = c >= o.occupied_min || (o.unknown_is_obstacle && c < 0);
    sq_[i] = obstacle ? 0.0f : kBig;
  }
  transform();
  return true;
}

void DistanceField::compute_from_mask(const std::uint8_t* obstacle_mask) noexcept {
  const auto n = geometry_.size();
  for (std::size_t i = 0; i < n; ++i) sq_[i] = obstacle_mask[i] != 0 ? 0.0f : kBig;
  transform();
}

void DistanceField::transform() noexcept {
  const int w = geometry_.width;
  const int h = geometry_.height;
  if (w <= 0 || h <= 0) return;
  const auto uw = static_cast<std::size_t>(w);
  // Columns first, then rows.
  for (int x = 0; x < w; ++x) {
    for (int y = 0; y < h; ++y)
      f_[static_cast<std::size_t>(y)] =
          sq_[static_cast<std::size_t>(y) * uw + static_cast<std::size_t>(x)];
    edt_1d(f_.data(), h, d_.data(), v_.data(), z_.data());
    for (int y = 0; y < h; ++y)
      sq_[static_cast<std::size_t>(y) * uw + static_cast<std::size_t>(x)] =
          d_[static_cast<std::size_t>(y)];
  }
  const auto res = static_cast<float>(geometry_.resolution_m);
  for (int y = 0; y < h; ++y) {
    float* row = &sq_[static_cast<std::size_t>(y) * uw];
    edt_1d(row, w, d_.data(), v_.data(), z_.data());
    float* out = &distance_m_[static_cast<std::size_t>(y) * uw];
    for (int x = 0; x < w; ++x) {
      const float s = d_[static_cast<std::size_t>(x)];
      out[x] = s >= kBig * 0.5f ? kInfinity : std::sqrt(s) * res;
    }
  }
}

}  // namespace incline::maps
