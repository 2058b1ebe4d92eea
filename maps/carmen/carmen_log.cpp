#include "maps/carmen/carmen_log.h"

#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fstream>
#include <numbers>
#include <sstream>

namespace incline::maps {
namespace {

// Strict number parsing: the whole token must be a finite number.
bool to_double(const std::string& s, double& out) {
  if (s.empty()) return false;
  char* end = nullptr;
  errno = 0;
  out = std::strtod(s.c_str(), &end);
  return errno == 0 && end == s.c_str() + s.size() && std::isfinite(out);
}

bool to_count(const std::string& s, int max, int& out) {
  double d = 0.0;
  if (!to_double(s, d) || d < 1.0 || d > max || std::floor(d) != d) return false;
  out = static_cast<int>(d);
  return true;
}

constexpr int kMaxBeamsInLog = 100000;

float flaser_increment(int n) {
  const double pi = std::numbers::pi;
  for (int base : {180, 360, 540}) {
    if (n == base || n == base + 1) return static_cast<float>(pi / base);
  }
  return static_cast<float>(pi / (n > 1 ? n - 1 : 1));
}

// Returns an empty string on success or the reason the line is malformed.
std::string parse_flaser(const std::vector<std::string>& t, CarmenScan& s) {
  int n = 0;
  if (t.size() < 2 || !to_count(t[1], kMaxBeamsInLog, n)) return "bad beam count";
  const std::size_t need = 2 + static_cast<std::size_t>(n) + 7;
  if (t.size() < need)
    return "expected " + std::to_string(need) + " fields, got " + std::to_string(t.size());
  s.ranges_m.resize(static_cast<std::size_t>(n));
  for (int i = 0; i < n; ++i) {
    double r = 0.0;
    if (!to_double(t[2 + static_cast<std::size_t>(i)], r))
      return "bad range at beam " + std::to_string(i);
    s.ranges_m[static_cast<std::size_t>(i)] = static_cast<float>(r);
  }
  double v[7];
  for (std::size_t k = 0; k < 7; ++k) {
    if (!to_double(t[2 + static_cast<std::size_t>(n) + k], v[k]))
      return "bad pose or timestamp field";
  }
  s.pose = {v[0], v[1], v[2]};
  s.odom = {v[3], v[4], v[5]};
  s.timestamp_s = v[6];
  s.angle_min_rad = static_cast<float>(-std::numbers::pi / 2.0);
  s.angle_increment_rad = flaser_increment(n);
  s.max_range_m = 0.0f;
  return {};
}

// ROBOTLASER1 laser_type start_angle fov resolution max_range accuracy remission_mode
//   n r1..rn m rem1..remm laser_x laser_y laser_theta robot_x robot_y robot_theta
//   tv rv forward_safety side_safety turn_axis timestamp host logger_timestamp
std::string parse_robotlaser(const std::vector<std::string>& t, CarmenScan& s) {
  if (t.size() < 9) return "too few fields";
  double start = 0.0;
  double fov = 0.0;
  double res = 0.0;
  double maxr = 0.0;
  if (!to_double(t[2], start) || !to_double(t[3], fov) || !to_double(t[4], res) ||
      !to_double(t[5], maxr)) {
    return "bad angle or range header";
  }
  int n = 0;
  if (!to_count(t[8], kMaxBeamsInLog, n)) return "bad beam count";
  std::size_t i = 9;
  if (t.size() < i + static_cast<std::size_t>(n) + 1) return "truncated ranges";
  s.ranges_m.resize(static_cast<std::size_t>(n));
  for (int k = 0; k < n; ++k, ++i) {
    double r = 0.0;
    if (!to_double(t[i], r)) return "bad range at beam " + std::to_string(k);
    s.ranges_m[static_cast<std::size_t>(k)] = static_cast<float>(r);
  }
  double mrem = 0.0;
  if (!to_double(t[i], mrem) || mrem < 0 || mrem > kMaxBeamsInLog) return "bad remission count";
  i += 1 + static_cast<std::size_t>(mrem);
  if (t.size() < i + 12) return "truncated poses";
  double v[12];
  for (std::size_t k = 0; k < 12; ++k) {
    if (!to_double(t[i + k], v[k])) return "bad pose field";
  }
  s.pose = {v[0], v[1], v[2]};
  s.odom = {v[3], v[4], v[5]};
  s.timestamp_s = v[11];
  s.angle_min_rad = static_cast<float>(start);
  s.angle_increment_rad = static_cast<float>(res);
  s.max_range_m = static_cast<float>(maxr);
  return {};
}

}  // namespace

core::Expected<CarmenLog> read_carmen_log(const std::string& path) {
  std::ifstream in(path);
  if (!in) return core::Error{path + ": cannot open"};
  CarmenLog log;
  std::string line;
  int lineno = 0;
  int nonempty = 0;
  std::vector<std::string> tok;
  while (std::getline(in, line)) {
    ++lineno;
    if (line.empty() || line[0] == '#') continue;
    std::istringstream ls(line);
    tok.clear();
    for (std::string w; ls >> w;) tok.push_back(std::move(w));
    if (tok.empty()) continue;
    ++nonempty;
    std::string why;
    CarmenScan s;
    s.line = lineno;
    if (tok[0] == "FLASER") {
      why = parse_flaser(tok, s);
    } else if (tok[0] == "ROBOTLASER1") {
      why = parse_robotlaser(tok, s);
    } else {
      if (tok[0] == "ODOM") ++log.odom_lines;
      continue;  // other message types (PARAM, SYNC, RLASER, ...) are not used
    }
    if (!why.empty()) {
      ++log.skipped_lines;
      log.warnings.push_back(path + ":" + std::to_string(lineno) + ": skipped " + tok[0] +
                             " line: " + why);
      continue;
    }
    log.scans.push_back(std::move(s));
  }
  if (nonempty == 0) return core::Error{path + ": empty log"};
  if (log.scans.empty()) {
    return core::Error{path + ": no laser lines (FLASER or ROBOTLASER1)" +
                       (log.skipped_lines > 0
                            ? " that parse; " + std::to_string(log.skipped_lines) +
                                  " malformed, the first: " + log.warnings.front()
                            : std::string())};
  }
  return log;
}

core::Expected<void> write_trajectory(const std::string& path,
                                      const std::vector<TrajectoryPoint>& points) {
  std::FILE* f = std::fopen(path.c_str(), "w");
  if (f == nullptr) return core::Error{path + ": cannot write"};
  for (const auto& p : points) {
    std::fprintf(f, "%.6f %.6f %.6f %.6f\n", p.timestamp_s, p.pose.x_m, p.pose.y_m, p.pose.yaw_rad);
  }
  const bool ok = std::fclose(f) == 0;
  if (!ok) return core::Error{path + ": write failed"};
  return {};
}

core::Expected<std::vector<TrajectoryPoint>> read_trajectory(const std::string& path) {
  std::ifstream in(path);
  if (!in) return core::Error{path + ": cannot open"};
  std::vector<TrajectoryPoint> out;
  std::string line;
  int lineno = 0;
  while (std::getline(in, line)) {
    ++lineno;
    std::istringstream ls(line);
    std::string a[4];
    std::string extra;
    if (!(ls >> a[0]) || a[0][0] == '#') continue;
    double v[4];
    bool good = static_cast<bool>(ls >> a[1] >> a[2] >> a[3]) && !(ls >> extra);
    for (int k = 0; good && k < 4; ++k) good = to_double(a[k], v[k]);
    if (!good) {
      return core::Error{path + ":" + std::to_string(lineno) + ": expected 'timestamp x y theta'"};
    }
    out.push_back({v[0], {v[1], v[2], v[3]}});
  }
  return out;
}

}  // namespace incline::maps
