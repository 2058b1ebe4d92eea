#pragma once
// The relation-based SLAM metric of Kümmerle et al., "On measuring the accuracy of SLAM
// algorithms" (Autonomous Robots, 2009): for every relation (i, j) with a reference relative
// pose δ*_ij, the error is ε_ij = δ*_ij⁻¹ ⊕ (x_i⁻¹ ⊕ x_j); the score is the mean ± (population)
// standard deviation of |translation(ε)| in metres and of |rotation(ε)| in degrees over the
// relations whose two timestamps are found in the trajectory. Not real-time safe.

#include <string>
#include <vector>

#include "core/common/expected.h"
#include "core/common/pose2d.h"
#include "maps/carmen/carmen_log.h"

namespace incline::maps::slam2d {

/// One relation: `t1 t2 x y z roll pitch yaw` in the file (z, roll, pitch unused in 2D).
struct Relation {
  double t1_s = 0.0;
  double t2_s = 0.0;
  core::Pose2D delta;  ///< pose at t2 in the frame of the pose at t1
};

/// Reads a relations file; blank lines and '#' comments are skipped, a malformed line is an
/// error naming the file and line.
core::Expected<std::vector<Relation>> read_relations(const std::string& path);

struct RelationScore {
  int matched = 0;  ///< relations whose two timestamps were found
  int unmatched = 0;
  double translation_mean_m = 0.0;
  double translation_std_m = 0.0;
  double rotation_mean_deg = 0.0;
  double rotation_std_deg = 0.0;
  std::vector<double> translation_errors_m;  ///< per matched relation, in file order
};

/// Scores a trajectory; a relation's timestamp matches a trajectory point within `tolerance_s`.
RelationScore evaluate_relations(const std::vector<TrajectoryPoint>& trajectory,
                                 const std::vector<Relation>& relations, double tolerance_s = 1e-4);

struct DeriveRelationsOptions {
  /// Relations between each scan and the next.
  bool sequential = true;
  /// Plus relations between scans at least this many scans apart and at most this far from
  /// each other in the reference (revisits: they test the loop closures).
  int revisit_min_separation = 50;
  double revisit_max_distance_m = 1.0;
  /// At most one revisit relation per scan and this many in total (the closest ones).
  int revisit_max_count = 200;
};

/// Derives relations from a reference trajectory (e.g. a published SLAM solution, for data
/// without ground-truth relations). The scores they give measure agreement with that
/// reference, not accuracy.
std::vector<Relation> derive_relations(const std::vector<TrajectoryPoint>& reference,
                                       const DeriveRelationsOptions& options = {});

}  // namespace incline::maps::slam2d
