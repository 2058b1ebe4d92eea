#include "maps/grid/map_io.h"

#include <cctype>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <yaml-cpp/yaml.h>

namespace incline::maps {
namespace {

namespace fs = std::filesystem;

core::Error fail(const std::string& path, const std::string& what) {
  return core::Error{path + ": " + what};
}

// Reads the next whitespace-separated PGM header token, skipping '#' comments.
bool next_token(std::istream& in, std::string& tok) {
  tok.clear();
  int c = in.get();
  while (c != EOF) {
    if (c == '#') {
      while (c != EOF && c != '\n') c = in.get();
    } else if (std::isspace(c) != 0) {
      c = in.get();
    } else {
      break;
    }
  }
  while (c != EOF && std::isspace(c) == 0 && c != '#') {
    tok.push_back(static_cast<char>(c));
    c = in.get();
  }
  return !tok.empty();
}

bool parse_int(const std::string& s, long& out) {
  if (s.empty() || s.size() > 9) return false;
  for (char ch : s) {
    if (std::isdigit(static_cast<unsigned char>(ch)) == 0) return false;
  }
  out = std::stol(s);
  return true;
}

std::string yaml_where(const YAML::Node& n) {
  const auto m = n.Mark();
  if (m.line < 0) return "";
  return " (line " + std::to_string(m.line + 1) + ")";
}

}  // namespace

core::Expected<GreyImage> read_pgm(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, "cannot open");
  std::string magic;
  if (!next_token(in, magic) || (magic != "P5" && magic != "P2")) {
    return fail(path, "not a PGM image (expected P5 or P2 magic)");
  }
  std::string tw;
  std::string th;
  std::string tm;
  long w = 0;
  long h = 0;
  long maxval = 0;
  if (!next_token(in, tw) || !next_token(in, th) || !next_token(in, tm) || !parse_int(tw, w) ||
      !parse_int(th, h) || !parse_int(tm, maxval)) {
    return fail(path, "malformed PGM header");
  }
  if (w <= 0 || h <= 0 || w > 100000 || h > 100000) return fail(path, "implausible PGM size");
  if (maxval <= 0 || maxval > 255) return fail(path, "PGM maxval must be 1..255");
  GreyImage img;
  img.width = static_cast<int>(w);
  img.height = static_cast<int>(h);
  img.pixels.resize(static_cast<std::size_t>(w) * static_cast<std::size_t>(h));
  if (magic == "P5") {
    // next_token consumed exactly one whitespace byte after maxval, as the format requires.
    in.read(reinterpret_cast<char*>(img.pixels.data()),
            static_cast<std::streamsize>(img.pixels.size()));
    if (in.gcount() != static_cast<std::streamsize>(img.pixels.size())) {
      return fail(path, "truncated PGM data (" + std::to_string(in.gcount()) + " of " +
                            std::to_string(img.pixels.size()) + " bytes)");
    }
  } else {
    std::string tok;
    for (auto& p : img.pixels) {
      long v = 0;
      if (!next_token(in, tok) || !parse_int(tok, v) || v > maxval) {
        return fail(path, "truncated or malformed ASCII PGM data");
      }
      p = static_cast<std::uint8_t>(v);
    }
  }
  if (maxval != 255) {
    for (auto& p : img.pixels) {
      p = static_cast<std::uint8_t>(std::lround(p * 255.0 / static_cast<double>(maxval)));
    }
  }
  return img;
}

core::Expected<void> write_pgm(const std::string& path, const GreyImage& image) {
  std::ofstream out(path, std::ios::binary);
  if (!out) return fail(path, "cannot write");
  out << "P5\n" << image.width << ' ' << image.height << "\n255\n";
  out.write(reinterpret_cast<const char*>(image.pixels.data()),
            static_cast<std::streamsize>(image.pixels.size()));
  if (!out) return fail(path, "write failed");
  return {};
}

core::Expected<OccupancyGrid> load_map(const std::string& yaml_path) {
  YAML::Node root;
  try {
    root = YAML::LoadFile(yaml_path);
  } catch (const YAML::BadFile&) {
    return fail(yaml_path, "cannot open");
  } catch (const YAML::Exception& e) {
    return fail(yaml_path, "line " + std::to_string(e.mark.line + 1) + ": " + e.msg);
  }
  if (!root.IsMap()) return fail(yaml_path, "not a map_server YAML (expected a mapping)");

  MapMetadata md;
  try {
    for (const auto& key : {"image", "resolution", "origin"}) {
      if (!root[key]) return fail(yaml_path, std::string("missing required key '") + key + "'");
    }
    md.image = root["image"].as<std::string>();
    md.resolution_m = root["resolution"].as<double>();
    const auto origin = root["origin"];
    if (!origin.IsSequence() || origin.size() != 3) {
      return fail(yaml_path, "'origin' must be [x, y, yaw]" + yaml_where(origin));
    }
    md.origin = {origin[0].as<double>(), origin[1].as<double>(), origin[2].as<double>()};
    if (root["negate"]) md.negate = root["negate"].as<int>() != 0;
    if (root["occupied_thresh"]) md.occupied_thresh = root["occupied_thresh"].as<double>();
    if (root["free_thresh"]) md.free_thresh = root["free_thresh"].as<double>();
    if (root["mode"]) md.mode = root["mode"].as<std::string>();
  } catch (const YAML::Exception& e) {
    return fail(yaml_path, "line " + std::to_string(e.mark.line + 1) + ": bad value: " + e.msg);
  }
  if (!(md.resolution_m > 0.0) || !std::isfinite(md.resolution_m)) {
    return fail(yaml_path, "'resolution' must be a positive number");
  }
  if (!(md.free_thresh >= 0.0 && md.free_thresh < md.occupied_thresh &&
        md.occupied_thresh <= 1.0)) {
    return fail(yaml_path, "need 0 <= free_thresh < occupied_thresh <= 1");
  }
  if (md.mode != "trinary" && md.mode != "scale" && md.mode != "raw") {
    return fail(yaml_path, "'mode' must be trinary, scale or raw");
  }
  fs::path img_path = md.image;
  if (img_path.is_relative()) img_path = fs::path(yaml_path).parent_path() / img_path;
  auto img = read_pgm(img_path.string());
  if (!img) return core::Error{img.error()};

  GridGeometry g;
  g.width = img->width;
  g.height = img->height;
  g.resolution_m = md.resolution_m;
  g.origin = md.origin;
  OccupancyGrid grid(g);
  for (int row = 0; row < img->height; ++row) {
    for (int col = 0; col < img->width; ++col) {
      const std::uint8_t p =
          img->pixels[static_cast<std::size_t>(row) * static_cast<std::size_t>(img->width) +
                      static_cast<std::size_t>(col)];
      std::int8_t v = cell::kUnknown;
      if (md.mode == "raw") {
        v = p > 100 ? cell::kUnknown : static_cast<std::int8_t>(p);
      } else {
        const double occ = md.negate ? p / 255.0 : (255.0 - p) / 255.0;
        if (occ > md.occupied_thresh) {
          v = cell::kOccupied;
        } else if (occ < md.free_thresh) {
          v = cell::kFree;
        } else if (md.mode == "scale") {
          v = static_cast<std::int8_t>(
              std::lround(99.0 * (occ - md.free_thresh) / (md.occupied_thresh - md.free_thresh)));
        }
      }
      // The image's top row is the map's highest y.
      grid.set(col, img->height - 1 - row, v);
    }
  }
  return grid;
}

core::Expected<void> save_map(const OccupancyGrid& grid, const std::string& yaml_path) {
  const fs::path yp(yaml_path);
  if (yp.extension() != ".yaml") return fail(yaml_path, "map file name must end in .yaml");
  fs::path pgm = yp;
  pgm.replace_extension(".pgm");
  GreyImage img;
  img.width = grid.width();
  img.height = grid.height();
  img.pixels.resize(grid.geometry().size());
  for (int y = 0; y < grid.height(); ++y) {
    for (int x = 0; x < grid.width(); ++x) {
      const auto v = grid.at(x, y);
      std::uint8_t p = 205;
      if (v >= 0 && v <= 19) p = 254;  // map_saver: free below 0.196 * 100
      if (v >= 65) p = 0;              // occupied above 0.65 * 100
      img.pixels[static_cast<std::size_t>(grid.height() - 1 - y) *
                     static_cast<std::size_t>(grid.width()) +
                 static_cast<std::size_t>(x)] = p;
    }
  }
  if (auto r = write_pgm(pgm.string(), img); !r) return r;
  std::ofstream out(yaml_path);
  if (!out) return fail(yaml_path, "cannot write");
  const auto& o = grid.geometry().origin;
  std::ostringstream s;
  s.precision(9);
  s << "image: " << pgm.filename().string() << "\n"
    << "resolution: " << grid.resolution() << "\n"
    << "origin: [" << o.x_m << ", " << o.y_m << ", " << o.yaw_rad << "]\n"
    << "negate: 0\noccupied_thresh: 0.65\nfree_thresh: 0.196\nmode: trinary\n";
  out << s.str();
  if (!out) return fail(yaml_path, "write failed");
  return {};
}

}  // namespace incline::maps
