// config/tasks/: every task file is shaped as ../shared/spec/tasks-and-reports.md says, and
// each experiment is what it claims to be on the café's ground truth: starts and goals clear of
// everything for the footprint, goals reachable (without the stairs), route lengths like the
// paper's, task 4 facing the stairs, task 5's route crossing the person's walk.
#include <cmath>
#include <filesystem>
#include <limits>
#include <queue>
#include <set>
#include <string>
#include <vector>

#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include "drivers/sim/task.h"
#include "drivers/sim/world.h"
#include "drivers/sim/world_truth.h"
#include "maps/distance/distance_field.h"

namespace incline {
namespace {

namespace fs = std::filesystem;
using drivers::sim::TruthClass;

constexpr double kFootprintM = 0.32;
const fs::path kTasks = fs::path(INCLINE_SOURCE_DIR) / "config" / "tasks";

std::vector<fs::path> task_files() {
  std::vector<fs::path> out;
  for (const auto& e : fs::recursive_directory_iterator(kTasks)) {
    if (e.path().extension() == ".yaml") out.push_back(e.path());
  }
  std::sort(out.begin(), out.end());
  return out;
}

void keys_within(const YAML::Node& n, const std::set<std::string>& allowed, const std::string& f) {
  ASSERT_TRUE(n.IsMap()) << f;
  for (auto it = n.begin(); it != n.end(); ++it) {
    EXPECT_TRUE(allowed.count(it->first.Scalar()) == 1) << f << ": unexpected key " << it->first;
  }
}

std::vector<double> nums(const YAML::Node& n, std::size_t count, const std::string& what) {
  std::vector<double> v;
  EXPECT_TRUE(n.IsSequence() && n.size() == count) << what;
  if (!n.IsSequence()) return v;
  for (const auto& x : n) v.push_back(x.as<double>());
  return v;
}

// The café, its truth raster and the clearance of every cell for the footprint.
struct Cafe {
  drivers::sim::World world;
  drivers::sim::TruthMap truth;
  maps::DistanceField clearance;

  Cafe() {
    auto w = drivers::sim::load_world((kTasks / ".." / "worlds" / "cafe.yaml").string());
    EXPECT_TRUE(w.ok()) << w.error();
    world = w.value();
    truth = drivers::sim::rasterize_truth(world);
    std::vector<std::uint8_t> mask(truth.geometry.size());
    for (std::size_t i = 0; i < mask.size(); ++i) {
      mask[i] = drivers::sim::is_traversable(truth.classes[i]) ? 0 : 1;
    }
    clearance.reset(truth.geometry);
    clearance.compute_from_mask(mask.data());
  }
  [[nodiscard]] bool fits(double x, double y) const {
    return static_cast<double>(clearance.distance_at_world(x, y)) >= kFootprintM;
  }
  /// Shortest 8-connected path length through cells where the footprint fits; +inf if none.
  /// `crossing` receives the x where the path crosses y = 5 (NaN if it does not).
  double path_length(double sx, double sy, double gx, double gy, double* crossing = nullptr) const {
    const auto& g = truth.geometry;
    const auto s = g.world_to_cell(sx, sy);
    const auto t = g.world_to_cell(gx, gy);
    std::vector<double> dist(g.size(), std::numeric_limits<double>::infinity());
    std::vector<std::int64_t> prev(g.size(), -1);
    using Item = std::pair<double, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> pq;
    dist[g.index(s)] = 0.0;
    pq.push({0.0, g.index(s)});
    while (!pq.empty()) {
      const auto [d, i] = pq.top();
      pq.pop();
      if (d > dist[i]) continue;
      const int cx = static_cast<int>(i % static_cast<std::size_t>(g.width));
      const int cy = static_cast<int>(i / static_cast<std::size_t>(g.width));
      for (int dx = -1; dx <= 1; ++dx) {
        for (int dy = -1; dy <= 1; ++dy) {
          const maps::CellIndex n{cx + dx, cy + dy};
          if ((dx == 0 && dy == 0) || !g.contains(n) ||
              static_cast<double>(clearance.distance_m(n)) < kFootprintM) {
            continue;
          }
          const double nd = d + std::hypot(dx, dy) * g.resolution_m;
          const std::size_t ni = g.index(n);
          if (nd < dist[ni]) {
            dist[ni] = nd;
            prev[ni] = static_cast<std::int64_t>(i);
            pq.push({nd, ni});
          }
        }
      }
    }
    const double len = dist[g.index(t)];
    if (crossing != nullptr) {
      *crossing = std::nan("");
      for (std::int64_t i = static_cast<std::int64_t>(g.index(t)); i >= 0;
           i = prev[static_cast<std::size_t>(i)]) {
        const int cy =
            static_cast<int>(static_cast<std::size_t>(i) / static_cast<std::size_t>(g.width));
        const int cx =
            static_cast<int>(static_cast<std::size_t>(i) % static_cast<std::size_t>(g.width));
        if (cy == g.world_to_cell(0.0, 5.0).y) *crossing = (cx + 0.5) * g.resolution_m;
      }
    }
    return len;
  }
};

const Cafe& cafe() {
  static const Cafe c;
  return c;
}

TEST(Tasks, EveryFileFollowsTheSpec) {
  const auto files = task_files();
  ASSERT_GE(files.size(), 6u);
  const std::set<std::string> kinds = {"laser_dropout", "laser_garbage", "can_bus_off",
                                       "segway_silent", "depth_dropout", "kidnap",
                                       "cpu_hog"};
  for (const auto& path : files) {
    const std::string f = path.lexically_relative(kTasks).string();
    SCOPED_TRACE(f);
    const YAML::Node t = YAML::LoadFile(path.string());
    keys_within(t, {"world", "seed", "mapping", "navigation"}, f);
    const fs::path world = path.parent_path() / t["world"].as<std::string>();
    EXPECT_TRUE(fs::exists(world)) << world;
    EXPECT_GE(t["seed"].as<long long>(), 0);
    keys_within(t["mapping"], {"route", "speed"}, f);
    ASSERT_TRUE(t["mapping"]["route"].IsSequence());
    for (const auto& p : t["mapping"]["route"]) {
      const auto v = nums(p, 2, f + " route point");
      ASSERT_EQ(v.size(), 2u);
      EXPECT_TRUE(cafe().fits(v[0], v[1])) << "route point " << v[0] << "," << v[1];
    }
    EXPECT_GT(t["mapping"]["speed"].as<double>(), 0.0);
    if (!t["navigation"]) {
      EXPECT_EQ(path.filename(), "mapping_tour.yaml");
      continue;
    }
    const YAML::Node n = t["navigation"];
    keys_within(n,
                {"start", "initial_pose_error", "global_localization", "goals", "time_limit_s",
                 "actors", "faults"},
                f);
    const auto start = nums(n["start"], 3, "start");
    ASSERT_EQ(start.size(), 3u);
    EXPECT_TRUE(cafe().fits(start[0], start[1])) << "start";
    if (n["initial_pose_error"]) nums(n["initial_pose_error"], 3, "initial_pose_error");
    if (n["global_localization"]) n["global_localization"].as<bool>();
    ASSERT_TRUE(n["goals"].IsSequence() && n["goals"].size() >= 1);
    for (const auto& g : n["goals"]) {
      keys_within(g, {"pose", "tolerance_xy", "tolerance_yaw"}, f);
      const auto p = nums(g["pose"], 3, "goal pose");
      ASSERT_EQ(p.size(), 3u);
      EXPECT_TRUE(cafe().fits(p[0], p[1])) << "goal " << p[0] << "," << p[1];
      EXPECT_GT(g["tolerance_xy"].as<double>(), 0.0);
      EXPECT_GT(g["tolerance_yaw"].as<double>(), 0.0);
      EXPECT_TRUE(std::isfinite(cafe().path_length(start[0], start[1], p[0], p[1])))
          << "goal unreachable without the stairs";
    }
    EXPECT_GT(n["time_limit_s"].as<double>(), 0.0);
    for (const auto& a : n["actors"]) {
      EXPECT_NE(cafe().world.find_actor(a.as<std::string>()), nullptr) << a;
    }
    for (const auto& fault : n["faults"]) {
      EXPECT_EQ(kinds.count(fault["kind"].as<std::string>()), 1u);
      EXPECT_GE(fault["at_s"].as<double>(), 0.0);
      if (fault["duration_s"]) {
        EXPECT_GT(fault["duration_s"].as<double>(), 0.0);
      }
    }
  }
}

// The simulator's own task loader (drivers/sim/task.h) accepts every file, with what we meant.
TEST(Tasks, TheSimulatorsLoaderAcceptsEveryFile) {
  const auto tour = drivers::sim::load_task((kTasks / "mapping_tour.yaml").string());
  ASSERT_TRUE(tour.ok()) << tour.error();
  ASSERT_TRUE(tour->mapping.has_value());
  EXPECT_GE(tour->mapping->route.size(), 2u);
  for (const auto& path : task_files()) {
    const auto t = drivers::sim::load_task(path.string());
    ASSERT_TRUE(t.ok()) << t.error();
    EXPECT_EQ(t->world.name, "cafe");
    ASSERT_TRUE(t->mapping.has_value()) << path;
    // Every task carries the tour's route (the map a task runs on is the tour's).
    ASSERT_EQ(t->mapping->route.size(), tour->mapping->route.size()) << path;
    for (std::size_t i = 0; i < t->mapping->route.size(); ++i) {
      EXPECT_EQ(t->mapping->route[i].x_m, tour->mapping->route[i].x_m) << path << " point " << i;
      EXPECT_EQ(t->mapping->route[i].y_m, tour->mapping->route[i].y_m) << path << " point " << i;
    }
    if (path.filename() == "mapping_tour.yaml") {
      EXPECT_FALSE(t->navigation.has_value());
      continue;
    }
    ASSERT_TRUE(t->navigation.has_value()) << path;
    ASSERT_TRUE(t->navigation->actors.has_value()) << path;  // explicit: [] or [person_1]
    // Task 5 and its variants from other starts (people/) have person_1.
    const bool person =
        path.filename() == "task5_person.yaml" || path.parent_path().filename() == "people";
    EXPECT_EQ(t->navigation->actors->size(), person ? 1u : 0u) << path;
    const bool fault_run = path.parent_path().filename() == "faults";
    EXPECT_EQ(t->navigation->faults.size(), fault_run ? 1u : 0u) << path;
  }
}

struct Nav {
  std::vector<double> start;
  std::vector<double> goal;
};
Nav nav_of(const std::string& name) {
  const YAML::Node n = YAML::LoadFile((kTasks / name).string())["navigation"];
  Nav t;
  for (const auto& x : n["start"]) t.start.push_back(x.as<double>());
  for (const auto& x : n["goals"][0]["pose"]) t.goal.push_back(x.as<double>());
  return t;
}
double surface(const Nav& t) {
  return drivers::sim::surface_height(cafe().world, t.goal[0], t.goal[1]);
}

TEST(Tasks, Task1IsAGroundGoalAbout9mAway) {
  const Nav t = nav_of("task1_ground.yaml");
  EXPECT_DOUBLE_EQ(surface(t), 0.0);
  const double len = cafe().path_length(t.start[0], t.start[1], t.goal[0], t.goal[1]);
  EXPECT_GE(len, 8.0);
  EXPECT_LE(len, 9.6);
}

TEST(Tasks, PlatformGoalsAreOnThePlatform) {
  for (const char* f : {"task2_platform.yaml", "task3_far_platform.yaml", "task4_stairs.yaml",
                        "task5_person.yaml"}) {
    const Nav t = nav_of(f);
    EXPECT_NEAR(surface(t), 0.36, 1e-9) << f;
    EXPECT_DOUBLE_EQ(drivers::sim::surface_height(cafe().world, t.start[0], t.start[1]), 0.0) << f;
  }
  const Nav t2 = nav_of("task2_platform.yaml");
  const double l2 = cafe().path_length(t2.start[0], t2.start[1], t2.goal[0], t2.goal[1]);
  EXPECT_GE(l2, 6.5);
  EXPECT_LE(l2, 8.5);
  const Nav t3 = nav_of("task3_far_platform.yaml");
  EXPECT_GT(cafe().path_length(t3.start[0], t3.start[1], t3.goal[0], t3.goal[1]), 1.5 * l2);
}

TEST(Tasks, Task4FacesTheStairsAndMustGoRound) {
  const Nav t = nav_of("task4_stairs.yaml");
  const auto* stairs = cafe().world.find_primitive("stairs");
  ASSERT_NE(stairs, nullptr);
  const auto& s = std::get<drivers::sim::Stairs>(stairs->shape);
  const double bearing = std::atan2(s.start.y_m - t.start[1], s.start.x_m - t.start[0]);
  EXPECT_NEAR(t.start[2], bearing, 0.05);
  // Through the stairs it would be short; without them it is much longer.
  const double around = cafe().path_length(t.start[0], t.start[1], t.goal[0], t.goal[1]);
  const double via_stairs = std::hypot(s.start.x_m - t.start[0], s.start.y_m - t.start[1]) +
                            std::hypot(t.goal[0] - s.start.x_m, t.goal[1] - s.start.y_m);
  EXPECT_GT(around, 1.5 * via_stairs);
}

TEST(Tasks, Task5CrossesThePersonsWalk) {
  const Nav t = nav_of("task5_person.yaml");
  double x = 0.0;
  const double len = cafe().path_length(t.start[0], t.start[1], t.goal[0], t.goal[1], &x);
  ASSERT_TRUE(std::isfinite(len));
  const auto* person = cafe().world.find_actor("person_1");
  ASSERT_NE(person, nullptr);
  ASSERT_TRUE(std::isfinite(x)) << "the route does not cross y = 5";
  EXPECT_GE(x, person->path.front().x_m);
  EXPECT_LE(x, person->path.back().x_m);
  // Where the person is when the robot, at the paper's 0.6 m/s after ~1 s to start, gets
  // there: within a metre of the crossing.
  const double to_cross = std::hypot(x - t.start[0], 5.0 - t.start[1]);
  const auto p = person->position_at(1.0 + to_cross / 0.6);
  ASSERT_TRUE(p.has_value());
  EXPECT_LT(std::abs(p->x_m - x), 1.0) << "person at x = " << p->x_m << ", crossing at " << x;
}

TEST(Tasks, PeopleVariantsAreTask5FromOtherStarts) {
  // config/tasks/people/: task 5's goal, person and limits, only the start differs (and each
  // is a different one).
  const auto t5 = drivers::sim::load_task((kTasks / "task5_person.yaml").string());
  ASSERT_TRUE(t5.ok()) << t5.error();
  std::set<std::pair<double, double>> starts{
      {t5->navigation->start.x_m, t5->navigation->start.y_m}};
  int n = 0;
  for (const auto& e : fs::directory_iterator(kTasks / "people")) {
    const auto t = drivers::sim::load_task(e.path().string());
    ASSERT_TRUE(t.ok()) << t.error();
    ASSERT_TRUE(t->navigation.has_value()) << e.path();
    const auto& a = *t->navigation;
    const auto& b = *t5->navigation;
    ASSERT_EQ(a.goals.size(), b.goals.size()) << e.path();
    EXPECT_EQ(a.goals[0].pose.x_m, b.goals[0].pose.x_m) << e.path();
    EXPECT_EQ(a.goals[0].pose.y_m, b.goals[0].pose.y_m) << e.path();
    EXPECT_EQ(a.time_limit_s, b.time_limit_s) << e.path();
    EXPECT_TRUE(starts.insert({a.start.x_m, a.start.y_m}).second) << e.path() << ": same start";
    ++n;
  }
  EXPECT_GE(n, 5);
}

}  // namespace
}  // namespace incline
