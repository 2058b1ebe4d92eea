#include "maps/slam2d/relation_metric.h"

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

namespace incline::maps::slam2d {

namespace {

bool parse_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

// Index of the trajectory point whose time is within tol of t, or -1.
int find_stamp(const std::vector<double>& sorted, const std::vector<int>& order, double t,
               double tol) {
  auto it = std::lower_bound(sorted.begin(), sorted.end(), t - tol);
  if (it == sorted.end() || std::abs(*it - t) > tol) return -1;
  return order[static_cast<std::size_t>(it - sorted.begin())];
}

void mean_std(const std::vector<double>& v, double& mean, double& stdev) {
  mean = 0.0;
  stdev = 0.0;
  if (v.empty()) return;
  for (double x : v) mean += x;
  mean /= static_cast<double>(v.size());
  for (double x : v) stdev += (x - mean) * (x - mean);
  stdev = std::sqrt(stdev / static_cast<double>(v.size()));
}

}  // namespace

core::Expected<std::vector<Relation>> read_relations(const std::string& path) {
  std::ifstream in(path);
  if (!in) return core::Error{path + ": cannot open"};
  std::vector<Relation> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::vector<std::string> tok;
    for (std::string w; ls >> w;) tok.push_back(w);
    if (tok.empty() || tok[0][0] == '#') continue;
    double v[8];
    bool good = tok.size() == 8;
    for (std::size_t k = 0; good && k < 8; ++k) good = parse_double(tok[k], v[k]);
    if (!good) {
      return core::Error{path + ":" + std::to_string(lineno) +
                         ": expected 't1 t2 x y z roll pitch yaw' (8 numbers)"};
    }
    out.push_back({v[0], v[1], {v[2], v[3], v[7]}});
  }
  return out;
}

RelationScore evaluate_relations(const std::vector<TrajectoryPoint>& trajectory,
                                 const std::vector<Relation>& relations, double tolerance_s) {
  RelationScore score;
  std::vector<int> order(trajectory.size());
  for (std::size_t i = 0; i < order.size(); ++i) order[i] = static_cast<int>(i);
  std::sort(order.begin(), order.end(), [&](int a, int b) {
    return trajectory[static_cast<std::size_t>(a)].timestamp_s <
           trajectory[static_cast<std::size_t>(b)].timestamp_s;
  });
  std::vector<double> stamps(order.size());
  for (std::size_t i = 0; i < order.size(); ++i) {
    stamps[i] = trajectory[static_cast<std::size_t>(order[i])].timestamp_s;
  }
  std::vector<double> rot_deg;
  for (const Relation& r : relations) {
    const int a = find_stamp(stamps, order, r.t1_s, tolerance_s);
    const int b = find_stamp(stamps, order, r.t2_s, tolerance_s);
    if (a < 0 || b < 0) {
      ++score.unmatched;
      continue;
    }
    const core::Pose2D est = core::between(trajectory[static_cast<std::size_t>(a)].pose,
                                           trajectory[static_cast<std::size_t>(b)].pose);
    const core::Pose2D err = core::between(r.delta, est);
    score.translation_errors_m.push_back(std::hypot(err.x_m, err.y_m));
    rot_deg.push_back(std::abs(err.yaw_rad) * 180.0 / std::numbers::pi);
  }
  score.matched = static_cast<int>(rot_deg.size());
  mean_std(score.translation_errors_m, score.translation_mean_m, score.translation_std_m);
  mean_std(rot_deg, score.rotation_mean_deg, score.rotation_std_deg);
  return score;
}

std::vector<Relation> derive_relations(const std::vector<TrajectoryPoint>& reference,
                                       const DeriveRelationsOptions& options) {
  std::vector<Relation> out;
  const int n = static_cast<int>(reference.size());
  auto rel = [&](int i, int j) {
    const auto& a = reference[static_cast<std::size_t>(i)];
    const auto& b = reference[static_cast<std::size_t>(j)];
    return Relation{a.timestamp_s, b.timestamp_s, core::between(a.pose, b.pose)};
  };
  if (options.sequential) {
    for (int i = 0; i + 1 < n; ++i) out.push_back(rel(i, i + 1));
  }
  struct Pair {
    int i;
    int j;
    double d;
  };
  std::vector<Pair> pairs;
  for (int i = 0; i < n; ++i) {
    Pair best{-1, -1, options.revisit_max_distance_m};
    for (int j = i + options.revisit_min_separation; j < n; ++j) {
      const auto& a = reference[static_cast<std::size_t>(i)].pose;
      const auto& b = reference[static_cast<std::size_t>(j)].pose;
      const double d = std::hypot(a.x_m - b.x_m, a.y_m - b.y_m);
      if (d <= best.d) best = {i, j, d};
    }
    if (best.i >= 0) pairs.push_back(best);
  }
  std::sort(pairs.begin(), pairs.end(),
            [](const Pair& a, const Pair& b) { return a.d < b.d || (a.d == b.d && a.i < b.i); });
  if (static_cast<int>(pairs.size()) > options.revisit_max_count) {
    pairs.resize(static_cast<std::size_t>(std::max(0, options.revisit_max_count)));
  }
  std::sort(pairs.begin(), pairs.end(), [](const Pair& a, const Pair& b) { return a.i < b.i; });
  for (const Pair& p : pairs) out.push_back(rel(p.i, p.j));
  return out;
}

}  // namespace incline::maps::slam2d
