#include "drivers/rgbd/file_depth_source.h"

#include <algorithm>
#include <bit>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <system_error>

#include <png.h>
#include <yaml-cpp/yaml.h>

namespace incline::drivers::rgbd {
namespace {

namespace fs = std::filesystem;

// libpng reports errors by longjmp; these helpers keep only trivially destructible locals
// between setjmp and any libpng call, and return a message in `err`.
struct PngReadJob {
  std::FILE* file;
  int expect_w;
  int expect_h;
  png_bytep* rows;  // expect_h row pointers into the output, prepared by the caller
  char err[160];
};

// libpng error/warning callbacks: keep the message (no printing), then unwind to setjmp.
void on_png_error(png_structp png, png_const_charp msg) {
  auto* err = static_cast<char*>(png_get_error_ptr(png));
  static_cast<void>(std::snprintf(err, 160, "corrupt PNG data: %s", msg));
  png_longjmp(png, 1);
}
void on_png_warning(png_structp /*png*/, png_const_charp /*msg*/) {}

bool png_read_gray16(PngReadJob* job) {
  png_structp png =
      png_create_read_struct(PNG_LIBPNG_VER_STRING, job->err, on_png_error, on_png_warning);
  if (png == nullptr) {
    static_cast<void>(std::snprintf(job->err, sizeof(job->err), "out of memory"));
    return false;
  }
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    if (job->err[0] == '\0') {
      static_cast<void>(std::snprintf(job->err, sizeof(job->err), "corrupt PNG data"));
    }
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  png_init_io(png, job->file);
  png_read_info(png, info);
  const png_uint_32 w = png_get_image_width(png, info);
  const png_uint_32 h = png_get_image_height(png, info);
  const int depth = png_get_bit_depth(png, info);
  const int color = png_get_color_type(png, info);
  if (color != PNG_COLOR_TYPE_GRAY || depth != 16) {
    static_cast<void>(std::snprintf(job->err, sizeof(job->err),
                                    "not a 16-bit greyscale PNG (colour type %d, bit depth %d)",
                                    color, depth));
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  if (w != static_cast<png_uint_32>(job->expect_w) ||
      h != static_cast<png_uint_32>(job->expect_h)) {
    static_cast<void>(std::snprintf(
        job->err, sizeof(job->err), "image is %ux%u, camera.yaml says %dx%d",
        static_cast<unsigned>(w), static_cast<unsigned>(h), job->expect_w, job->expect_h));
    png_destroy_read_struct(&png, &info, nullptr);
    return false;
  }
  if constexpr (std::endian::native == std::endian::little) png_set_swap(png);
  png_set_interlace_handling(png);
  png_read_update_info(png, info);
  png_read_image(png, job->rows);
  png_read_end(png, nullptr);
  png_destroy_read_struct(&png, &info, nullptr);
  return true;
}

struct PngWriteJob {
  std::FILE* file;
  int w;
  int h;
  png_bytep* rows;
  char err[160];
};

bool png_write_gray16(PngWriteJob* job) {
  png_structp png =
      png_create_write_struct(PNG_LIBPNG_VER_STRING, job->err, on_png_error, on_png_warning);
  if (png == nullptr) return false;
  png_infop info = png_create_info_struct(png);
  if (info == nullptr || setjmp(png_jmpbuf(png))) {
    if (job->err[0] == '\0') {
      static_cast<void>(std::snprintf(job->err, sizeof(job->err), "PNG encoding failed"));
    }
    png_destroy_write_struct(&png, &info);
    return false;
  }
  png_init_io(png, job->file);
  png_set_IHDR(png, info, static_cast<png_uint_32>(job->w), static_cast<png_uint_32>(job->h), 16,
               PNG_COLOR_TYPE_GRAY, PNG_INTERLACE_NONE, PNG_COMPRESSION_TYPE_DEFAULT,
               PNG_FILTER_TYPE_DEFAULT);
  png_write_info(png, info);
  if constexpr (std::endian::native == std::endian::little) png_set_swap(png);
  png_write_image(png, job->rows);
  png_write_end(png, nullptr);
  png_destroy_write_struct(&png, &info);
  return true;
}

std::string where(const std::string& file, const YAML::Node& n) {
  return file + ":" + std::to_string(n.Mark().line + 1);
}

}  // namespace

core::Expected<void> read_depth_png(const std::string& path, int expect_width, int expect_height,
                                    std::vector<std::uint16_t>& out) {
  if (expect_width <= 0 || expect_height <= 0) return core::Error{path + ": bad expected size"};
  std::FILE* f = std::fopen(path.c_str(), "rb");
  if (f == nullptr)
    return core::Error{path + ": cannot open: " + std::generic_category().message(errno)};
  unsigned char sig[8] = {};
  if (std::fread(sig, 1, 8, f) != 8 || png_sig_cmp(sig, 0, 8) != 0) {
    static_cast<void>(std::fclose(f));  // read-only: nothing to lose on close
    return core::Error{path + ": not a PNG file"};
  }
  std::rewind(f);
  out.assign(static_cast<std::size_t>(expect_width) * static_cast<std::size_t>(expect_height), 0);
  std::vector<png_bytep> rows(static_cast<std::size_t>(expect_height));
  for (std::size_t y = 0; y < rows.size(); ++y) {
    rows[y] = reinterpret_cast<png_bytep>(out.data() + y * static_cast<std::size_t>(expect_width));
  }
  PngReadJob job{f, expect_width, expect_height, rows.data(), {}};
  const bool ok = png_read_gray16(&job);
  static_cast<void>(std::fclose(f));
  if (!ok) return core::Error{path + ": " + job.err};
  return {};
}

core::Expected<void> write_depth_png(const std::string& path, const DepthFrame& frame) {
  if (frame.width <= 0 || frame.height <= 0 ||
      frame.depth_mm.size() !=
          static_cast<std::size_t>(frame.width) * static_cast<std::size_t>(frame.height)) {
    return core::Error{path + ": frame has no image"};
  }
  std::FILE* f = std::fopen(path.c_str(), "wb");
  if (f == nullptr)
    return core::Error{path + ": cannot create: " + std::generic_category().message(errno)};
  std::vector<std::uint16_t> copy = frame.depth_mm;  // libpng swaps in place on write
  std::vector<png_bytep> rows(static_cast<std::size_t>(frame.height));
  for (std::size_t y = 0; y < rows.size(); ++y) {
    rows[y] = reinterpret_cast<png_bytep>(copy.data() + y * static_cast<std::size_t>(frame.width));
  }
  PngWriteJob job{f, frame.width, frame.height, rows.data(), {}};
  const bool ok = png_write_gray16(&job);
  const bool closed = std::fclose(f) == 0;
  if (!ok || !closed) return core::Error{path + ": " + (ok ? "write failed" : job.err)};
  return {};
}

core::Expected<void> write_camera_yaml(const std::string& path, const CameraInfo& info,
                                       double depth_scale_mm) {
  std::ofstream out(path);
  if (!out) return core::Error{path + ": cannot create: " + std::generic_category().message(errno)};
  out.precision(17);
  out << "width: " << info.width << "\nheight: " << info.height << "\nfx: " << info.intrinsics.fx
      << "\nfy: " << info.intrinsics.fy << "\ncx: " << info.intrinsics.cx
      << "\ncy: " << info.intrinsics.cy << "\nrate_hz: " << info.rate_hz
      << "\ndepth_scale_mm: " << depth_scale_mm << "\n";
  if (!out) return core::Error{path + ": write failed"};
  return {};
}

core::Expected<std::unique_ptr<FileDepthSource>> FileDepthSource::open(
    const std::string& folder, const FileDepthOptions& options) {
  std::unique_ptr<FileDepthSource> src(new FileDepthSource());
  src->folder_ = folder;
  src->options_ = options;
  const std::string yaml_path = (fs::path(folder) / "camera.yaml").string();
  if (!fs::is_directory(folder)) return core::Error{folder + ": not a folder"};
  if (!fs::exists(yaml_path))
    return core::Error{yaml_path + ": missing (width, height, fx, fy, cx, cy)"};
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::Exception& e) {
    return core::Error{yaml_path + ":" + std::to_string(e.mark.line + 1) + ": " + e.msg};
  }
  if (!root.IsMap()) return core::Error{yaml_path + ": expected a map of camera fields"};
  CameraInfo info;
  bool seen_w = false, seen_h = false, seen_fx = false, seen_fy = false, seen_cx = false,
       seen_cy = false;
  for (const auto& kv : root) {
    const std::string key = kv.first.as<std::string>();
    const YAML::Node& v = kv.second;
    auto num = [&](double& dst, bool positive) -> core::Expected<void> {
      try {
        dst = v.as<double>();
      } catch (const YAML::Exception&) {
        return core::Error{where(yaml_path, v) + ": '" + key + "' is not a number"};
      }
      if (!std::isfinite(dst) || (positive && !(dst > 0.0))) {
        return core::Error{where(yaml_path, v) + ": '" + key + "' must be " +
                           (positive ? "positive" : "finite")};
      }
      return {};
    };
    double d = 0.0;
    core::Expected<void> r;
    if (key == "width" || key == "height") {
      r = num(d, true);
      if (r && (d != std::floor(d) || d > 8192)) {
        r = core::Error{where(yaml_path, v) + ": '" + key + "' must be a whole number <= 8192"};
      }
      if (r) (key == "width" ? info.width : info.height) = static_cast<int>(d);
      (key == "width" ? seen_w : seen_h) = true;
    } else if (key == "fx") {
      r = num(info.intrinsics.fx, true);
      seen_fx = true;
    } else if (key == "fy") {
      r = num(info.intrinsics.fy, true);
      seen_fy = true;
    } else if (key == "cx") {
      r = num(info.intrinsics.cx, false);
      seen_cx = true;
    } else if (key == "cy") {
      r = num(info.intrinsics.cy, false);
      seen_cy = true;
    } else if (key == "rate_hz") {
      r = num(info.rate_hz, true);
    } else if (key == "depth_scale_mm") {
      r = num(src->depth_scale_mm_, true);
    } else {
      return core::Error{where(yaml_path, kv.first) + ": unknown key '" + key + "'"};
    }
    if (!r) return core::Error{r.error()};
  }
  const char* missing = !seen_w    ? "width"
                        : !seen_h  ? "height"
                        : !seen_fx ? "fx"
                        : !seen_fy ? "fy"
                        : !seen_cx ? "cx"
                        : !seen_cy ? "cy"
                                   : nullptr;
  if (missing != nullptr)
    return core::Error{yaml_path + ": missing required key '" + missing + "'"};
  src->info_ = info;

  for (const auto& e : fs::directory_iterator(folder)) {
    if (e.is_regular_file() && e.path().extension() == ".png")
      src->files_.push_back(e.path().string());
  }
  std::sort(src->files_.begin(), src->files_.end());
  if (src->files_.empty()) return core::Error{folder + ": no .png depth images"};
  if (options.preload) {
    src->preloaded_.resize(src->files_.size());
    for (std::size_t i = 0; i < src->files_.size(); ++i) {
      auto r = read_depth_png(src->files_[i], info.width, info.height, src->preloaded_[i]);
      if (!r) return core::Error{r.error()};
      if (src->depth_scale_mm_ != 1.0) {
        for (auto& px : src->preloaded_[i]) {
          px = static_cast<std::uint16_t>(std::min(65535.0, std::round(px * src->depth_scale_mm_)));
        }
      }
    }
  }
  return src;
}

bool FileDepthSource::load(std::size_t index, DepthFrame& out) {
  if (options_.preload) {
    std::copy(preloaded_[index].begin(), preloaded_[index].end(), out.depth_mm.begin());
    return true;
  }
  std::vector<std::uint16_t> img;
  auto r = read_depth_png(files_[index], info_.width, info_.height, img);
  if (!r) {
    last_error_ = r.error();
    return false;
  }
  for (std::size_t i = 0; i < img.size(); ++i) {
    out.depth_mm[i] =
        depth_scale_mm_ == 1.0
            ? img[i]
            : static_cast<std::uint16_t>(std::min(65535.0, std::round(img[i] * depth_scale_mm_)));
  }
  return true;
}

DepthStatus FileDepthSource::grab(DepthFrame& out, std::int64_t now_ns) noexcept {
  if (!out.fits(info_)) {
    ++counters_.bad_frames;
    return DepthStatus::kBadFrame;
  }
  if (next_ >= files_.size()) {
    if (!options_.loop) return DepthStatus::kEnd;
    next_ = 0;
    started_ = false;
  }
  if (!started_) {
    started_ = true;
    t0_ns_ = now_ns;
  }
  const auto period_ns = static_cast<std::int64_t>(1e9 / info_.rate_hz);
  const std::int64_t due = t0_ns_ + static_cast<std::int64_t>(next_) * period_ns;
  if (options_.paced && now_ns < due) {
    ++counters_.no_frame;
    return DepthStatus::kNoFrame;
  }
  const std::size_t index = next_++;
  bool ok = false;
  try {
    ok = load(index, out);
  } catch (...) {  // allocation failure while decoding on demand: a bad frame, never a crash
    last_error_.clear();
    ok = false;
  }
  if (!ok) {
    ++counters_.bad_frames;
    return DepthStatus::kBadFrame;
  }
  out.stamp_ns = options_.paced ? due : now_ns;
  out.sequence = sequence_++;
  out.intrinsics = info_.intrinsics;
  ++counters_.frames;
  return DepthStatus::kOk;
}

}  // namespace incline::drivers::rgbd
