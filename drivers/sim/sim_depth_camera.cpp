#include "drivers/sim/sim_depth_camera.h"

#include <algorithm>
#include <cstring>

namespace incline::drivers::sim {
namespace {

rgbd::CameraInfo camera_info(const DepthModel& model, bool full) {
  rgbd::CameraInfo info;
  const auto& o = model.options();
  info.rate_hz = o.rate_hz;
  if (full) {
    info.width = o.width_px;
    info.height = o.height_px;
    info.intrinsics = {o.focal_px, o.focal_px, o.cx_px, o.cy_px};
  } else {
    const auto& in = model.intrinsics();
    info.width = in.width_px;
    info.height = in.height_px;
    info.intrinsics = {in.fx_px, in.fy_px, in.cx_px, in.cy_px};
  }
  return info;
}

rgbd::DepthFrame prototype(const rgbd::CameraInfo& info) {
  rgbd::DepthFrame f;
  f.allocate(info);
  return f;
}

}  // namespace

SimDepthCamera::SimDepthCamera(const DepthModel& model, const SimDepthCameraOptions& options)
    : info_(camera_info(model, options.full_resolution)),
      decimation_(options.full_resolution ? model.options().decimation : 1),
      mailbox_(prototype(info_)) {}

void SimDepthCamera::publish(const DepthImage& image, std::int64_t stamp_ns) noexcept {
  rgbd::DepthFrame& f = mailbox_.write_buffer();
  const int d = decimation_;
  const int w = image.intrinsics.width_px;
  const int h = image.intrinsics.height_px;
  if (d == 1) {
    const std::size_t n = std::min(f.depth_mm.size(), image.depth_mm.size());
    std::memcpy(f.depth_mm.data(), image.depth_mm.data(), n * sizeof(std::uint16_t));
  } else {
    // Each rendered value fills its d x d block: one row of blocks is written once, then
    // copied down. Pixels beyond the last whole block (sizes not divisible by d) stay 0.
    const auto fw = static_cast<std::size_t>(f.width);
    const int bw = std::min(w, f.width / d);
    const int bh = std::min(h, f.height / d);
    for (int row = 0; row < bh; ++row) {
      std::uint16_t* dst = f.depth_mm.data() + static_cast<std::size_t>(row * d) * fw;
      const std::uint16_t* src = image.depth_mm.data() + static_cast<std::size_t>(row * w);
      if (d == 4) {
        for (int col = 0; col < bw; ++col) {
          const std::uint64_t v = src[col] * 0x0001000100010001ULL;
          std::memcpy(dst + 4 * col, &v, sizeof(v));
        }
      } else {
        for (int col = 0; col < bw; ++col) std::fill_n(dst + col * d, d, src[col]);
      }
      for (int k = 1; k < d; ++k) {
        std::memcpy(dst + static_cast<std::size_t>(k) * fw, dst,
                    static_cast<std::size_t>(bw * d) * sizeof(std::uint16_t));
      }
    }
  }
  f.stamp_ns = stamp_ns;
  f.sequence = ++sequence_;
  mailbox_.publish();
}

rgbd::DepthStatus SimDepthCamera::grab(rgbd::DepthFrame& out, std::int64_t /*now_ns*/) noexcept {
  mailbox_.fetch();
  const rgbd::DepthFrame& f = mailbox_.read_buffer();
  if (f.sequence == 0 || f.sequence == delivered_) {
    ++counters_.no_frame;
    return rgbd::DepthStatus::kNoFrame;
  }
  if (!out.fits(info_)) {
    ++counters_.bad_frames;
    return rgbd::DepthStatus::kBadFrame;
  }
  std::memcpy(out.depth_mm.data(), f.depth_mm.data(), f.depth_mm.size() * sizeof(std::uint16_t));
  out.stamp_ns = f.stamp_ns;
  out.sequence = f.sequence;
  out.intrinsics = info_.intrinsics;
  delivered_ = f.sequence;
  ++counters_.frames;
  return rgbd::DepthStatus::kOk;
}

}  // namespace incline::drivers::sim
