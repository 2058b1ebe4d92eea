#include "core/controller/map_bundle.h"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <limits>
#include <sstream>

#include <yaml-cpp/yaml.h>

#include "drivers/sim/raycaster.h"
#include "drivers/sim/world_truth.h"
#include "maps/grid/map_io.h"

namespace incline::core::controller {
namespace {

namespace fs = std::filesystem;

Error fail(const std::string& file, const std::string& what) {
  return Error{file + ": " + what};
}

}  // namespace

Expected<MapBundle> load_map_bundle(const std::string& directory,
                                    const std::string& traversable_name) {
  MapBundle b;
  b.directory = directory;
  if (!fs::is_directory(directory)) return fail(directory, "not a map directory");
  const std::string trav = (fs::path(directory) / traversable_name).string();
  if (!fs::exists(trav))
    return fail(trav, "missing (a map directory holds " + traversable_name + ")");
  auto t = maps::load_map(trav);
  if (!t) return Error{t.error()};
  b.traversable = std::move(*t);
  const std::string laser = (fs::path(directory) / "laser.yaml").string();
  if (fs::exists(laser)) {
    auto l = maps::load_map(laser);
    if (!l) return Error{l.error()};
    b.laser = std::move(*l);
  } else {
    b.laser = b.traversable;
    b.laser_from_traversable = true;
  }
  auto g = load_ground(directory);
  if (!g) return Error{g.error()};
  b.ground = std::move(*g);
  return b;
}

Expected<void> save_ground(const GroundData& ground, const std::string& directory) {
  std::error_code ec;
  fs::create_directories(directory, ec);
  const std::string yaml = (fs::path(directory) / "ground.yaml").string();
  const std::string bin = (fs::path(directory) / "ground.bin").string();
  const auto& g = ground.geometry;
  if (ground.height_m.size() != g.size() || ground.kind.size() != g.size()) {
    return fail(yaml, "ground arrays do not match the geometry");
  }
  {
    std::ofstream out(bin, std::ios::binary | std::ios::trunc);
    if (!out) return fail(bin, "cannot write");
    out.write(reinterpret_cast<const char*>(ground.height_m.data()),
              static_cast<std::streamsize>(ground.height_m.size() * sizeof(float)));
    out.write(reinterpret_cast<const char*>(ground.kind.data()),
              static_cast<std::streamsize>(ground.kind.size()));
    if (!out) return fail(bin, "write failed");
  }
  std::ofstream out(yaml, std::ios::trunc);
  if (!out) return fail(yaml, "cannot write");
  out.precision(17);
  out << "# Ground surface for the local costmap's slope test (incline).\n"
      << "# ground.bin: width*height float32 heights (m, NaN unknown), then width*height bytes\n"
      << "# of kind (0 unknown, 1 floor, 2 ramp, 3 blocked), row-major from the origin cell.\n"
      << "data: ground.bin\n"
      << "width: " << g.width << "\nheight: " << g.height << "\nresolution: " << g.resolution_m
      << "\norigin: [" << g.origin.x_m << ", " << g.origin.y_m << ", " << g.origin.yaw_rad << "]\n";
  if (!out) return fail(yaml, "write failed");
  return {};
}

Expected<GroundData> load_ground(const std::string& directory) {
  GroundData g;
  const std::string yaml = (fs::path(directory) / "ground.yaml").string();
  if (!fs::exists(yaml)) return g;
  try {
    const YAML::Node root = YAML::LoadFile(yaml);
    for (const char* key : {"data", "width", "height", "resolution", "origin"}) {
      if (!root[key]) return fail(yaml, std::string("missing key '") + key + "'");
    }
    g.geometry.width = root["width"].as<int>();
    g.geometry.height = root["height"].as<int>();
    g.geometry.resolution_m = root["resolution"].as<double>();
    const auto o = root["origin"];
    if (!o.IsSequence() || o.size() != 3) return fail(yaml, "'origin' must be [x, y, yaw]");
    g.geometry.origin = {o[0].as<double>(), o[1].as<double>(), o[2].as<double>()};
    if (g.geometry.width <= 0 || g.geometry.height <= 0 || g.geometry.width > 100000 ||
        g.geometry.height > 100000 || !(g.geometry.resolution_m > 0.0)) {
      return fail(yaml, "width, height and resolution must be positive");
    }
    const std::string bin = (fs::path(directory) / root["data"].as<std::string>()).string();
    std::ifstream in(bin, std::ios::binary);
    if (!in) return fail(bin, "cannot read");
    const std::size_t n = g.geometry.size();
    g.height_m.resize(n);
    g.kind.resize(n);
    in.read(reinterpret_cast<char*>(g.height_m.data()),
            static_cast<std::streamsize>(n * sizeof(float)));
    in.read(reinterpret_cast<char*>(g.kind.data()), static_cast<std::streamsize>(n));
    if (!in) return fail(bin, "truncated (expected " + std::to_string(n * 5) + " bytes)");
    for (auto& k : g.kind) {
      if (k > 3) return fail(bin, "kind byte " + std::to_string(k) + " is not 0..3");
    }
  } catch (const YAML::Exception& e) {
    return fail(yaml, e.what());
  }
  return g;
}

maps::OccupancyGrid truth_laser_map(const drivers::sim::World& world, double laser_height_m) {
  using namespace drivers::sim;
  const TruthMap truth = rasterize_truth(world);
  const auto& geo = truth.geometry;
  const RayCaster caster(world);
  // The laser plane: laser_height_m above the floor and above every platform top (where the
  // robot can stand). A cell is a face the laser sees when a solid cuts the plane there and
  // a 4-neighbour at that height is open.
  std::vector<double> heights{laser_height_m};
  for (const auto& p : world.primitives) {
    if (const auto* b = std::get_if<Box>(&p.shape); b != nullptr && is_platform(*b, {})) {
      heights.push_back(b->max[2] + laser_height_m);
    }
  }
  maps::OccupancyGrid g(geo, maps::cell::kFree);
  std::vector<std::uint8_t> solid(geo.size());
  for (const double h : heights) {
    for (int y = 0; y < geo.height; ++y) {
      for (int x = 0; x < geo.width; ++x) {
        double wx = 0.0;
        double wy = 0.0;
        geo.cell_to_world({x, y}, wx, wy);
        // 3 x 3 samples per cell, so thin solids (a 3 cm table leg) are not missed.
        std::uint8_t inside = 0;
        for (int sy = -1; sy <= 1 && inside == 0; ++sy) {
          for (int sx = -1; sx <= 1 && inside == 0; ++sx) {
            Ray ray;
            ray.origin = Eigen::Vector3d(wx + sx * geo.resolution_m / 3.0,
                                         wy + sy * geo.resolution_m / 3.0, h);
            ray.direction = -Eigen::Vector3d::UnitZ();
            const RayHit hit = caster.cast(ray, 1e-4, Visibility::kLaser);
            if (hit.kind == HitKind::kPrimitive && hit.range_m <= 1e-4) inside = 1;
          }
        }
        solid[geo.index({x, y})] = inside;
      }
    }
    for (int y = 0; y < geo.height; ++y) {
      for (int x = 0; x < geo.width; ++x) {
        if (solid[geo.index({x, y})] == 0) continue;
        bool face = false;
        for (const auto& [dx, dy] : {std::pair{1, 0}, {-1, 0}, {0, 1}, {0, -1}}) {
          const maps::CellIndex n{x + dx, y + dy};
          if (geo.contains(n) && solid[geo.index(n)] == 0) face = true;
        }
        if (face) g.set(x, y, maps::cell::kOccupied);
      }
    }
  }
  return g;
}

GroundData truth_ground(const drivers::sim::World& world) {
  using namespace drivers::sim;
  const TruthMap truth = rasterize_truth(world);
  GroundData g;
  g.geometry = truth.geometry;
  g.height_m.assign(truth.geometry.size(), std::numeric_limits<float>::quiet_NaN());
  g.kind.assign(truth.geometry.size(), static_cast<std::uint8_t>(maps::GroundKind::kUnknown));
  for (std::size_t i = 0; i < truth.classes.size(); ++i) {
    maps::GroundKind k = maps::GroundKind::kBlocked;
    switch (truth.classes[i]) {
      case TruthClass::kFloor:
      case TruthClass::kPlatform:
        k = maps::GroundKind::kFloor;
        break;
      case TruthClass::kRamp:
        k = maps::GroundKind::kRamp;
        break;
      default:
        break;
    }
    g.kind[i] = static_cast<std::uint8_t>(k);
    if (truth.classes[i] != TruthClass::kObstacle) g.height_m[i] = truth.surface_z_m[i];
  }
  return g;
}

Expected<void> write_truth_map_dir(const drivers::sim::World& world, const std::string& directory,
                                   double laser_height_m) {
  std::error_code ec;
  fs::create_directories(directory, ec);
  if (ec) return fail(directory, "cannot create: " + ec.message());
  const auto truth = drivers::sim::rasterize_truth(world);
  if (auto r = maps::save_map(drivers::sim::truth_traversable(truth),
                              (fs::path(directory) / "traversable.yaml").string());
      !r) {
    return r;
  }
  if (auto r = maps::save_map(truth_laser_map(world, laser_height_m),
                              (fs::path(directory) / "laser.yaml").string());
      !r) {
    return r;
  }
  return save_ground(truth_ground(world), directory);
}

}  // namespace incline::core::controller
