// The plan worker's anytime improvement (core/controller/plan_worker.h): a shorter path is
// handed over only past the margin (both sides, in metres and as a fraction), not while a new
// obstacle is next to the robot, never for a path it did not hand out, and an improvement
// yields to a queued or incoming request (preemption, also across threads). Deterministic:
// the same requests give the same records.

#include <atomic>
#include <chrono>
#include <cmath>
#include <memory>
#include <thread>
#include <vector>

#include <gtest/gtest.h>

#include "core/controller/plan_worker.h"

namespace incline::core::controller {
namespace {

// A 10 m x 6 m room with a block in the middle (x 4..6, y 1..4.5): from (1, 4.5) to (9, 4.5)
// the way over the block (the 1.45 m gap along the north wall) is about 8.1 m, the way under
// it (the 0.95 m gap along the south wall) about 11.8 m.
maps::OccupancyGrid room() {
  maps::GridGeometry g;
  g.width = 200;
  g.height = 120;
  g.resolution_m = 0.05;
  maps::OccupancyGrid grid(g, maps::cell::kFree);
  for (int y = 0; y < g.height; ++y) {
    for (int x = 0; x < g.width; ++x) {
      const bool border = x == 0 || y == 0 || x == g.width - 1 || y == g.height - 1;
      const bool block = x >= 80 && x < 120 && y >= 20 && y < 90;
      if (border || block) grid.set(x, y, maps::cell::kOccupied);
    }
  }
  return grid;
}

constexpr Pose2D kStart{1.0, 4.5, 0.0};
constexpr Pose2D kGoal{9.0, 4.5, 0.0};

/// Obstacle points closing the north gap at x = 5 (a person standing in it).
std::vector<Point2D> north_gap_closed() {
  std::vector<Point2D> pts;
  for (double y = 4.5; y <= 5.95; y += 0.05) pts.push_back({5.0, y});
  return pts;
}

class PlanWorkerTest : public ::testing::Test {
 protected:
  void make(const PlanWorkerOptions& w = {}) {
    ch = std::make_unique<Channels>(ChannelOptions{});
    auto wo = PlanWorker::create(opt, grid, *ch, w);
    ASSERT_TRUE(wo.ok()) << wo.error();
    worker = std::move(*wo);
  }
  /// A request to kGoal; `improve` names the path to improve.
  static std::unique_ptr<PlanRequestMsg> request(std::uint32_t id, const Pose2D& start,
                                                 const std::vector<Point2D>& obstacles,
                                                 bool with_obstacles, bool improve,
                                                 std::uint32_t current_path_id) {
    auto msg = std::make_unique<PlanRequestMsg>();
    msg->request.id = id;
    msg->request.start = start;
    msg->request.goal = kGoal;
    msg->request.goal_tolerance_xy_m = 0.15;
    msg->request.use_local_obstacles = with_obstacles;
    msg->request.improve = improve;
    msg->request.current_path_id = current_path_id;
    msg->obstacle_count = static_cast<std::uint32_t>(obstacles.size());
    for (std::size_t i = 0; i < obstacles.size(); ++i) msg->obstacles[i] = obstacles[i];
    return msg;
  }
  /// Pushes a request; `improve` names the path to improve.
  void push(std::uint32_t id, const Pose2D& start, const std::vector<Point2D>& obstacles,
            bool with_obstacles, bool improve = false, std::uint32_t current_path_id = 0) {
    auto msg = request(id, start, obstacles, with_obstacles, improve, current_path_id);
    ASSERT_TRUE(ch->plan_requests.try_push(std::move(*msg)));
  }
  navigator::PlanResult result() {
    navigator::PlanResult r;
    EXPECT_TRUE(ch->plan_results.try_pop(r));
    return r;
  }
  /// The fast replan round the south (the north gap closed): the path to improve.
  std::uint32_t replanned_south() {
    push(1, kStart, north_gap_closed(), true);
    EXPECT_EQ(worker->run_pending(), 1);
    const auto r = result();
    EXPECT_EQ(r.status, navigator::PlanStatus::kOk);
    EXPECT_GT(worker->records().back().length_m, 11.0);  // round the south
    return r.path_id;
  }

  ControllerOptions opt;
  maps::OccupancyGrid grid = room();
  std::unique_ptr<Channels> ch;
  std::unique_ptr<PlanWorker> worker;
};

TEST_F(PlanWorkerTest, TheFreedShortWayIsTakenAndTheReplanStaysFast) {
  make();
  const std::uint32_t south = replanned_south();
  const PlanRecord replan = worker->records().back();
  EXPECT_TRUE(replan.replan);
  EXPECT_FALSE(replan.improve);
  // The person has gone: the improvement finds the north way, over 2.5 m shorter.
  push(2, kStart, {}, true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  const auto r = result();
  EXPECT_EQ(r.request_id, 2u);
  EXPECT_EQ(r.status, navigator::PlanStatus::kOk);
  ASSERT_NE(r.path_id, 0u);
  EXPECT_NE(r.path_id, south);
  const PlanRecord& imp = worker->records().back();
  EXPECT_TRUE(imp.improve);
  EXPECT_FALSE(imp.replan);  // not a replan: the latency figures leave it out
  EXPECT_EQ(imp.verdict, ImproveVerdict::kTaken);
  EXPECT_NEAR(imp.remaining_m, replan.length_m, 1e-9);  // from the path's own start
  EXPECT_LT(imp.length_m, 9.0);
  EXPECT_GT(imp.remaining_m - imp.length_m, 2.5);
  // The path in the mailbox is the new one, from the robot's pose.
  ASSERT_TRUE(ch->path.fetch());
  const PathMsg& p = ch->path.read_buffer();
  EXPECT_EQ(p.path_id, r.path_id);
  ASSERT_GE(p.count, 2u);
  EXPECT_NEAR(p.points[0].x_m, kStart.x_m, 1e-9);
  EXPECT_NEAR(p.points[0].y_m, kStart.y_m, 1e-9);
  for (std::uint32_t i = 0; i < p.count; ++i) EXPECT_GT(p.points[i].y_m, 4.0) << i;  // north
  // A second improvement of the taken path finds nothing clearly shorter.
  push(3, kStart, {}, true, true, r.path_id);
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_EQ(result().path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kNotShorter);
}

TEST_F(PlanWorkerTest, NothingShorterWhileTheObstacleStays) {
  make();
  const std::uint32_t south = replanned_south();
  push(2, kStart, north_gap_closed(), true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  const auto r = result();
  EXPECT_EQ(r.status, navigator::PlanStatus::kOk);
  EXPECT_EQ(r.path_id, 0u);  // keep the current path
  const PlanRecord& imp = worker->records().back();
  EXPECT_EQ(imp.verdict, ImproveVerdict::kNotShorter);
  EXPECT_EQ(imp.status, planning::PlanStatus::kOk);
  EXPECT_GT(imp.length_m, 11.0);  // round the south as well
  // The mailbox still holds the replan's path.
  ASSERT_TRUE(ch->path.fetch());
  EXPECT_EQ(ch->path.read_buffer().path_id, south);
}

// The gain needed is max(min_gain_m, min_gain_fraction * remaining). Runs are deterministic,
// so the gain found once is found again: just below it the path is taken, just above it not.
TEST_F(PlanWorkerTest, TheMarginIsProbedOnBothSides) {
  PlanWorkerOptions w;
  w.improve.min_gain_m = 0.0;
  w.improve.min_gain_fraction = 0.0;
  make(w);
  std::uint32_t south = replanned_south();
  push(2, kStart, {}, true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  (void)result();
  const PlanRecord probe = worker->records().back();
  ASSERT_EQ(probe.verdict, ImproveVerdict::kTaken);
  const double gain = probe.remaining_m - probe.length_m;
  ASSERT_GT(gain, 1.0);

  struct Case {
    double min_gain_m;
    double min_gain_fraction;
    ImproveVerdict expected;
  };
  const double frac = gain / probe.remaining_m;
  const Case cases[] = {
      {gain - 0.01, 0.0, ImproveVerdict::kTaken},
      {gain + 0.01, 0.0, ImproveVerdict::kNotShorter},
      {0.0, frac - 0.001, ImproveVerdict::kTaken},
      {0.0, frac + 0.001, ImproveVerdict::kNotShorter},
      {gain + 0.01, frac - 0.001, ImproveVerdict::kNotShorter},  // the larger one counts
  };
  for (const Case& c : cases) {
    w.improve.min_gain_m = c.min_gain_m;
    w.improve.min_gain_fraction = c.min_gain_fraction;
    make(w);
    south = replanned_south();
    push(2, kStart, {}, true, true, south);
    ASSERT_EQ(worker->run_pending(), 1);
    const auto r = result();
    const PlanRecord& imp = worker->records().back();
    EXPECT_EQ(imp.verdict, c.expected) << c.min_gain_m << " m, " << c.min_gain_fraction;
    EXPECT_EQ(r.path_id != 0, c.expected == ImproveVerdict::kTaken);
    EXPECT_DOUBLE_EQ(imp.length_m, probe.length_m);
    EXPECT_DOUBLE_EQ(imp.remaining_m, probe.remaining_m);
  }
}

TEST_F(PlanWorkerTest, TheRemainingLengthIsMeasuredFromTheRobot) {
  make();
  const std::uint32_t south = replanned_south();
  const PlanRecord replan = worker->records().back();
  // Half-way along the south way, on it: what is left is shorter, and a way back north is
  // not clearly shorter than going on.
  const Point2D mid = replan.path[replan.path.size() / 2];
  push(2, Pose2D{mid.x_m, mid.y_m, 0.0}, {}, true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  const PlanRecord& imp = worker->records().back();
  EXPECT_LT(imp.remaining_m, replan.length_m - 3.0);
  EXPECT_EQ(result().path_id == 0, imp.verdict != ImproveVerdict::kTaken);
  if (imp.verdict == ImproveVerdict::kTaken) {
    EXPECT_LE(imp.length_m, imp.remaining_m - 0.5);
  }
}

TEST_F(PlanWorkerTest, DeferredWhileANewObstacleIsNextToTheRobot) {
  make();  // defer_radius_m 0.8
  const std::uint32_t south = replanned_south();
  // A person 0.7 m from the robot (free space on the static map): not now.
  push(2, kStart, {{1.7, 4.5}}, true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_EQ(result().path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kDeferred);
  EXPECT_EQ(worker->records().back().iterations, 0);
  // 0.9 m away: the improvement goes ahead (and the north way is still free).
  push(3, kStart, {{1.0, 3.6}}, true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_NE(result().path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kTaken);
}

TEST_F(PlanWorkerTest, StaticObstaclesNearTheRobotDoNotDefer) {
  make();
  const std::uint32_t south = replanned_south();
  // The costmap also marks the walls: points on the north wall, 0.4 m from a robot that
  // stands close to it, are not a person.
  push(2, Pose2D{1.0, 5.55, 0.0}, {{1.0, 5.97}, {0.7, 5.97}, {1.3, 5.97}}, true, true, south);
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_NE(worker->records().back().verdict, ImproveVerdict::kDeferred);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kTaken);
  EXPECT_NE(result().path_id, 0u);
}

TEST_F(PlanWorkerTest, OnlyThePathItHandedOutIsImproved) {
  make();
  const std::uint32_t south = replanned_south();
  push(2, kStart, {}, true, true, south + 5);
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_EQ(result().path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kStalePath);
  push(3, kStart, {}, true, true, 0);
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_EQ(result().path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kStalePath);
}

TEST_F(PlanWorkerTest, AQueuedRequestPreemptsTheImprovement) {
  make();
  const std::uint32_t south = replanned_south();
  push(2, kStart, {}, true, true, south);
  push(3, kStart, north_gap_closed(), true);  // the band blocked again: a replan
  ASSERT_TRUE(worker->poll());
  const auto r2 = result();
  EXPECT_EQ(r2.request_id, 2u);
  EXPECT_EQ(r2.path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kPreempted);
  EXPECT_EQ(worker->records().back().iterations, 0);  // not searched at all
  ASSERT_TRUE(worker->poll());
  const auto r3 = result();
  EXPECT_EQ(r3.request_id, 3u);
  EXPECT_EQ(r3.status, navigator::PlanStatus::kOk);
  EXPECT_NE(r3.path_id, 0u);
  EXPECT_TRUE(worker->records().back().replan);
}

// In real time the worker runs on its own thread: a replan pushed while an improvement
// searches cancels it (Channels::plan_preempt) and is answered at once. The improvement is
// made endless here (every refinement round runs, a 60 s budget), so only the preemption can
// end it within the test's limits.
TEST_F(PlanWorkerTest, AReplanCancelsAnImprovementMidSearch) {
  opt.planner.refine_rounds = 1'000'000;
  opt.planner.refine_target_ratio = 0.0;
  opt.termination = planning::Termination::time(std::chrono::seconds(60));
  make();
  // A path to improve that needs no search (the straight line is free: no refinement either);
  // the replan below goes to the same goal, so it does not refine: fast.
  push(1, Pose2D{7.0, 3.0, 0.0}, {}, false);
  ASSERT_EQ(worker->run_pending(), 1);
  const std::uint32_t current = result().path_id;
  ASSERT_NE(current, 0u);
  std::atomic<bool> stop{false};
  std::thread plan_thread([&] {
    while (!stop.load(std::memory_order_acquire)) {
      if (!worker->poll()) std::this_thread::sleep_for(std::chrono::microseconds(200));
    }
  });
  push(2, kStart, {}, true, true, current);
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::seconds(10);
  while (ch->plan_requests.size_approx() > 0 && std::chrono::steady_clock::now() < deadline) {
    std::this_thread::sleep_for(std::chrono::microseconds(100));
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));  // well into the search
  const auto t0 = std::chrono::steady_clock::now();
  push(3, kStart, north_gap_closed(), true);
  ch->plan_preempt.store(true, std::memory_order_release);  // as the control loop does
  std::vector<navigator::PlanResult> results;
  while (results.size() < 2 && std::chrono::steady_clock::now() < t0 + std::chrono::seconds(20)) {
    navigator::PlanResult r;
    if (ch->plan_results.try_pop(r)) {
      results.push_back(r);
    } else {
      std::this_thread::sleep_for(std::chrono::microseconds(100));
    }
  }
  const double waited_s =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  stop.store(true, std::memory_order_release);
  plan_thread.join();
  ASSERT_EQ(results.size(), 2u);
  EXPECT_LT(waited_s, 10.0);  // not the improvement's 60 s
  EXPECT_EQ(results[0].request_id, 2u);
  EXPECT_EQ(results[0].path_id, 0u);
  EXPECT_EQ(results[1].request_id, 3u);
  EXPECT_EQ(results[1].status, navigator::PlanStatus::kOk);
  EXPECT_NE(results[1].path_id, 0u);
  const auto& recs = worker->records();
  ASSERT_EQ(recs.size(), 3u);
  EXPECT_EQ(recs[1].verdict, ImproveVerdict::kPreempted);
  EXPECT_GT(recs[1].iterations, 0);  // it was searching (refining) when the replan came
  EXPECT_TRUE(recs[2].replan);
  // The mailbox holds the replan's path: the cancelled improvement handed nothing out.
  ASSERT_TRUE(ch->path.fetch());
  EXPECT_EQ(ch->path.read_buffer().path_id, results[1].path_id);
}

TEST_F(PlanWorkerTest, TheSameRequestsGiveTheSameRecords) {
  auto run = [&] {
    make();
    const std::uint32_t south = replanned_south();
    push(2, kStart, north_gap_closed(), true, true, south);
    push(3, Pose2D{1.5, 4.3, -0.5}, {}, true, true, south);
    EXPECT_EQ(worker->run_pending(), 2);
    std::uint32_t taken = 0;
    for (int k = 0; k < 2; ++k) taken = std::max(taken, result().path_id);
    // After a taken improvement the next replan starts from the new path.
    push(4, Pose2D{2.0, 4.6, 0.0}, {{7.0, 5.0}}, true);
    EXPECT_EQ(worker->run_pending(), 1);
    (void)result();
    return std::make_pair(taken, worker->records());
  };
  const auto [taken_a, a] = run();
  const auto [taken_b, b] = run();
  EXPECT_EQ(taken_a, taken_b);
  EXPECT_NE(taken_a, 0u);
  ASSERT_EQ(a.size(), b.size());
  for (std::size_t i = 0; i < a.size(); ++i) {
    EXPECT_EQ(a[i].verdict, b[i].verdict) << i;
    EXPECT_EQ(a[i].iterations, b[i].iterations) << i;
    EXPECT_EQ(a[i].path_id, b[i].path_id) << i;
    EXPECT_DOUBLE_EQ(a[i].length_m, b[i].length_m) << i;
    ASSERT_EQ(a[i].path.size(), b[i].path.size()) << i;
    for (std::size_t k = 0; k < a[i].path.size(); ++k) {
      EXPECT_EQ(a[i].path[k].x_m, b[i].path[k].x_m);
      EXPECT_EQ(a[i].path[k].y_m, b[i].path[k].y_m);
    }
  }
}

TEST(PlanWorkerOptions, TheConfigSetsTheImproveMargins) {
  service::Config c;
  EXPECT_DOUBLE_EQ(plan_worker_options(c).improve.min_gain_m, ImproveOptions{}.min_gain_m);
  c.navigator.improve_min_gain_m = 1.25;
  c.navigator.improve_min_gain_fraction = 0.2;
  c.navigator.improve_defer_radius_m = 0.0;
  const PlanWorkerOptions w = plan_worker_options(c);
  EXPECT_DOUBLE_EQ(w.improve.min_gain_m, 1.25);
  EXPECT_DOUBLE_EQ(w.improve.min_gain_fraction, 0.2);
  EXPECT_DOUBLE_EQ(w.improve.defer_radius_m, 0.0);
}

TEST_F(PlanWorkerTest, BadImproveOptionsAreRejected) {
  for (int k = 0; k < 4; ++k) {
    PlanWorkerOptions w;
    if (k == 0) w.improve.min_gain_m = -0.1;
    if (k == 1) w.improve.min_gain_fraction = 1.0;
    if (k == 2) w.improve.defer_radius_m = std::nan("");
    if (k == 3) w.improve.min_gain_fraction = -0.01;
    Channels c{ChannelOptions{}};
    auto wo = PlanWorker::create(opt, grid, c, w);
    EXPECT_FALSE(wo.ok()) << k;
  }
}

// ---- rerouting round a walker (PlanRequest::reroute) ------------------------------------------

class RerouteTest : public PlanWorkerTest {
 protected:
  /// The first plan: the short way, north of the block (about 8.1 m). Its path id.
  std::uint32_t planned_north() {
    push(1, kStart, {}, false);
    EXPECT_EQ(worker->run_pending(), 1);
    const auto r = result();
    EXPECT_EQ(r.status, navigator::PlanStatus::kOk);
    EXPECT_LT(worker->records().back().length_m, 9.0);
    return r.path_id;
  }
  /// A reroute of path `current` with these movers (the robot at kStart, at `speed_mps`).
  void push_reroute(std::uint32_t id, std::uint32_t current,
                    const std::vector<planning::MovingObstacle>& movers, double speed_mps = 0.8) {
    auto msg = request(id, kStart, {}, true, true, current);
    msg->request.reroute = true;
    msg->mover_count = static_cast<std::uint32_t>(movers.size());
    for (std::size_t i = 0; i < movers.size(); ++i) msg->movers[i] = movers[i];
    msg->robot_speed_mps = speed_mps;
    ASSERT_TRUE(ch->plan_requests.try_push(std::move(*msg)));
  }
};

// A walker in the north gap coming west towards the robot at 0.8 m/s: within the horizon the
// gap is its way, so the path round the south is the way round it — taken when the detour
// (about 3.7 m) is within max_detour_m, kept out of otherwise.
TEST_F(RerouteTest, TheWayRoundAWalkerIsTakenWithinTheDetourOnly) {
  const std::vector<planning::MovingObstacle> walker{{{6.5, 5.2}, {-0.8, 0.0}, 0.25}};
  for (const double detour : {3.0, 5.0}) {
    PlanWorkerOptions w;
    w.reroute.max_detour_m = detour;
    make(w);
    const std::uint32_t north = planned_north();
    push_reroute(2, north, walker);
    ASSERT_EQ(worker->run_pending(), 1);
    const auto r = result();
    const PlanRecord& rec = worker->records().back();
    EXPECT_TRUE(rec.reroute) << detour;
    EXPECT_TRUE(rec.improve) << detour;
    EXPECT_FALSE(rec.replan) << detour;
    EXPECT_GT(rec.way_points, 20u) << detour;
    EXPECT_EQ(rec.status, planning::PlanStatus::kOk) << detour;
    EXPECT_GT(rec.length_m - rec.remaining_m, 3.0) << detour;
    EXPECT_LT(rec.length_m - rec.remaining_m, 5.0) << detour;
    if (detour < 4.0) {
      EXPECT_EQ(rec.verdict, ImproveVerdict::kTooLong);
      EXPECT_EQ(r.path_id, 0u);  // keep the north way: the robot waits for the walker
    } else {
      EXPECT_EQ(rec.verdict, ImproveVerdict::kTaken);
      ASSERT_NE(r.path_id, 0u);
      ASSERT_TRUE(ch->path.fetch());
      const PathMsg& p = ch->path.read_buffer();
      double lowest = 10.0;
      for (std::uint32_t i = 0; i < p.count; ++i) lowest = std::min(lowest, p.points[i].y_m);
      EXPECT_LT(lowest, 1.0);  // round the south
    }
  }
}

// A walker whose way the path does not cross (south of the robot, walking away south), one
// too far to meet (its way is marked nowhere), and a request without movers: the current path
// stays, without a search.
TEST_F(RerouteTest, APathClearOfTheWaysStays) {
  make();
  const std::uint32_t north = planned_north();
  push_reroute(2, north, {{{1.0, 2.6}, {0.0, -0.8}, 0.25}});
  ASSERT_EQ(worker->run_pending(), 1);
  EXPECT_EQ(result().path_id, 0u);
  EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kNotBlocked);
  EXPECT_GT(worker->records().back().way_points, 0u);
  EXPECT_EQ(worker->records().back().iterations, 0);
  for (const auto& movers : {std::vector<planning::MovingObstacle>{{{7.0, 0.6}, {0.8, 0.0}, 0.25}},
                             std::vector<planning::MovingObstacle>{}}) {
    push_reroute(3, north, movers);
    ASSERT_EQ(worker->run_pending(), 1);
    EXPECT_EQ(result().path_id, 0u);
    EXPECT_EQ(worker->records().back().verdict, ImproveVerdict::kNotBlocked);
    EXPECT_EQ(worker->records().back().way_points, 0u);
  }
}

TEST_F(RerouteTest, BadWayOptionsAreRejected) {
  PlanWorkerOptions w;
  w.reroute.way.horizon_s = 0.0;
  ch = std::make_unique<Channels>(ChannelOptions{});
  const auto r = PlanWorker::create(opt, grid, *ch, w);
  ASSERT_FALSE(r.ok());
  EXPECT_NE(r.error().find("horizon_s"), std::string::npos) << r.error();
}

}  // namespace
}  // namespace incline::core::controller
