#include "maps/octree/scan_integrator.h"

#include <algorithm>
#include <cmath>
#include <limits>

#include <octomap/OcTree.h>

namespace incline::maps {
namespace {

constexpr std::uint8_t kFree = 1;
constexpr std::uint8_t kOccupied = 2;
constexpr std::uint8_t kEnd = 4;  // an endpoint already cast this frame (de-duplication)
constexpr unsigned kTreeDepth = 16;
constexpr int kRadixBits = 11;

// Spreads the 16 bits of v to every third bit (bit i -> bit 3i).
std::uint64_t spread3(std::uint64_t v) {
  v &= 0xFFFF;
  v = (v | (v << 32)) & 0x001F00000000FFFFull;
  v = (v | (v << 16)) & 0x001F0000FF0000FFull;
  v = (v | (v << 8)) & 0x100F00F00F00F00Full;
  v = (v | (v << 4)) & 0x10C30C30C30C30C3ull;
  v = (v | (v << 2)) & 0x1249249249249249ull;
  return v;
}

// Morton code in OctoMap's child order: at every level x is bit 0, y bit 1, z bit 2.
std::uint64_t morton(unsigned x, unsigned y, unsigned z) {
  return spread3(x) | (spread3(y) << 1) | (spread3(z) << 2);
}

unsigned child_index(std::uint64_t code, unsigned depth) {
  // code = morton << 1 | occupied; the bits of tree depth d sit at level 15 - d.
  return static_cast<unsigned>((code >> (1 + 3 * (kTreeDepth - 1 - depth))) & 7u);
}

// Depth-first batched update of a sorted, duplicate-free run of codes (see the header).
class BatchUpdater {
 public:
  BatchUpdater(octomap::OcTree& tree)  // NOLINT(google-explicit-constructor)
      : tree_(tree),
        hit_(tree.getProbHitLog()),
        miss_(tree.getProbMissLog()),
        min_(tree.getClampingThresMinLog()),
        max_(tree.getClampingThresMaxLog()) {}

  void update(octomap::OcTreeNode* node, bool just_created, unsigned depth,
              const std::uint64_t* begin, const std::uint64_t* end) {
    if (depth == kTreeDepth) {
      // Keys are unique, so exactly one code reaches a voxel.
      float v = node->getLogOdds() + (((*begin & 1u) != 0) ? hit_ : miss_);
      if (v < min_) v = min_;
      if (v > max_) v = max_;
      node->setLogOdds(v);
      return;
    }
    if (!just_created && !tree_.nodeHasChildren(node)) {
      // A pruned block: OctoMap's updateNode() returns early, without expanding it, for every
      // update that cannot change a clamped value. Only expand if one of them can.
      if (all_no_ops(node->getLogOdds(), begin, end)) return;
      tree_.expandNode(node);
    }
    const std::uint64_t* it = begin;
    while (it != end) {
      const unsigned pos = child_index(*it, depth);
      const std::uint64_t* run_end = it + 1;
      while (run_end != end && child_index(*run_end, depth) == pos) ++run_end;
      bool created = false;
      octomap::OcTreeNode* child = nullptr;
      if (tree_.nodeChildExists(node, pos)) {
        child = tree_.getNodeChild(node, pos);
      } else {
        child = tree_.createNodeChild(node, pos);
        created = true;
      }
      update(child, created, depth + 1, it, run_end);
      it = run_end;
    }
    if (!tree_.pruneNode(node)) node->updateOccupancyChildren();
  }

 private:
  [[nodiscard]] bool all_no_ops(float value, const std::uint64_t* begin,
                                const std::uint64_t* end) const {
    const bool at_max = value >= max_;
    const bool at_min = value <= min_;
    if (!at_max && !at_min) return false;
    for (const auto* it = begin; it != end; ++it) {
      const bool hit = (*it & 1u) != 0;
      if (hit ? !at_max : !at_min) return false;
    }
    return true;
  }

  octomap::OcTree& tree_;
  float hit_;
  float miss_;
  float min_;
  float max_;
};

}  // namespace

ScanIntegrator::ScanIntegrator(const OctreeMapOptions& options)
    : options_(options), resolution_(options.resolution_m) {
  // The box around the origin voxel holds every voxel a ray cut at max range can reach.
  half_extent_ = static_cast<int>(std::ceil(options.max_range_m / resolution_)) + 2;
  const int side = 2 * half_extent_ + 1;
  for (int& s : box_.size) s = side;
  grid_.assign(static_cast<std::size_t>(side) * static_cast<std::size_t>(side) *
                   static_cast<std::size_t>(side),
               0);
  // A frame of n rays touches at most the frustum's voxels; reserve for a dense frame.
  const std::size_t reserve =
      std::min(grid_.size(), std::max<std::size_t>(options.max_points_per_frame * 8, 1u << 16));
  touched_.reserve(reserve);
  codes_.reserve(reserve);
  codes_tmp_.reserve(reserve);
  histogram_.assign(std::size_t{1} << kRadixBits, 0);
}

void ScanIntegrator::mark(std::size_t index, std::uint8_t bit) {
  std::uint8_t& g = grid_[index];
  if (g == 0) touched_.push_back(static_cast<std::uint32_t>(index));
  g = static_cast<std::uint8_t>(g | bit);
}

// OctoMap's computeRayKeys (Amanatides & Woo), on local keys and with the same floating-point
// types, so that both visit the same voxels: the origin voxel and every voxel up to, not
// including, the end voxel are misses.
void ScanIntegrator::cast_ray(const double origin[3], const int origin_local[3],
                              const double end[3], const int end_local[3], bool end_occupied) {
  const int side = box_.size[0];
  const auto index = [side](const int k[3]) {
    return (static_cast<std::size_t>(k[0]) * static_cast<std::size_t>(side) +
            static_cast<std::size_t>(k[1])) *
               static_cast<std::size_t>(side) +
           static_cast<std::size_t>(k[2]);
  };
  if (end_occupied) mark(index(end_local), kOccupied);
  if (origin_local[0] == end_local[0] && origin_local[1] == end_local[1] &&
      origin_local[2] == end_local[2]) {
    return;
  }
  int key[3] = {origin_local[0], origin_local[1], origin_local[2]};
  mark(index(key), kFree);

  // OctoMap works on float points (point3d) with double tMax/tDelta.
  const float ox = static_cast<float>(origin[0]);
  const float oy = static_cast<float>(origin[1]);
  const float oz = static_cast<float>(origin[2]);
  float dir[3] = {static_cast<float>(end[0]) - ox, static_cast<float>(end[1]) - oy,
                  static_cast<float>(end[2]) - oz};
  const float length = std::sqrt(dir[0] * dir[0] + dir[1] * dir[1] + dir[2] * dir[2]);
  for (float& d : dir) d /= length;
  const float o[3] = {ox, oy, oz};

  int step[3];
  double t_max[3];
  double t_delta[3];
  for (int i = 0; i < 3; ++i) {
    step[i] = dir[i] > 0.0f ? 1 : (dir[i] < 0.0f ? -1 : 0);
    if (step[i] != 0) {
      // Voxel centre of the origin key, as OctoMap's keyToCoord computes it.
      const int global = key[i] + box_.min[i];
      double border = (static_cast<double>(global - 32768) + 0.5) * resolution_;
      border += static_cast<double>(static_cast<float>(step[i] * resolution_ * 0.5));
      t_max[i] = (border - static_cast<double>(o[i])) / static_cast<double>(dir[i]);
      t_delta[i] = resolution_ / std::fabs(static_cast<double>(dir[i]));
    } else {
      t_max[i] = std::numeric_limits<double>::max();
      t_delta[i] = std::numeric_limits<double>::max();
    }
  }
  const double len = static_cast<double>(length);
  // Voxels entered at or beyond this distance get no miss (free_space_margin_m).
  double margin = options_.free_space_margin_m;
  const double sin_elevation = std::fabs(static_cast<double>(dir[2]));  // dir is a unit vector
  if (options_.grazing_margin_max_m > 0.0) {
    margin = std::max(margin, sin_elevation * options_.grazing_margin_max_m >= resolution_
                                  ? resolution_ / sin_elevation
                                  : options_.grazing_margin_max_m);
  }
  const double clear_to = end_occupied ? len - margin : len;
  // Walk a linear index into the box instead of the key (one add per step); the loop is
  // OctoMap's, with the minimum of tMax computed once per step for both uses.
  const auto sside = static_cast<std::ptrdiff_t>(side);
  const std::ptrdiff_t stride[3] = {step[0] * sside * sside, step[1] * sside, step[2]};
  auto idx = static_cast<std::ptrdiff_t>(index(key));
  const auto end_idx = static_cast<std::ptrdiff_t>(index(end_local));
  std::uint8_t* const grid = grid_.data();
  const auto argmin = [&t_max] {
    if (t_max[0] < t_max[1]) return t_max[0] < t_max[2] ? 0 : 2;
    return t_max[1] < t_max[2] ? 1 : 2;
  };
  int dim = argmin();
  std::uint64_t steps = 0;
  while (true) {
    const double entry = t_max[dim];  // where the ray enters the next voxel
    idx += stride[dim];
    t_max[dim] += t_delta[dim];
    ++steps;
    if (idx == end_idx) break;
    dim = argmin();
    if (t_max[dim] > len) break;
    if (entry >= clear_to) continue;
    std::uint8_t& g = grid[idx];
    if (g == 0) touched_.push_back(static_cast<std::uint32_t>(idx));
    g = static_cast<std::uint8_t>(g | kFree);
  }
  ray_steps_ += steps;
}

InsertStats ScanIntegrator::integrate(octomap::OcTree& tree, std::span<const CloudPoint> points,
                                      const Eigen::Vector3f& origin) {
  InsertStats stats;
  stats.points = static_cast<std::uint32_t>(points.size());
  if (!origin.allFinite()) {
    stats.status = InsertStatus::kBadPose;
    return stats;
  }
  if (points.size() > options_.max_points_per_frame) {
    stats.status = InsertStatus::kTooManyPoints;
    return stats;
  }
  octomap::OcTreeKey origin_key;
  const octomap::point3d o3(origin.x(), origin.y(), origin.z());
  if (!tree.coordToKeyChecked(o3, origin_key)) {
    stats.status = InsertStatus::kOriginOutOfMap;
    return stats;
  }
  for (int i = 0; i < 3; ++i) {
    box_.min[i] = static_cast<int>(origin_key[static_cast<unsigned>(i)]) - half_extent_;
  }
  const int side = box_.size[0];
  const int origin_local[3] = {half_extent_, half_extent_, half_extent_};
  const double origin_d[3] = {static_cast<double>(origin.x()), static_cast<double>(origin.y()),
                              static_cast<double>(origin.z())};
  const double max_range = options_.max_range_m;
  touched_.clear();
  ray_steps_ = 0;

  for (const CloudPoint& p : points) {
    octomap::OcTreeKey k;
    if (!std::isfinite(p.x) || !std::isfinite(p.y) || !std::isfinite(p.z) ||
        !tree.coordToKeyChecked(octomap::point3d(p.x, p.y, p.z), k)) {
      ++stats.invalid_points;
      continue;
    }
    int local[3];
    bool inside = true;
    for (int i = 0; i < 3; ++i) {
      local[i] = static_cast<int>(k[static_cast<unsigned>(i)]) - box_.min[i];
      inside = inside && local[i] >= 0 && local[i] < side;
    }
    std::size_t idx = 0;
    const auto mode = options_.endpoints;
    if (inside && mode != OctreeMapOptions::Endpoints::kPoint) {
      idx = (static_cast<std::size_t>(local[0]) * static_cast<std::size_t>(side) +
             static_cast<std::size_t>(local[1])) *
                static_cast<std::size_t>(side) +
            static_cast<std::size_t>(local[2]);
      if ((grid_[idx] & kEnd) != 0) continue;  // this endpoint voxel was cast already
      mark(idx, kEnd);
    }
    ++stats.endpoints;
    // Discretised endpoint (the voxel centre, as a float point like OctoMap's Pointcloud), or
    // the point itself.
    const octomap::point3d c = mode == OctreeMapOptions::Endpoints::kVoxelCentre
                                   ? tree.keyToCoord(k)
                                   : octomap::point3d(p.x, p.y, p.z);
    const octomap::point3d d = c - o3;
    if (inside && static_cast<double>(d.norm()) <= max_range) {
      const double end[3] = {static_cast<double>(c.x()), static_cast<double>(c.y()),
                             static_cast<double>(c.z())};
      cast_ray(origin_d, origin_local, end, local, true);
    } else {
      // Too long: clear up to max range, mark no endpoint.
      const octomap::point3d dir = d.normalized();
      const octomap::point3d e = o3 + dir * static_cast<float>(max_range);
      octomap::OcTreeKey ek;
      if (!tree.coordToKeyChecked(e, ek)) continue;
      int end_local[3];
      for (int i = 0; i < 3; ++i) {
        end_local[i] = static_cast<int>(ek[static_cast<unsigned>(i)]) - box_.min[i];
      }
      const double end[3] = {static_cast<double>(e.x()), static_cast<double>(e.y()),
                             static_cast<double>(e.z())};
      cast_ray(origin_d, origin_local, end, end_local, false);
    }
  }
  stats.ray_steps = ray_steps_;

  sort_touched();
  for (const std::uint64_t c : codes_) {
    if ((c & 1u) != 0) {
      ++stats.occupied_voxels;
    } else {
      ++stats.free_voxels;
    }
  }
  apply(tree, stats);
  return stats;
}

void ScanIntegrator::sort_touched() {
  const int side = box_.size[0];
  codes_.clear();
  // Only the low bits of the Morton codes differ inside the box: find how many.
  unsigned span_bits = 0;
  for (int i = 0; i < 3; ++i) {
    const auto lo = static_cast<unsigned>(std::max(box_.min[i], 0));
    const auto hi = static_cast<unsigned>(std::min(box_.min[i] + side - 1, 65535));
    unsigned b = 0;
    for (unsigned x = lo ^ hi; x != 0; x >>= 1) ++b;
    span_bits = std::max(span_bits, b);
  }
  for (const std::uint32_t idx : touched_) {
    const std::uint8_t g = grid_[idx];
    grid_[idx] = 0;  // leave the scratch clean for the next frame
    if ((g & (kFree | kOccupied)) == 0) continue;
    const auto z = static_cast<int>(idx % static_cast<std::uint32_t>(side));
    const auto y = static_cast<int>((idx / static_cast<std::uint32_t>(side)) %
                                    static_cast<std::uint32_t>(side));
    const auto x = static_cast<int>(
        idx / (static_cast<std::uint32_t>(side) * static_cast<std::uint32_t>(side)));
    const auto kx = static_cast<unsigned>(x + box_.min[0]);
    const auto ky = static_cast<unsigned>(y + box_.min[1]);
    const auto kz = static_cast<unsigned>(z + box_.min[2]);
    codes_.push_back((morton(kx, ky, kz) << 1) | ((g & kOccupied) != 0 ? 1u : 0u));
  }
  // LSD radix sort on the varying low bits (Morton bits plus the flag bit).
  const unsigned bits = 3 * span_bits + 1;
  codes_tmp_.resize(codes_.size());
  const std::size_t buckets = std::size_t{1} << kRadixBits;
  for (unsigned shift = 0; shift < bits; shift += kRadixBits) {
    std::fill(histogram_.begin(), histogram_.end(), 0u);
    for (const std::uint64_t c : codes_) ++histogram_[(c >> shift) & (buckets - 1)];
    std::uint32_t sum = 0;
    for (std::uint32_t& h : histogram_) {
      const std::uint32_t n = h;
      h = sum;
      sum += n;
    }
    for (const std::uint64_t c : codes_) codes_tmp_[histogram_[(c >> shift) & (buckets - 1)]++] = c;
    codes_.swap(codes_tmp_);
  }
}

void ScanIntegrator::apply(octomap::OcTree& tree, InsertStats& /*stats*/) {
  if (codes_.empty()) return;
  const std::uint64_t* begin = codes_.data();
  const std::uint64_t* end = begin + codes_.size();
  if (tree.getRoot() == nullptr) {
    // OctoMap creates the root inside updateNode(); let it, with the first voxel's own update.
    const std::uint64_t c = *begin;
    const std::uint64_t m = c >> 1;
    unsigned k[3] = {0, 0, 0};
    for (unsigned level = 0; level < kTreeDepth; ++level) {
      for (unsigned a = 0; a < 3; ++a)
        k[a] |= static_cast<unsigned>((m >> (3 * level + a)) & 1u) << level;
    }
    tree.updateNode(octomap::OcTreeKey(static_cast<octomap::key_type>(k[0]),
                                       static_cast<octomap::key_type>(k[1]),
                                       static_cast<octomap::key_type>(k[2])),
                    (c & 1u) != 0, false);
    ++begin;
    if (begin == end) return;
  }
  BatchUpdater updater(tree);
  updater.update(tree.getRoot(), false, 0, begin, end);
}

}  // namespace incline::maps
