#include "core/navigator/navigator.h"

#include <cmath>
#include <limits>
#include <memory>
#include <numbers>
#include <ostream>
#include <random>

#include <gtest/gtest.h>

#include "rt/alloc_guard.h"

namespace incline::core::navigator {

// Readable failure messages.
void PrintTo(MissionState s, std::ostream* os) {
  *os << to_string(s);
}
void PrintTo(Reason r, std::ostream* os) {
  *os << to_string(r);
}
void PrintTo(LocalCommand c, std::ostream* os) {
  *os << to_string(c);
}

namespace {

constexpr std::int64_t kMs = 1'000'000;
constexpr std::int64_t kCycle = 10 * kMs;

class NavTest : public ::testing::Test {
 protected:
  void SetUp() override {
    in.localization.var_x_m2 = 0.05 * 0.05;
    in.localization.var_y_m2 = 0.05 * 0.05;
    in.localization.var_yaw_rad2 = 0.05 * 0.05;
    in.localization.pose = {1.0, 1.0, 0.0};
    make();
  }
  void make() { nav = std::make_unique<Navigator>(opt); }

  /// Advances time by `dt_ns` and runs one cycle; the plan result (if any) is consumed.
  NavigatorOutput step(std::int64_t dt_ns = kCycle) {
    now += dt_ns;
    in.now_ns = now;
    if (fresh_localization) in.localization.stamp_ns = now;
    const NavigatorOutput out = nav->step(in);
    in.has_plan_result = false;
    if (out.has_plan_request) last_request = out.plan_request;
    return out;
  }
  void answer(PlanStatus status, std::uint32_t path_id = 7) {
    in.has_plan_result = true;
    in.plan_result = PlanResult{last_request.id, status, path_id};
  }
  void set_std(double xy_m, double yaw_rad) {
    in.localization.var_x_m2 = xy_m * xy_m;
    in.localization.var_y_m2 = xy_m * xy_m;
    in.localization.var_yaw_rad2 = yaw_rad * yaw_rad;
  }
  static Goal goal_at(double x, double y, double yaw = 0.0) {
    Goal g;
    g.pose = {x, y, yaw};
    return g;
  }
  /// Goal added, localized, plan answered ok: following path `path_id`.
  void start_following(std::uint32_t path_id = 7, Goal g = goal_at(5.0, 1.0)) {
    ASSERT_EQ(nav->add_goal(g), AddGoalStatus::kAccepted);
    const auto o = step();
    ASSERT_TRUE(o.has_plan_request);
    answer(PlanStatus::kOk, path_id);
    const auto f = step();
    ASSERT_EQ(nav->state(), MissionState::kFollowing);
    ASSERT_EQ(f.command, LocalCommand::kFollow);
    in.local = {LocalStatus::kFollowing, path_id};
  }
  void wait(std::int64_t dt_ns) {
    for (std::int64_t t = 0; t < dt_ns; t += kCycle) step();
  }

  NavigatorOptions opt;
  std::unique_ptr<Navigator> nav;
  std::int64_t now = 1000 * kMs;
  NavigatorInput in;
  PlanRequest last_request;
  bool fresh_localization = true;
};

TEST_F(NavTest, IdleCommandsStopAndIgnoresStrayResults) {
  answer(PlanStatus::kOk);
  const auto o = step();
  EXPECT_EQ(o.command, LocalCommand::kStop);
  EXPECT_FALSE(o.has_plan_request);
  EXPECT_EQ(nav->state(), MissionState::kIdle);
  EXPECT_EQ(nav->status().stale_results, 1u);
}

TEST_F(NavTest, RejectsInvalidGoals) {
  Goal g = goal_at(1.0, 2.0);
  g.pose.x_m = std::numeric_limits<double>::quiet_NaN();
  EXPECT_EQ(nav->add_goal(g), AddGoalStatus::kInvalid);
  g = goal_at(1.0, 2.0);
  g.tolerance_xy_m = 0.0;
  EXPECT_EQ(nav->add_goal(g), AddGoalStatus::kInvalid);
  g = goal_at(1.0, 2.0);
  g.tolerance_yaw_rad = -0.1;
  EXPECT_EQ(nav->add_goal(g), AddGoalStatus::kInvalid);
  g = goal_at(1.0, 2.0);
  g.time_limit_s = -1.0;
  EXPECT_EQ(nav->add_goal(g), AddGoalStatus::kInvalid);
  g.time_limit_s = std::numeric_limits<double>::infinity();
  EXPECT_EQ(nav->add_goal(g), AddGoalStatus::kInvalid);
  EXPECT_EQ(nav->state(), MissionState::kIdle);
}

TEST_F(NavTest, QueueHoldsCapacityGoalsBehindTheActiveOne) {
  opt.goal_queue_capacity = 2;
  make();
  EXPECT_EQ(nav->add_goal(goal_at(1, 1)), AddGoalStatus::kAccepted);  // active
  EXPECT_EQ(nav->add_goal(goal_at(2, 2)), AddGoalStatus::kAccepted);
  EXPECT_EQ(nav->add_goal(goal_at(3, 3)), AddGoalStatus::kAccepted);
  EXPECT_EQ(nav->add_goal(goal_at(4, 4)), AddGoalStatus::kQueueFull);
  EXPECT_EQ(nav->status().goals_pending, 2u);
}

TEST_F(NavTest, GoalStartsLocalizingThenPlansWithAStaticRequest) {
  ASSERT_EQ(nav->add_goal(goal_at(5.0, 2.0, 4.0)), AddGoalStatus::kAccepted);
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kPlanning);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_NE(o.plan_request.id, 0u);
  EXPECT_FALSE(o.plan_request.use_local_obstacles);
  EXPECT_EQ(o.plan_request.start, in.localization.pose);
  EXPECT_DOUBLE_EQ(o.plan_request.goal.x_m, 5.0);
  EXPECT_NEAR(o.plan_request.goal.yaw_rad, 4.0 - 2.0 * std::numbers::pi, 1e-12);  // normalized
  EXPECT_DOUBLE_EQ(o.plan_request.goal_tolerance_xy_m, 0.15);
  EXPECT_EQ(o.plan_request.stamp_ns, now);
  EXPECT_EQ(o.command, LocalCommand::kStop);
  EXPECT_EQ(nav->status().plan_requests, 1u);
}

TEST_F(NavTest, LocalizedThresholdIsInclusive) {
  set_std(0.15, 0.05);
  nav->add_goal(goal_at(5, 1));
  step();
  EXPECT_EQ(nav->state(), MissionState::kPlanning);

  make();
  set_std(0.1501, 0.05);
  nav->add_goal(goal_at(5, 1));
  step();
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);

  make();
  set_std(0.05, 0.1501);
  nav->add_goal(goal_at(5, 1));
  step();
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);
}

TEST_F(NavTest, LocalizingRotatesOrStopsByOption) {
  set_std(0.3, 0.3);
  nav->add_goal(goal_at(5, 1));
  auto o = step();
  EXPECT_EQ(o.command, LocalCommand::kRotate);
  EXPECT_DOUBLE_EQ(o.rotate_yaw_rate_radps, opt.recovery_yaw_rate_radps);

  opt.rotate_while_localizing = false;
  make();
  nav->add_goal(goal_at(5, 1));
  o = step();
  EXPECT_EQ(o.command, LocalCommand::kStop);
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);
}

TEST_F(NavTest, LocalizingTimesOutOnBothSidesOfTheLimit) {
  opt.localize_timeout_s = 1.0;
  make();
  set_std(0.3, 0.3);
  nav->add_goal(goal_at(5, 1));
  step();  // the state's clock starts here
  wait(1000 * kMs - kCycle);
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kLocalizationLost);
  EXPECT_TRUE(o.goal_finished);
  EXPECT_FALSE(o.goal_reached);
}

TEST_F(NavTest, PlanOkStartsFollowing) {
  nav->add_goal(goal_at(5, 1));
  step();
  answer(PlanStatus::kOk, 42);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  EXPECT_EQ(o.command, LocalCommand::kFollow);
  EXPECT_EQ(o.path_id, 42u);
  EXPECT_EQ(nav->status().path_id, 42u);
  EXPECT_DOUBLE_EQ(o.goal.pose.x_m, 5.0);
}

TEST_F(NavTest, UnreachableGoalFailsWithNoPathAtOnce) {
  nav->add_goal(goal_at(11, 8));
  nav->add_goal(goal_at(2, 2));
  step();
  answer(PlanStatus::kUnreachable);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kNoPath);
  EXPECT_TRUE(o.goal_finished);
  EXPECT_EQ(o.finished_goal_index, 0u);
  EXPECT_EQ(o.command, LocalCommand::kStop);
  EXPECT_EQ(nav->status().goals_pending, 0u);  // the rest of the mission is dropped
  EXPECT_EQ(nav->status().plan_requests, 1u);  // no retry
}

TEST_F(NavTest, InvalidGoalFailsAtOnce) {
  nav->add_goal(goal_at(11, 8));
  step();
  answer(PlanStatus::kInvalidGoal);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kInvalidGoal);
}

TEST_F(NavTest, InvalidStartIsRetriedAfterTheIntervalThenFails) {
  opt.max_plan_attempts = 2;
  opt.retry_interval_s = 0.1;
  make();
  nav->add_goal(goal_at(5, 1));
  step();
  const auto first = last_request.id;
  answer(PlanStatus::kInvalidStart);
  auto o = step();
  EXPECT_FALSE(o.has_plan_request);
  EXPECT_EQ(nav->state(), MissionState::kPlanning);
  o = step(100 * kMs - kMs);  // just before the retry time
  EXPECT_FALSE(o.has_plan_request);
  o = step(kMs);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_GT(o.plan_request.id, first);
  answer(PlanStatus::kInvalidStart);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kInvalidStart);
}

TEST_F(NavTest, PlannerTimeoutIsRetriedThenFails) {
  opt.max_plan_attempts = 2;
  opt.retry_interval_s = 0.0;
  make();
  nav->add_goal(goal_at(5, 1));
  step();
  answer(PlanStatus::kTimeout);
  const auto o = step();
  EXPECT_TRUE(o.has_plan_request);  // zero interval: at once
  answer(PlanStatus::kTimeout);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kPlannerTimeout);
}

TEST_F(NavTest, UnansweredRequestIsResentAfterTheResultTimeout) {
  opt.plan_result_timeout_s = 0.5;
  opt.max_plan_attempts = 2;
  make();
  nav->add_goal(goal_at(5, 1));
  step();
  const PlanRequest first = last_request;
  auto o = step(500 * kMs - kMs);
  EXPECT_FALSE(o.has_plan_request);
  o = step(kMs);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_NE(o.plan_request.id, first.id);
  // The late answer to the first request is stale and ignored.
  in.has_plan_result = true;
  in.plan_result = {first.id, PlanStatus::kOk, 3};
  step();
  EXPECT_EQ(nav->state(), MissionState::kPlanning);
  EXPECT_EQ(nav->status().stale_results, 1u);
  step(500 * kMs);
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kPlannerTimeout);
}

TEST_F(NavTest, GoalReachedWithinToleranceEndsTheMission) {
  Goal g = goal_at(5.0, 1.0, 0.0);
  g.tolerance_xy_m = 0.25;  // binary-exact, so "exactly on the tolerance" is exact
  g.tolerance_yaw_rad = 0.25;
  start_following(7, g);
  in.localization.pose = {5.0 + 0.25, 1.0, 0.25};  // exactly on both tolerances
  in.local = {LocalStatus::kGoalReached, 7};
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kReached);
  EXPECT_TRUE(o.goal_finished);
  EXPECT_TRUE(o.goal_reached);
  EXPECT_EQ(o.command, LocalCommand::kStop);
  EXPECT_EQ(nav->status().goals_reached, 1u);
  EXPECT_FALSE(nav->status().has_goal);
}

TEST_F(NavTest, GoalReachedJustOutsideToleranceReplans) {
  start_following(7, goal_at(5.0, 1.0, 0.0));
  in.localization.pose = {5.0 + 0.151, 1.0, 0.0};
  in.local = {LocalStatus::kGoalReached, 7};
  auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_EQ(nav->reason(), Reason::kGoalMissed);
  EXPECT_FALSE(o.goal_finished);

  make();
  start_following(7, goal_at(5.0, 1.0, 0.0));
  in.localization.pose = {5.0, 1.0, 0.301};
  in.local = {LocalStatus::kGoalReached, 7};
  step();
  EXPECT_EQ(nav->reason(), Reason::kGoalMissed);
}

TEST_F(NavTest, GoalsAreVisitedInOrder) {
  nav->add_goal(goal_at(5, 1));
  nav->add_goal(goal_at(6, 2));
  step();
  answer(PlanStatus::kOk, 1);
  step();
  in.localization.pose = {5, 1, 0};
  in.local = {LocalStatus::kGoalReached, 1};
  const auto o = step();
  EXPECT_TRUE(o.goal_reached);
  EXPECT_EQ(o.finished_goal_index, 0u);
  EXPECT_EQ(nav->state(), MissionState::kPlanning);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_DOUBLE_EQ(o.plan_request.goal.x_m, 6.0);
  EXPECT_FALSE(o.plan_request.use_local_obstacles);
  EXPECT_EQ(nav->status().goal_index, 1u);
  EXPECT_EQ(nav->status().goals_pending, 0u);
  answer(PlanStatus::kOk, 2);
  step();
  in.localization.pose = {6, 2, 0};
  in.local = {LocalStatus::kGoalReached, 2};
  const auto last = step();
  EXPECT_EQ(last.finished_goal_index, 1u);
  EXPECT_EQ(nav->state(), MissionState::kReached);
  EXPECT_EQ(nav->status().goals_reached, 2u);
}

TEST_F(NavTest, ReportAboutAnOlderPathIsIgnored) {
  start_following(7);
  in.local = {LocalStatus::kBlocked, 6};
  step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  in.local = {LocalStatus::kBlocked, 0};  // 0: taken as the current path
  step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
}

TEST_F(NavTest, BlockedBandAsksForAReplanWithTheLocalObstacles) {
  opt.min_replan_interval_s = 0.0;
  make();
  start_following(7);
  in.localization.pose = {2.0, 1.5, 0.2};
  in.local = {LocalStatus::kBlocked, 7};
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_EQ(nav->reason(), Reason::kBlocked);
  EXPECT_EQ(o.command, LocalCommand::kStop);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_TRUE(o.plan_request.use_local_obstacles);
  EXPECT_EQ(o.plan_request.start, in.localization.pose);
  EXPECT_EQ(nav->status().replans, 1u);
  answer(PlanStatus::kOk, 8);
  const auto f = step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  EXPECT_EQ(f.path_id, 8u);
}

TEST_F(NavTest, BlockedMustLastTheHoldTime) {
  opt.blocked_replan_after_s = 0.3;
  make();
  start_following(7);
  in.local = {LocalStatus::kBlocked, 7};
  step();
  wait(300 * kMs - kCycle);  // blocked for 0.29 s
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  in.local = {LocalStatus::kFollowing, 7};  // cleared: the timer restarts
  step();
  in.local = {LocalStatus::kBlocked, 7};
  step();
  wait(300 * kMs - kCycle);
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  step();  // 0.30 s
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
}

TEST_F(NavTest, BandBrokenAndPathOffMapReplan) {
  start_following(7);
  in.local = {LocalStatus::kBandBroken, 7};
  step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_EQ(nav->reason(), Reason::kBandBroken);

  make();
  start_following(7);
  in.path_invalidated = true;
  step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_EQ(nav->reason(), Reason::kPathOffMap);
}

TEST_F(NavTest, ReplanRequestsRespectTheMinimumInterval) {
  opt.min_replan_interval_s = 0.5;
  make();
  start_following(7);  // the first request was sent 10 ms ago
  in.local = {LocalStatus::kBlocked, 7};
  auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_FALSE(o.has_plan_request);
  // First request at t0; now t0 + 20 ms. The next may go at t0 + 500 ms.
  o = step(480 * kMs - kMs);
  EXPECT_FALSE(o.has_plan_request);
  o = step(kMs);
  EXPECT_TRUE(o.has_plan_request);
  EXPECT_TRUE(o.plan_request.use_local_obstacles);
}

TEST_F(NavTest, FailedReplansAreRetriedUntilTheBlockedTimeout) {
  opt.min_replan_interval_s = 0.0;
  opt.retry_interval_s = 0.2;
  opt.blocked_timeout_s = 1.0;
  make();
  start_following(7);
  in.local = {LocalStatus::kBlocked, 7};
  step();  // replanning since now
  const std::int64_t since = now;
  answer(PlanStatus::kUnreachable);  // a person in the only passage
  auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_FALSE(o.has_plan_request);
  o = step(200 * kMs - kMs);
  EXPECT_FALSE(o.has_plan_request);
  o = step(kMs);
  EXPECT_TRUE(o.has_plan_request);
  answer(PlanStatus::kInvalidGoal);
  step();
  while (now + kCycle < since + 1000 * kMs) step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kBlocked);
}

TEST_F(NavTest, UnansweredReplanIsResent) {
  opt.min_replan_interval_s = 0.0;
  opt.plan_result_timeout_s = 0.2;
  make();
  start_following(7);
  in.local = {LocalStatus::kBlocked, 7};
  step();
  const auto id = last_request.id;
  auto o = step(200 * kMs - kMs);
  EXPECT_FALSE(o.has_plan_request);
  o = step(kMs);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_NE(o.plan_request.id, id);
}

TEST_F(NavTest, TooManyReplansFailTheGoal) {
  opt.min_replan_interval_s = 0.0;
  opt.max_replans_per_goal = 2;
  make();
  start_following(7);
  for (std::uint32_t i = 0; i < 2; ++i) {
    in.local = {LocalStatus::kBlocked, 0};
    step();
    ASSERT_EQ(nav->state(), MissionState::kReplanning);
    answer(PlanStatus::kOk, 10 + i);
    step();
    ASSERT_EQ(nav->state(), MissionState::kFollowing);
  }
  in.local = {LocalStatus::kBlocked, 0};
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kBlocked);
}

TEST_F(NavTest, LocalizationLossMustLastBeforeRecovery) {
  opt.lost_after_s = 0.5;
  make();
  start_following(7);
  set_std(0.51, 0.05);  // just above the lost threshold
  step();
  wait(500 * kMs - kCycle);
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
  EXPECT_EQ(nav->reason(), Reason::kLocalizationLost);
  EXPECT_EQ(o.command, LocalCommand::kRotate);
  EXPECT_DOUBLE_EQ(o.rotate_yaw_rate_radps, opt.recovery_yaw_rate_radps);
  EXPECT_EQ(nav->status().recoveries, 1u);
}

TEST_F(NavTest, UncertainButNotLostKeepsFollowing) {
  opt.lost_after_s = 0.0;
  make();
  start_following(7);
  set_std(0.5, 0.5);  // exactly on the lost thresholds: not lost
  step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  set_std(0.05, 0.501);
  step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
}

TEST_F(NavTest, FilterVerdictAndStaleEstimateCountAsLost) {
  opt.lost_after_s = 0.0;
  make();
  start_following(7);
  in.localization.health = LocalizationHealth::kLost;
  step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);

  opt.localization_stale_s = 0.2;
  make();
  in.localization.health = LocalizationHealth::kOk;
  start_following(7);
  fresh_localization = false;
  const std::int64_t stamp = in.localization.stamp_ns;
  while (now + kCycle <= stamp + 200 * kMs) step();  // age exactly 0.2 s: still fresh
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  step(kMs);
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
}

TEST_F(NavTest, RecoveryEndsInAReplanFromTheNewPose) {
  opt.lost_after_s = 0.0;
  opt.min_replan_interval_s = 0.0;
  make();
  start_following(7);
  set_std(1.0, 1.0);
  step();
  ASSERT_EQ(nav->state(), MissionState::kRecovering);
  set_std(0.3, 0.3);  // between the thresholds: not yet localized
  auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
  EXPECT_EQ(o.command, LocalCommand::kRotate);
  set_std(0.1, 0.1);
  in.localization.pose = {3.0, 2.0, 1.0};
  o = step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_EQ(nav->reason(), Reason::kLocalizationLost);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_EQ(o.plan_request.start, in.localization.pose);
}

TEST_F(NavTest, LargeSummedCorrectionMeansRelocalizedOnBothSidesOfTheLimit) {
  // A kidnap the filter catches by itself: the estimate jumps over a few updates. The sum of
  // the corrections (exponential forgetting) above relocalized_xy_m means the path was planned
  // from a wrong pose: recover, then replan from the new one.
  opt.relocalized_xy_m = 0.35;
  opt.correction_window_s = 2.0;
  opt.min_replan_interval_s = 0.0;
  make();
  start_following(7);
  in.localization.correction_xy_m = 0.17;
  step();
  in.localization.correction_xy_m = 0.17;  // 0.34 (less a little forgetting): below
  step();
  in.localization.correction_xy_m = 0.0;
  step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  in.localization.correction_xy_m = 0.02;  // now above the limit
  step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
  EXPECT_EQ(nav->reason(), Reason::kLocalizationLost);
  EXPECT_EQ(nav->status().recoveries, 1u);
  in.localization.correction_xy_m = 0.0;
  in.localization.pose = {2.0, 1.5, 0.3};
  const auto o = step();  // well localized at the new pose: replan from it
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_EQ(o.plan_request.start, in.localization.pose);
}

TEST_F(NavTest, YawCorrectionsAndForgetting) {
  opt.relocalized_yaw_rad = 0.25;
  opt.correction_window_s = 1.0;
  make();
  start_following(7);
  // Tracking corrections spread out in time are forgotten: 0.2 rad every 2 s never adds up.
  for (int k = 0; k < 5; ++k) {
    in.localization.correction_yaw_rad = -0.2;
    step();
    in.localization.correction_yaw_rad = 0.0;
    wait(2000 * kMs);
    EXPECT_EQ(nav->state(), MissionState::kFollowing) << k;
  }
  // Two in quick succession (either sign counts) do.
  in.localization.correction_yaw_rad = -0.2;
  step();
  in.localization.correction_yaw_rad = 0.1;
  step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
}

TEST_F(NavTest, CorrectionsWhileLocalizingDoNotCount) {
  opt.relocalized_xy_m = 0.35;
  make();
  ASSERT_EQ(nav->add_goal(goal_at(5.0, 1.0)), AddGoalStatus::kAccepted);
  set_std(0.3, 0.3);  // converging
  in.localization.correction_xy_m = 1.0;
  step();
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);
  in.localization.correction_xy_m = 0.0;
  set_std(0.05, 0.05);
  step();
  ASSERT_EQ(nav->state(), MissionState::kPlanning);
  answer(PlanStatus::kOk, 7);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
}

TEST_F(NavTest, RelocalizationOptionsAreChecked) {
  NavigatorOptions o;
  EXPECT_EQ(check_options(o), nullptr);
  o.correction_window_s = 0.0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.relocalized_xy_m = 0.0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.relocalized_yaw_rad = -1.0;
  EXPECT_NE(check_options(o), nullptr);
}

TEST_F(NavTest, RecoveryGivesUpAfterItsTimeout) {
  opt.lost_after_s = 0.0;
  opt.recovery_timeout_s = 1.0;
  make();
  start_following(7);
  set_std(1.0, 1.0);
  step();
  wait(1000 * kMs - kCycle);
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kLocalizationLost);
}

TEST_F(NavTest, RecoveriesPerGoalAreBounded) {
  opt.lost_after_s = 0.0;
  opt.min_replan_interval_s = 0.0;
  opt.max_recoveries_per_goal = 1;
  make();
  start_following(7);
  set_std(1.0, 1.0);
  step();
  ASSERT_EQ(nav->state(), MissionState::kRecovering);
  set_std(0.05, 0.05);
  step();
  answer(PlanStatus::kOk, 9);
  step();
  ASSERT_EQ(nav->state(), MissionState::kFollowing);
  set_std(1.0, 1.0);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kLocalizationLost);
}

TEST_F(NavTest, ResultsArrivingDuringRecoveryAreIgnored) {
  opt.lost_after_s = 0.0;
  make();
  start_following(7);
  in.local = {LocalStatus::kBlocked, 7};
  opt.min_replan_interval_s = 0.0;
  step();  // replanning (request may wait for the interval)
  set_std(1.0, 1.0);
  step();
  ASSERT_EQ(nav->state(), MissionState::kRecovering);
  answer(PlanStatus::kOk, 99);
  step();
  EXPECT_EQ(nav->state(), MissionState::kRecovering);
}

TEST_F(NavTest, GoalTimeLimitOnBothSides) {
  Goal g = goal_at(5, 1);
  g.time_limit_s = 2.0;
  nav->add_goal(g);
  step();  // the goal's clock starts
  answer(PlanStatus::kOk);
  step();
  in.local = {LocalStatus::kFollowing, 7};
  wait(2000 * kMs - 2 * kCycle);
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kTimeout);
  EXPECT_TRUE(o.goal_finished);
}

TEST_F(NavTest, DefaultTimeLimitAppliesAndRestartsPerGoal) {
  opt.default_goal_time_limit_s = 1.0;
  make();
  nav->add_goal(goal_at(5, 1));
  nav->add_goal(goal_at(6, 1));
  step();
  answer(PlanStatus::kOk, 1);
  step();
  wait(500 * kMs);
  in.localization.pose = {5, 1, 0};
  in.local = {LocalStatus::kGoalReached, 1};
  step();  // goal 2 starts now, 0.52 s into the mission
  ASSERT_EQ(nav->state(), MissionState::kPlanning);
  in.local = {LocalStatus::kIdle, 0};
  answer(PlanStatus::kOk, 2);
  step();
  in.local = {LocalStatus::kFollowing, 2};
  wait(1000 * kMs - 2 * kCycle);  // 1.5 s into the mission, 0.99 s into goal 2
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kTimeout);
}

TEST_F(NavTest, SafetyStopHeldTooLongFailsWithFault) {
  opt.fault_timeout_s = 1.0;
  make();
  start_following(7);
  in.safety_stopped = true;
  step();
  wait(1000 * kMs - kCycle);
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  in.safety_stopped = false;  // cleared: the timer restarts
  step();
  in.safety_stopped = true;
  step();
  wait(1000 * kMs - kCycle);
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  step();
  EXPECT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->reason(), Reason::kFault);
}

TEST_F(NavTest, CancelStopsClearsAndIgnoresLateResults) {
  nav->add_goal(goal_at(5, 1));
  nav->add_goal(goal_at(6, 1));
  step();
  nav->cancel(now);
  EXPECT_EQ(nav->state(), MissionState::kIdle);
  EXPECT_EQ(nav->reason(), Reason::kCancelled);
  EXPECT_EQ(nav->status().goals_pending, 0u);
  EXPECT_FALSE(nav->status().has_goal);
  answer(PlanStatus::kOk);
  const auto o = step();
  EXPECT_EQ(o.command, LocalCommand::kStop);
  EXPECT_EQ(nav->state(), MissionState::kIdle);
  EXPECT_EQ(nav->status().stale_results, 1u);
}

TEST_F(NavTest, NewGoalAfterAnEndStartsANewMission) {
  nav->add_goal(goal_at(11, 8));
  step();
  answer(PlanStatus::kUnreachable);
  step();
  ASSERT_EQ(nav->state(), MissionState::kFailed);
  EXPECT_EQ(nav->add_goal(goal_at(5, 1)), AddGoalStatus::kAccepted);
  EXPECT_EQ(nav->state(), MissionState::kLocalizing);
  EXPECT_EQ(nav->reason(), Reason::kNone);
  EXPECT_EQ(nav->status().goal_index, 1u);
  const auto o = step();
  EXPECT_EQ(nav->state(), MissionState::kPlanning);
  EXPECT_TRUE(o.has_plan_request);
}

TEST_F(NavTest, RequestIdsIncreaseAndMustMatch) {
  nav->add_goal(goal_at(5, 1));
  step();
  const auto id = last_request.id;
  in.has_plan_result = true;
  in.plan_result = {id + 1, PlanStatus::kOk, 3};  // not the awaited one
  step();
  EXPECT_EQ(nav->state(), MissionState::kPlanning);
  EXPECT_EQ(nav->status().stale_results, 1u);
}

TEST(NavigatorOptionsCheck, RejectsBadOptions) {
  EXPECT_EQ(check_options(NavigatorOptions{}), nullptr);
  NavigatorOptions o;
  o.goal_queue_capacity = 0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.lost_xy_std_m = o.localized_xy_std_m;  // no hysteresis
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.max_plan_attempts = 0;
  EXPECT_NE(check_options(o), nullptr);
  o = {};
  o.fault_timeout_s = std::numeric_limits<double>::quiet_NaN();
  EXPECT_NE(check_options(o), nullptr);
}

TEST(NavigatorNames, EveryValueHasAName) {
  for (int i = 0; i <= static_cast<int>(MissionState::kFailed); ++i) {
    EXPECT_STRNE(to_string(static_cast<MissionState>(i)), "unknown");
  }
  for (int i = 0; i <= static_cast<int>(Reason::kCancelled); ++i) {
    EXPECT_STRNE(to_string(static_cast<Reason>(i)), "unknown");
  }
  EXPECT_STREQ(to_string(Reason::kNoPath), "no_path");
  EXPECT_STREQ(to_string(PlanStatus::kUnreachable), "unreachable");
  EXPECT_STREQ(to_string(LocalCommand::kRotate), "rotate");
}

TEST(NavigatorAlloc, StepAddGoalAndCancelNeverAllocate) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  NavigatorOptions opt;
  Navigator nav(opt);  // allocates its queue here, not later
  NavigatorInput in;
  in.localization.var_x_m2 = in.localization.var_y_m2 = in.localization.var_yaw_rad2 = 1e-4;
  std::int64_t now = 0;
  rt::AllocCounter allocs;
  allocs.attach_current_thread();
  for (int i = 0; i < 5000; ++i) {
    now += kCycle;
    in.now_ns = now;
    in.localization.stamp_ns = now;
    if (i % 100 == 0) nav.add_goal({{1.0 * (i % 7), 2.0, 0.0}, 0.15, 0.3, 0.0});
    in.local.status = static_cast<LocalStatus>(i % 6);
    in.has_plan_result = (i % 3) == 0;
    in.plan_result = {nav.status().plan_requests, static_cast<PlanStatus>(i % 5), 1};
    if (i % 997 == 0) nav.cancel(now);
    (void)nav.step(in);
  }
  rt::AllocCounter::detach_current_thread();
  EXPECT_EQ(allocs.allocations(), 0u);
}

// Bounded-random inputs: the invariants of the outputs hold whatever arrives.
TEST(NavigatorRandom, OutputsStayConsistent) {
  std::mt19937 rng(12345);
  NavigatorOptions opt;
  opt.goal_queue_capacity = 3;
  opt.default_goal_time_limit_s = 5.0;
  Navigator nav(opt);
  NavigatorInput in;
  std::int64_t now = 0;
  std::uint32_t last_id = 0;
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int i = 0; i < 200000; ++i) {
    now += kCycle;
    in.now_ns = now;
    in.localization.stamp_ns = u(rng) < 0.99 ? now : now - 2'000'000'000;
    const double s = u(rng) < 0.9 ? 0.05 : u(rng);
    in.localization.var_x_m2 = s * s;
    in.localization.var_y_m2 = s * s;
    in.localization.var_yaw_rad2 = s * s;
    in.localization.health = u(rng) < 0.995 ? LocalizationHealth::kOk : LocalizationHealth::kLost;
    in.local.status = static_cast<LocalStatus>(rng() % 6);
    in.local.path_id = rng() % 4;
    in.path_invalidated = u(rng) < 0.01;
    in.safety_stopped = u(rng) < 0.05;
    in.has_plan_result = u(rng) < 0.3;
    in.plan_result = {u(rng) < 0.8 ? last_id : static_cast<std::uint32_t>(rng() % 100),
                      static_cast<PlanStatus>(rng() % 5), static_cast<std::uint32_t>(rng() % 4)};
    if (u(rng) < 0.01) nav.add_goal({{u(rng) * 10, u(rng) * 10, u(rng) * 7}, 0.15, 0.3, 0.0});
    if (u(rng) < 0.001) nav.cancel(now);
    const auto out = nav.step(in);
    const MissionState st = nav.state();
    if (out.command == LocalCommand::kFollow) {
      ASSERT_EQ(st, MissionState::kFollowing);
    }
    if (st == MissionState::kFollowing) {
      ASSERT_EQ(out.command, LocalCommand::kFollow);
    }
    if (out.command == LocalCommand::kRotate) {
      ASSERT_TRUE(st == MissionState::kRecovering || st == MissionState::kLocalizing);
    }
    if (out.has_plan_request) {
      ASSERT_TRUE(st == MissionState::kPlanning || st == MissionState::kReplanning);
      ASSERT_GT(out.plan_request.id, last_id);
      last_id = out.plan_request.id;
    }
    if (st == MissionState::kIdle || st == MissionState::kReached || st == MissionState::kFailed) {
      ASSERT_EQ(out.command, LocalCommand::kStop);
      ASSERT_FALSE(nav.status().has_goal);
    }
    ASSERT_LE(nav.status().goals_pending, opt.goal_queue_capacity);
  }
}

}  // namespace

// ---- anytime improvement after a replan ----------------------------------------------------

class NavImproveTest : public NavTest {
 protected:
  void SetUp() override {
    opt.min_replan_interval_s = 0.0;
    opt.improve_max_attempts = 3;
    opt.improve_interval_s = 1.0;
    NavTest::SetUp();
  }
  /// Following path 7, blocked, replanned: following path 8 (the fast replan's).
  void replanned() {
    start_following(7);
    in.local = {LocalStatus::kBlocked, 7};
    NavigatorOutput o;
    ASSERT_TRUE(step_until_request(1'000 * kMs, o));
    ASSERT_EQ(nav->state(), MissionState::kReplanning);
    replan_request_ns = now;
    answer(PlanStatus::kOk, 8);
    const auto f = step();
    ASSERT_EQ(nav->state(), MissionState::kFollowing);
    ASSERT_EQ(f.path_id, 8u);
    in.local = {LocalStatus::kFollowing, 8};
  }
  std::int64_t replan_request_ns = 0;
  /// Steps until a request goes out (at most `limit_ns`); the request, or none.
  bool step_until_request(std::int64_t limit_ns, NavigatorOutput& o) {
    for (std::int64_t t = 0; t < limit_ns; t += kCycle) {
      o = step();
      if (o.has_plan_request) return true;
    }
    return false;
  }
};

TEST_F(NavImproveTest, NoImprovementAfterAFirstPlan) {
  start_following(7);
  NavigatorOutput o;
  EXPECT_FALSE(step_until_request(5'000 * kMs, o));
  EXPECT_EQ(nav->status().improve_requests, 0u);
}

TEST_F(NavImproveTest, AskedOneIntervalAfterTheReplanWithTheCurrentPoseAndPath) {
  replanned();
  const std::int64_t replanned_at = now;
  in.localization.pose = {2.5, 1.2, 0.1};
  NavigatorOutput o;
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  // Not before one interval, and at the first cycle after it.
  EXPECT_GE(now - replanned_at, 1'000 * kMs);
  EXPECT_LT(now - replanned_at, 1'000 * kMs + kCycle);
  EXPECT_TRUE(o.plan_request.improve);
  EXPECT_TRUE(o.plan_request.use_local_obstacles);
  EXPECT_EQ(o.plan_request.current_path_id, 8u);
  EXPECT_EQ(o.plan_request.start, in.localization.pose);
  // The robot keeps following the fast path meanwhile.
  EXPECT_EQ(o.command, LocalCommand::kFollow);
  EXPECT_EQ(o.path_id, 8u);
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
}

TEST_F(NavImproveTest, AShorterPathIsTakenWithoutStoppingAndEndsTheImprovements) {
  replanned();
  NavigatorOutput o;
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  answer(PlanStatus::kOk, 9);
  o = step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  EXPECT_EQ(o.command, LocalCommand::kFollow);
  EXPECT_EQ(o.path_id, 9u);
  EXPECT_EQ(nav->status().path_id, 9u);
  EXPECT_EQ(nav->status().improvements, 1u);
  // One switch per replan: no more requests (the sides cannot alternate).
  in.local = {LocalStatus::kFollowing, 9};
  EXPECT_FALSE(step_until_request(10'000 * kMs, o));
  EXPECT_EQ(nav->status().improve_requests, 1u);
}

TEST_F(NavImproveTest, KeptPathsAreRetriedUpToTheAttempts) {
  replanned();
  NavigatorOutput o;
  std::int64_t last = now;
  for (int k = 0; k < 3; ++k) {
    ASSERT_TRUE(step_until_request(2'000 * kMs, o)) << k;
    if (k > 0) {
      EXPECT_EQ(now - last, 1'000 * kMs) << k;  // one interval apart
    }
    last = now;
    answer(PlanStatus::kOk, 0);  // not shorter: keep path 8
    o = step();
    EXPECT_EQ(o.path_id, 8u);
    EXPECT_EQ(nav->status().path_id, 8u);
  }
  EXPECT_FALSE(step_until_request(10'000 * kMs, o));
  EXPECT_EQ(nav->status().improve_requests, 3u);
  EXPECT_EQ(nav->status().improvements, 0u);
  // Failures (the improvement's search failed) keep the path too.
  make();
  replanned();
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  answer(PlanStatus::kTimeout, 0);
  o = step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  EXPECT_EQ(o.path_id, 8u);
}

TEST_F(NavImproveTest, ABlockedBandPreemptsTheImprovement) {
  opt.min_replan_interval_s = 0.5;
  opt.improve_interval_s = 0.2;
  make();
  replanned();
  NavigatorOutput o;
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  ASSERT_TRUE(o.plan_request.improve);
  const std::uint32_t improve_id = o.plan_request.id;
  // Blocked before the answer: the replan goes out as soon as the replan interval allows,
  // counted from the last replan request (the improvement does not count), and the
  // improvement's answer is then stale.
  in.local = {LocalStatus::kBlocked, 8};
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_FALSE(o.plan_request.improve);
  EXPECT_GE(now - replan_request_ns, 500 * kMs);
  EXPECT_LT(now - replan_request_ns, 500 * kMs + kCycle);
  const std::uint32_t replan_id = o.plan_request.id;
  in.has_plan_result = true;
  in.plan_result = PlanResult{improve_id, PlanStatus::kOk, 9};
  step();
  EXPECT_EQ(nav->state(), MissionState::kReplanning);
  EXPECT_EQ(nav->status().stale_results, 1u);
  in.has_plan_result = true;
  in.plan_result = PlanResult{replan_id, PlanStatus::kOk, 10};
  o = step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  EXPECT_EQ(o.path_id, 10u);
  EXPECT_EQ(nav->status().improvements, 0u);
}

TEST_F(NavImproveTest, AnImprovementIsNotTakenWhileTheBandIsBlocked) {
  opt.blocked_replan_after_s = 0.5;  // blocked, but not long enough to replan yet
  make();
  replanned();
  NavigatorOutput o;
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  in.local = {LocalStatus::kBlocked, 8};
  answer(PlanStatus::kOk, 9);
  o = step();
  EXPECT_EQ(o.path_id, 8u);
  EXPECT_EQ(nav->status().improvements, 0u);
}

TEST_F(NavImproveTest, OffWithZeroAttemptsAndOptionsChecked) {
  opt.improve_max_attempts = 0;
  make();
  replanned();
  NavigatorOutput o;
  EXPECT_FALSE(step_until_request(10'000 * kMs, o));
  NavigatorOptions bad;
  bad.improve_max_attempts = -1;
  EXPECT_NE(check_options(bad), nullptr);
  bad = NavigatorOptions{};
  bad.improve_interval_s = 0.0;
  EXPECT_NE(check_options(bad), nullptr);
  EXPECT_EQ(check_options(NavigatorOptions{}), nullptr);
}

// ---- rerouting round a person (reroute_for_movers) -------------------------------------------

TEST_F(NavImproveTest, AMoverHoldingTheRobotBackAsksForARerouteAtMostOncePerInterval) {
  opt.reroute_interval_s = 1.0;
  make();
  start_following(7);
  NavigatorOutput o;
  // No mover: nothing asked (no replan yet, so no improvement either).
  EXPECT_FALSE(step_until_request(3'000 * kMs, o));
  in.local = {LocalStatus::kFollowing, 7, 21};
  in.localization.pose = {2.0, 1.1, 0.05};
  o = step();
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_TRUE(o.plan_request.improve);
  EXPECT_TRUE(o.plan_request.reroute);
  EXPECT_TRUE(o.plan_request.use_local_obstacles);
  EXPECT_EQ(o.plan_request.current_path_id, 7u);
  EXPECT_EQ(o.plan_request.start, in.localization.pose);
  // The robot follows on meanwhile.
  EXPECT_EQ(o.command, LocalCommand::kFollow);
  EXPECT_EQ(o.path_id, 7u);
  EXPECT_EQ(nav->status().reroute_requests, 1u);
  // Kept (answered with path 0): the next one only an interval after the first.
  const std::int64_t first = now;
  answer(PlanStatus::kOk, 0);
  o = step();
  EXPECT_EQ(o.path_id, 7u);
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  EXPECT_TRUE(o.plan_request.reroute);
  EXPECT_GE(now - first, 1'000 * kMs);
  EXPECT_LT(now - first, 1'000 * kMs + kCycle);
  // Taken: the new path without stopping, counted as a reroute, not an improvement.
  answer(PlanStatus::kOk, 9);
  o = step();
  EXPECT_EQ(nav->state(), MissionState::kFollowing);
  EXPECT_EQ(o.command, LocalCommand::kFollow);
  EXPECT_EQ(o.path_id, 9u);
  EXPECT_EQ(nav->status().reroutes, 1u);
  EXPECT_EQ(nav->status().improvements, 0u);
  EXPECT_EQ(nav->status().improve_requests, 0u);
  // The mover gone: no more requests.
  in.local = {LocalStatus::kFollowing, 9, 0};
  EXPECT_FALSE(step_until_request(5'000 * kMs, o));
}

TEST_F(NavImproveTest, NoRerouteForAnOlderPathsReportWhileBlockedOrWhenOff) {
  start_following(7);
  NavigatorOutput o;
  // A report about another path: not this one's mover.
  in.local = {LocalStatus::kFollowing, 6, 21};
  EXPECT_FALSE(step_until_request(500 * kMs, o));
  // Blocked (a replan goes out instead, not a reroute).
  in.local = {LocalStatus::kBlocked, 7, 21};
  o = step();
  ASSERT_TRUE(o.has_plan_request);
  EXPECT_FALSE(o.plan_request.improve);
  EXPECT_FALSE(o.plan_request.reroute);
  // Off.
  opt.reroute_for_movers = false;
  make();
  start_following(7);
  in.local = {LocalStatus::kFollowing, 7, 21};
  EXPECT_FALSE(step_until_request(3'000 * kMs, o));
  EXPECT_EQ(nav->status().reroute_requests, 0u);
  NavigatorOptions bad;
  bad.reroute_interval_s = 0.0;
  EXPECT_NE(check_options(bad), nullptr);
}

TEST_F(NavImproveTest, AnUnansweredImprovementLetsTheNextAttemptGo) {
  opt.plan_result_timeout_s = 0.3;
  make();
  replanned();
  NavigatorOutput o;
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  const std::int64_t first = now;
  ASSERT_TRUE(step_until_request(2'000 * kMs, o));
  EXPECT_EQ(now - first, 1'000 * kMs);
  EXPECT_EQ(nav->status().improve_requests, 2u);
}

}  // namespace incline::core::navigator
