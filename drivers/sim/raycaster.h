#pragma once
// Ray casting against a World: the geometry behind the simulated laser and depth camera.
//
// The static primitives are decomposed at construction into convex solid pieces, each with an
// exact (analytic) ray intersection:
//   box (optionally turned by yaw)  → one prism
//   ramp                            → one wedge (a prism cut by its sloped top plane): the top
//                                     surface, both open long sides, the end faces
//   stairs                          → one prism per step, each solid down to the floor
//   cylinder                        → one vertical cylinder with flat caps
//   table                           → four leg cylinders and the top slab (a prism)
// and (for scenes of more than Options::brute_force_max_pieces pieces) registered in the
// cells of a uniform 2D grid over the floor plan (buildings are 2.5D:
// walls, platforms and furniture stand on the floor, so a horizontal grid separates them far
// better than a hierarchy of boxes, which the long walls make overlap everywhere). A ray walks
// the cells it crosses in order (Amanatides-Woo) and stops at the first cell that ends beyond
// its best hit; through empty space it jumps by the precomputed distance to the nearest
// non-empty cell. The floor (z = 0 over the extent) is one more analytic plane, tested first so
// that its range bounds the walk; actors are vertical cylinders passed in per query (their
// positions change with time, the grid does not).
//
// A primitive's `see_through` list hides it from the listed sensors (glass for the laser);
// actors and the floor are seen by every sensor.
//
// Construction is not real-time safe (allocates); every query is real-time safe (no
// allocation, no exceptions, no locks) and thread-safe on a const RayCaster.

#include <cstdint>
#include <limits>
#include <span>
#include <string>
#include <vector>

#include <Eigen/Core>

#include "core/common/expected.h"
#include "drivers/sim/world.h"

namespace incline::drivers::sim {

/// A ray: origin in world coordinates and a direction of unit length.
struct Ray {
  Eigen::Vector3d origin = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction = Eigen::Vector3d::UnitX();
};

enum class HitKind : std::uint8_t {
  kNone,       ///< nothing within range
  kFloor,      ///< the floor plane z = 0 inside the extent
  kPrimitive,  ///< World::primitives[index]
  kActor,      ///< World::actors[index]
};

struct RayHit {
  HitKind kind = HitKind::kNone;
  double range_m = std::numeric_limits<double>::infinity();  ///< distance along the ray
  int index = -1;  ///< primitive or actor index (see kind); -1 for floor/none
  /// Which piece of the primitive: stairs: the step (0 = at `start`); table: 0..3 legs, 4 the
  /// top; every other primitive 0.
  int part = -1;
  [[nodiscard]] bool hit() const noexcept { return kind != HitKind::kNone; }
};

/// An actor at one instant: a solid vertical cylinder standing on z = 0.
struct ActorDisc {
  double x_m = 0.0;
  double y_m = 0.0;
  double radius_m = 0.0;
  double height_m = 0.0;
  int actor = -1;  ///< index into World::actors
};

/// The actors that take part in a run and where they are now. Sized at construction; update()
/// is real-time safe. Keeps a pointer to the world, which must outlive it.
class ActorSet {
 public:
  /// Every actor of the world is active.
  explicit ActorSet(const World& world);
  /// Only the actors with the given ids (a task's `navigation.actors`); an unknown id is an
  /// error naming it. Not real-time safe.
  static core::Expected<ActorSet> with_active(const World& world,
                                              const std::vector<std::string>& ids);
  /// No actor at all.
  static ActorSet none(const World& world);

  /// Places the active actors at simulated time t (those not yet started are absent).
  /// Real-time safe.
  void update(double t_s) noexcept;
  /// The actors present at the last update(). Real-time safe.
  [[nodiscard]] std::span<const ActorDisc> discs() const noexcept {
    return {discs_.data(), present_};
  }
  [[nodiscard]] bool is_active(int actor_index) const noexcept;

 private:
  ActorSet(const World& world, std::vector<int> active);
  const World* world_;
  std::vector<int> active_;
  std::vector<ActorDisc> discs_;
  std::size_t present_ = 0;
};

/// Which primitives a query ignores: those whose see_through has any of these bits.
/// kSolid ignores nothing (the robot's body, evaluation); a sensor mask hides glass.
enum class Visibility : std::uint8_t {
  kSolid = 0,
  kLaser = static_cast<std::uint8_t>(Sensor::kLaser),
  kDepth = static_cast<std::uint8_t>(Sensor::kDepth),
};

class RayCaster {
 public:
  struct Options {
    double cell_m = 0.5;      ///< edge of a grid cell
    int max_cells = 1 << 20;  ///< the cell edge grows until the grid has at most this many
    /// Worlds with at most this many pieces are searched piece by piece instead of walking
    /// the grid: cheaper for small scenes (the café's 21 pieces: 98 vs 165 µs per laser
    /// scan, docs/benchmarks.md). Same results either way.
    std::size_t brute_force_max_pieces = 32;
  };
  /// Decomposes the world's primitives and builds the grid. Keeps no reference to the world.
  /// Not real-time safe.
  explicit RayCaster(const World& world) : RayCaster(world, Options{}) {}
  RayCaster(const World& world, const Options& options);

  /// Nearest hit along `ray` within [0, max_range_m]. A ray that starts inside a solid hits
  /// it at range 0. Real-time safe.
  [[nodiscard]] RayHit cast(const Ray& ray, double max_range_m, Visibility visibility,
                            std::span<const ActorDisc> actors = {}) const noexcept;

  /// Ray bundles (the depth camera's image tiles): the pieces visible to `visibility` whose
  /// bounding boxes overlap the box [lo, hi] go into `out`. Returns how many there are; a
  /// return value above out.size() means `out` was too small (use cast() then). Every ray
  /// that stays inside the box can only hit these pieces, the floor or an actor.
  /// Real-time safe.
  std::size_t gather(const Eigen::Vector3d& lo, const Eigen::Vector3d& hi, Visibility visibility,
                     std::span<std::uint32_t> out) const noexcept;
  /// cast() restricted to gathered pieces, for a ray that stays inside the gather box within
  /// max_range_m. Same result as cast() for such a ray. Real-time safe.
  [[nodiscard]] RayHit cast_among(const Ray& ray, double max_range_m,
                                  std::span<const std::uint32_t> pieces,
                                  std::span<const ActorDisc> actors = {}) const noexcept;

  /// Number of convex pieces and grid cells (for tests and benchmarks).
  [[nodiscard]] std::size_t piece_count() const noexcept { return pieces_.size(); }
  [[nodiscard]] std::size_t cell_count() const noexcept {
    return static_cast<std::size_t>(nx_) * static_cast<std::size_t>(ny_);
  }

  /// One convex solid piece. Public so that the collision checker can reuse the
  /// decomposition; not part of the stable API.
  struct Piece {
    enum class Kind : std::uint8_t { kPrism, kCylinder };
    Kind kind = Kind::kPrism;
    std::uint8_t see_through = 0;
    std::int16_t part = 0;
    int primitive = -1;
    // Prism: local frame at (ox, oy) turned by yaw (cos c, sin s); u along, v across.
    // Solid: u0 <= u <= u1, v0 <= v <= v1, z0 <= z <= z1 and, if sloped, z <= a + k·u.
    // Cylinder: centre (ox, oy), radius u1, z0 <= z <= z1.
    double ox = 0.0, oy = 0.0, c = 1.0, s = 0.0;
    double u0 = 0.0, u1 = 0.0, v0 = 0.0, v1 = 0.0, z0 = 0.0, z1 = 0.0;
    bool sloped = false;
    double a = 0.0, k = 0.0;
    Eigen::Vector3d lo = Eigen::Vector3d::Zero();  ///< world bounding box
    Eigen::Vector3d hi = Eigen::Vector3d::Zero();
  };
  [[nodiscard]] std::span<const Piece> pieces() const noexcept { return pieces_; }

 private:
  void floor_and_actors(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                        std::span<const ActorDisc> actors, double& best_t,
                        RayHit& best) const noexcept;
  void walk(const Eigen::Vector3d& o, const Eigen::Vector3d& d, std::uint8_t mask, double& best_t,
            RayHit& best) const noexcept;

  std::vector<Piece> pieces_;
  bool brute_force_ = false;
  // Compressed rows: the pieces of cell i are cell_pieces_[cell_start_[i] .. cell_start_[i+1]).
  std::vector<std::uint32_t> cell_start_;
  std::vector<std::uint32_t> cell_pieces_;
  std::vector<std::uint8_t> cell_skip_;  // distance to the nearest non-empty cell (cells)
  int nx_ = 0;
  int ny_ = 0;
  double cell_m_ = 0.5;
  double extent_x_m_ = 0.0;
  double extent_y_m_ = 0.0;
};

}  // namespace incline::drivers::sim
