#include "maps/octree/octree_map.h"

#include <octomap/OcTree.h>

#include <cmath>
#include <cstring>
#include <fstream>
#include <iomanip>
#include <sstream>
#include <stdexcept>

#include "maps/octree/scan_integrator.h"

namespace incline::maps {

std::string OctreeMapOptions::validate() const {
  const auto prob = [](double p) { return std::isfinite(p) && p > 0.0 && p < 1.0; };
  if (!std::isfinite(resolution_m) || resolution_m < 0.005 || resolution_m > 1.0) {
    return "resolution_m must be in [0.005, 1] m";
  }
  if (!prob(occupancy_threshold)) return "occupancy_threshold must be in (0, 1)";
  if (!prob(prob_hit) || prob_hit <= 0.5) return "prob_hit must be in (0.5, 1)";
  if (!prob(prob_miss) || prob_miss >= 0.5) return "prob_miss must be in (0, 0.5)";
  if (!prob(clamp_min) || !prob(clamp_max) || clamp_min >= clamp_max) {
    return "clamp_min < clamp_max, both in (0, 1)";
  }
  if (occupancy_threshold <= clamp_min || occupancy_threshold >= clamp_max) {
    return "occupancy_threshold must lie between clamp_min and clamp_max";
  }
  if (!std::isfinite(max_range_m) || max_range_m <= 0.0 || max_range_m > 50.0) {
    return "max_range_m must be in (0, 50] m";
  }
  if (max_range_m / resolution_m > 600.0) {
    return "max_range_m / resolution_m must be <= 600 (per-frame scratch size)";
  }
  if (!std::isfinite(free_space_margin_m) || free_space_margin_m < 0.0 ||
      free_space_margin_m > max_range_m) {
    return "free_space_margin_m must be in [0, max_range_m]";
  }
  if (max_points_per_frame == 0 || max_points_per_frame > 4'000'000) {
    return "max_points_per_frame must be in [1, 4e6]";
  }
  return {};
}

const char* to_string(InsertStatus s) noexcept {
  switch (s) {
    case InsertStatus::kOk: return "ok";
    case InsertStatus::kOriginOutOfMap: return "origin_out_of_map";
    case InsertStatus::kTooManyPoints: return "too_many_points";
    case InsertStatus::kBadPose: return "bad_pose";
  }
  return "?";
}

namespace {

void apply_probabilities(octomap::OcTree& tree, const OctreeMapOptions& o) {
  tree.setOccupancyThres(o.occupancy_threshold);
  tree.setProbHit(o.prob_hit);
  tree.setProbMiss(o.prob_miss);
  tree.setClampingThresMin(o.clamp_min);
  tree.setClampingThresMax(o.clamp_max);
}

OctreeMapOptions checked(const OctreeMapOptions& o) {
  if (const auto why = o.validate(); !why.empty()) {
    throw std::invalid_argument("OctreeMapOptions: " + why);
  }
  return o;
}

}  // namespace

OctreeMap::OctreeMap(const OctreeMapOptions& options)
    : options_(checked(options)),
      tree_(std::make_unique<octomap::OcTree>(options_.resolution_m)),
      integrator_(std::make_unique<ScanIntegrator>(options_)),
      transformed_(std::make_unique<CloudPoint[]>(options_.max_points_per_frame)) {
  apply_probabilities(*tree_, options_);
}

OctreeMap::OctreeMap(std::unique_ptr<octomap::OcTree> tree, const OctreeMapOptions& options)
    : options_(options), tree_(std::move(tree)) {
  options_.resolution_m = tree_->getResolution();
  options_ = checked(options_);
  integrator_ = std::make_unique<ScanIntegrator>(options_);
  transformed_ = std::make_unique<CloudPoint[]>(options_.max_points_per_frame);
  apply_probabilities(*tree_, options_);
}

OctreeMap::~OctreeMap() = default;
OctreeMap::OctreeMap(OctreeMap&&) noexcept = default;
OctreeMap& OctreeMap::operator=(OctreeMap&&) noexcept = default;

InsertStats OctreeMap::insert(std::span<const CloudPoint> points_map,
                              const Eigen::Vector3f& origin) {
  return integrator_->integrate(*tree_, points_map, origin);
}

InsertStats OctreeMap::insert(std::span<const CloudPoint> points_sensor,
                              const Eigen::Isometry3f& sensor_in_map) {
  if (!sensor_in_map.matrix().allFinite()) {
    InsertStats s;
    s.points = static_cast<std::uint32_t>(points_sensor.size());
    s.status = InsertStatus::kBadPose;
    return s;
  }
  if (points_sensor.size() > options_.max_points_per_frame) {
    InsertStats s;
    s.points = static_cast<std::uint32_t>(points_sensor.size());
    s.status = InsertStatus::kTooManyPoints;
    return s;
  }
  const Eigen::Matrix3f r = sensor_in_map.linear();
  const Eigen::Vector3f t = sensor_in_map.translation();
  for (std::size_t i = 0; i < points_sensor.size(); ++i) {
    const CloudPoint& p = points_sensor[i];
    const Eigen::Vector3f q = r * Eigen::Vector3f(p.x, p.y, p.z) + t;
    transformed_[i] = {q.x(), q.y(), q.z()};
  }
  return integrator_->integrate(
      *tree_, std::span<const CloudPoint>(transformed_.get(), points_sensor.size()), t);
}

void OctreeMap::clear() { tree_->clear(); }

std::size_t OctreeMap::memory_bytes() const { return tree_->memoryUsage(); }
std::size_t OctreeMap::num_nodes() const { return tree_->size(); }
std::size_t OctreeMap::num_leaves() const { return tree_->getNumLeafNodes(); }

namespace {

constexpr const char* kBtHeader = "# Octomap OcTree binary file";

core::Error fail(const std::string& path, const std::string& what) {
  return core::Error{path + ": " + what};
}

// Walks the binary node stream the way OctoMap's readBinaryNode() will, without building
// anything: every node that has children is two bytes of 2-bit child codes (00 none,
// 01 occupied leaf, 10 free leaf, 11 inner node).
struct StreamCheck {
  const unsigned char* data;
  std::size_t size;
  std::size_t pos = 0;
  std::uint64_t nodes = 1;  // the root
  std::uint64_t max_nodes;
  std::string error;

  bool node(unsigned depth) {
    if (pos + 2 > size) {
      error = "truncated node stream at byte " + std::to_string(pos) + " of " +
              std::to_string(size);
      return false;
    }
    const unsigned char a = data[pos];
    const unsigned char b = data[pos + 1];
    pos += 2;
    unsigned n_inner = 0;
    for (unsigned i = 0; i < 8; ++i) {
      const unsigned byte = i < 4 ? a : b;
      const unsigned j = i % 4;
      const unsigned lo = (byte >> (2 * j)) & 1u;
      const unsigned hi = (byte >> (2 * j + 1)) & 1u;
      if (lo == 0 && hi == 0) continue;
      ++nodes;
      if (lo == 1 && hi == 1) ++n_inner;
    }
    if (nodes > max_nodes) {
      error = "more than " + std::to_string(max_nodes) + " nodes";
      return false;
    }
    if (n_inner > 0 && depth + 1 >= 16) {
      error = "node stream deeper than 16 levels at byte " + std::to_string(pos - 2) +
              " (corrupt)";
      return false;
    }
    for (unsigned k = 0; k < n_inner; ++k) {
      if (!node(depth + 1)) return false;
    }
    return true;
  }
};

}  // namespace

core::Expected<void> OctreeMap::save_bt(const std::string& path) const {
  std::ofstream out(path, std::ios::binary | std::ios::trunc);
  if (!out) return fail(path, "cannot open for writing");
  out << kBtHeader << "\n# written by incline\n#\nid " << tree_->getTreeType() << "\nsize "
      << tree_->size() << "\nres " << std::setprecision(17) << tree_->getResolution()
      << "\ndata\n";
  tree_->writeBinaryData(out);
  out.flush();
  if (!out) return fail(path, "write failed");
  return {};
}

core::Expected<OctreeMap> load_octree(const std::string& path, const OctreeMapOptions& map_options,
                                      const OctreeLoadOptions& load_options) {
  std::ifstream in(path, std::ios::binary);
  if (!in) return fail(path, "cannot open");
  std::string bytes((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  if (in.bad()) return fail(path, "read error");
  if (bytes.empty()) return fail(path, "empty file (not an OctoMap .bt)");

  // Header: text lines up to "data".
  std::size_t pos = 0;
  auto next_line = [&](std::string& line) {
    if (pos >= bytes.size()) return false;
    const auto nl = bytes.find('\n', pos);
    const std::size_t end = nl == std::string::npos ? bytes.size() : nl;
    line.assign(bytes, pos, end - pos);
    if (!line.empty() && line.back() == '\r') line.pop_back();
    pos = nl == std::string::npos ? bytes.size() : nl + 1;
    return true;
  };
  std::string line;
  if (!next_line(line) || line.rfind(kBtHeader, 0) != 0) {
    return fail(path, "not an OctoMap .bt file (first line is not \"" + std::string(kBtHeader) +
                          "\")");
  }
  std::string id;
  double res = std::nan("");
  long long size = -1;
  bool have_data = false;
  int line_no = 1;
  while (next_line(line)) {
    ++line_no;
    if (pos > 65536) return fail(path, "header longer than 64 KiB (corrupt)");
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    std::string key;
    ls >> key;
    const std::string where = " (line " + std::to_string(line_no) + ")";
    if (key == "data") {
      have_data = true;
      break;
    }
    if (key == "id") {
      ls >> id;
    } else if (key == "res") {
      if (!(ls >> res)) return fail(path, "malformed res" + where);
    } else if (key == "size") {
      if (!(ls >> size)) return fail(path, "malformed size" + where);
    } else {
      return fail(path, "unknown header key \"" + key + "\"" + where);
    }
  }
  if (!have_data) return fail(path, "truncated header (no \"data\" line)");
  if (id != "OcTree") {
    return fail(path, "tree type \"" + id + "\" is not supported (expected id OcTree)");
  }
  if (!std::isfinite(res) || res <= 0.0) {
    return fail(path, "bad resolution " + std::to_string(res) + " (must be a positive number)");
  }
  if (res < load_options.min_resolution_m || res > load_options.max_resolution_m) {
    std::ostringstream m;
    m << "resolution " << res << " m outside [" << load_options.min_resolution_m << ", "
      << load_options.max_resolution_m << "] m";
    return fail(path, m.str());
  }
  if (load_options.expected_resolution_m > 0.0 &&
      std::abs(res - load_options.expected_resolution_m) > 1e-9 * load_options.expected_resolution_m) {
    std::ostringstream m;
    m << "resolution " << res << " m, expected " << load_options.expected_resolution_m << " m";
    return fail(path, m.str());
  }
  if (size < 0) return fail(path, "missing size in header");
  if (size == 0 || pos >= bytes.size()) return fail(path, "empty octree (no nodes)");
  if (static_cast<std::uint64_t>(size) > load_options.max_nodes) {
    return fail(path, "size " + std::to_string(size) + " exceeds the limit of " +
                          std::to_string(load_options.max_nodes) + " nodes");
  }

  StreamCheck check{reinterpret_cast<const unsigned char*>(bytes.data()) + pos,
                    bytes.size() - pos, 0, 1, static_cast<std::uint64_t>(size), {}};
  if (!check.node(0)) return fail(path, check.error);
  if (check.nodes != static_cast<std::uint64_t>(size)) {
    return fail(path, "node stream holds " + std::to_string(check.nodes) +
                          " nodes, header says " + std::to_string(size) + " (corrupt)");
  }
  if (check.pos != check.size) {
    return fail(path, std::to_string(check.size - check.pos) +
                          " trailing bytes after the node stream (corrupt)");
  }

  OctreeMapOptions o = map_options;
  o.resolution_m = res;
  if (const auto why = o.validate(); !why.empty()) return fail(path, "options: " + why);
  auto tree = std::make_unique<octomap::OcTree>(res);
  apply_probabilities(*tree, o);
  std::istringstream data(bytes.substr(pos), std::ios::binary);
  tree->readBinaryData(data);
  if (tree->size() != static_cast<std::size_t>(size)) {
    return fail(path, "OctoMap read " + std::to_string(tree->size()) + " nodes, expected " +
                          std::to_string(size));
  }
  return OctreeMap(std::move(tree), o);
}

}  // namespace incline::maps
