#include <cmath>
#include <numbers>
#include <random>
#include <string>

#include <gtest/gtest.h>

#include "core/service/control_protocol.h"
#include "core/service/service_status.h"
#include "core/service/signals.h"
#include "rt/alloc_guard.h"

namespace incline::core::service {
namespace {

TEST(ParseLine, Commands) {
  EXPECT_EQ(parse_line("cancel").command.kind, CommandKind::kCancel);
  EXPECT_EQ(parse_line("stop").command.kind, CommandKind::kStop);
  EXPECT_EQ(parse_line("status").command.kind, CommandKind::kStatus);
  EXPECT_TRUE(parse_line("  status\t ").ok());
  EXPECT_TRUE(parse_line("status\r").ok());  // telnet / netcat -C line endings
}

TEST(ParseLine, Goal) {
  const auto r = parse_line("goal 7.5 2.0 0.5");
  ASSERT_TRUE(r.ok());
  EXPECT_EQ(r.command.kind, CommandKind::kGoal);
  EXPECT_DOUBLE_EQ(r.command.x_m, 7.5);
  EXPECT_DOUBLE_EQ(r.command.y_m, 2.0);
  EXPECT_DOUBLE_EQ(r.command.yaw_rad, 0.5);
  EXPECT_EQ(r.command.tolerance_xy_m, 0.0);  // defaults

  const auto t = parse_line("goal -1e1 +2 4 0.2 0.1");
  ASSERT_TRUE(t.ok());
  EXPECT_DOUBLE_EQ(t.command.x_m, -10.0);
  EXPECT_DOUBLE_EQ(t.command.y_m, 2.0);
  EXPECT_NEAR(t.command.yaw_rad, 4.0 - 2.0 * std::numbers::pi, 1e-12);  // normalized
  EXPECT_DOUBLE_EQ(t.command.tolerance_xy_m, 0.2);
  EXPECT_DOUBLE_EQ(t.command.tolerance_yaw_rad, 0.1);
}

TEST(ParseLine, Malformed) {
  EXPECT_EQ(parse_line("").error, ParseError::kEmpty);
  EXPECT_EQ(parse_line(" \t ").error, ParseError::kEmpty);
  EXPECT_EQ(parse_line("GOAL 1 2 3").error, ParseError::kUnknownCommand);
  EXPECT_EQ(parse_line("go 1 2 3").error, ParseError::kUnknownCommand);
  EXPECT_EQ(parse_line("goal 1 2").error, ParseError::kWrongArgumentCount);
  EXPECT_EQ(parse_line("goal 1 2 3 4").error, ParseError::kWrongArgumentCount);
  EXPECT_EQ(parse_line("goal 1 2 3 4 5 6").error, ParseError::kWrongArgumentCount);
  EXPECT_EQ(parse_line("goal 1 2 3 4 5 6 7 8 9 10").error, ParseError::kWrongArgumentCount);
  EXPECT_EQ(parse_line("stop now").error, ParseError::kWrongArgumentCount);
  EXPECT_EQ(parse_line(std::string("status\0", 7)).error, ParseError::kNotText);
  EXPECT_EQ(parse_line("status\x7f").error, ParseError::kNotText);
  EXPECT_EQ(parse_line("goal 1 2 \xc3\xa9").error, ParseError::kNotText);

  auto r = parse_line("goal 1 abc 0");
  EXPECT_EQ(r.error, ParseError::kBadNumber);
  EXPECT_EQ(r.argument, 2);
  EXPECT_EQ(parse_line("goal nan 0 0").error, ParseError::kBadNumber);
  EXPECT_EQ(parse_line("goal inf 0 0").error, ParseError::kBadNumber);
  EXPECT_EQ(parse_line("goal 0x10 0 0").error, ParseError::kBadNumber);
  EXPECT_EQ(parse_line("goal 1.2.3 0 0").error, ParseError::kBadNumber);
  EXPECT_EQ(parse_line("goal 1e 0 0").error, ParseError::kBadNumber);
  EXPECT_EQ(parse_line("goal - 0 0").error, ParseError::kBadNumber);
  EXPECT_EQ(parse_line("goal 1e999 0 0").error, ParseError::kOutOfRange);
}

TEST(ParseLine, RangesOnBothSides) {
  EXPECT_TRUE(parse_line("goal 10000 -10000 0").ok());
  auto r = parse_line("goal 10000.001 0 0");
  EXPECT_EQ(r.error, ParseError::kOutOfRange);
  EXPECT_EQ(r.argument, 1);
  EXPECT_EQ(parse_line("goal 0 -10000.001 0").argument, 2);
  EXPECT_TRUE(parse_line("goal 0 0 1000").ok());
  EXPECT_EQ(parse_line("goal 0 0 1000.1").argument, 3);
  EXPECT_TRUE(parse_line("goal 0 0 0 10 3.141592653589793").ok());
  EXPECT_EQ(parse_line("goal 0 0 0 10.01 1").argument, 4);
  EXPECT_EQ(parse_line("goal 0 0 0 0 1").argument, 4);
  EXPECT_EQ(parse_line("goal 0 0 0 -0.1 1").argument, 4);
  EXPECT_EQ(parse_line("goal 0 0 0 1 3.2").argument, 5);
  EXPECT_EQ(parse_line("goal 0 0 0 1 0").argument, 5);
}

// Bounded-random lines: never a crash, and every accepted goal is finite and in range.
TEST(ParseLine, RandomLinesAreSafe) {
  std::mt19937 rng(2024);
  const std::string alphabet = "goalcnsetupx0123456789.-+eE \t\r\nabz\x01\xff";
  const char* seeds[] = {"goal 1 2 3", "goal 1 2 3 0.1 0.2", "cancel", "stop", "status"};
  int accepted = 0;
  for (int i = 0; i < 200000; ++i) {
    std::string line;
    if (rng() % 2 == 0) {
      line = seeds[rng() % 5];
      const int edits = static_cast<int>(rng() % 4);
      for (int k = 0; k < edits && !line.empty(); ++k) {
        const std::size_t pos = rng() % line.size();
        const char c = alphabet[rng() % alphabet.size()];
        switch (rng() % 3) {
          case 0:
            line[pos] = c;
            break;
          case 1:
            line.insert(pos, 1, c);
            break;
          default:
            line.erase(pos, 1);
            break;
        }
      }
    } else {
      const std::size_t n = rng() % 40;
      for (std::size_t k = 0; k < n; ++k) line.push_back(alphabet[rng() % alphabet.size()]);
    }
    const ParseResult r = parse_line(line);
    if (!r.ok()) {
      ASSERT_NE(r.error, ParseError::kNone);
      continue;
    }
    ++accepted;
    if (r.command.kind == CommandKind::kGoal) {
      ASSERT_TRUE(std::isfinite(r.command.x_m) && std::isfinite(r.command.y_m) &&
                  std::isfinite(r.command.yaw_rad));
      ASSERT_LE(std::abs(r.command.x_m), kMaxCoordinateM);
      ASSERT_LE(std::abs(r.command.y_m), kMaxCoordinateM);
      ASSERT_LE(std::abs(r.command.yaw_rad), std::numbers::pi);
      ASSERT_GE(r.command.tolerance_xy_m, 0.0);
      ASSERT_LE(r.command.tolerance_xy_m, kMaxToleranceXyM);
    }
  }
  EXPECT_GT(accepted, 1000);  // the mutations keep many lines valid: the parser is exercised
}

TEST(ParseLine, NeverAllocates) {
  ASSERT_TRUE(rt::AllocCounter::hook_installed());
  const std::string lines[] = {"goal 1.5 -2 0.3 0.2 0.1", "cancel", "bad line here", "goal x 1 2",
                               std::string(300, 'g')};
  rt::AllocCounter allocs;
  allocs.attach_current_thread();
  for (int i = 0; i < 1000; ++i) {
    for (const auto& l : lines) (void)parse_line(l);
  }
  rt::AllocCounter::detach_current_thread();
  EXPECT_EQ(allocs.allocations(), 0u);
}

TEST(ParseErrors, EveryErrorHasANameAndAnExplanation) {
  for (int i = 0; i <= static_cast<int>(ParseError::kOutOfRange); ++i) {
    const auto e = static_cast<ParseError>(i);
    EXPECT_STRNE(to_string(e), "unknown");
    EXPECT_STRNE(describe(e), "unknown");
  }
}

class ApplyTest : public ::testing::Test {
 protected:
  navigator::NavigatorOptions opt = [] {
    navigator::NavigatorOptions o;
    o.goal_queue_capacity = 1;
    return o;
  }();
  navigator::Navigator nav{opt};
  navigator::Goal defaults = [] {
    navigator::Goal g;
    g.tolerance_xy_m = 0.2;
    g.tolerance_yaw_rad = 0.25;
    return g;
  }();
  OperatorState op;
};

TEST_F(ApplyTest, GoalUsesDefaultsAndClearsALatchedStop) {
  op.stop_latched = true;
  ControlCommand c{CommandKind::kGoal, 5, 3.0, 4.0, 0.5, 0.0, 0.0};
  EXPECT_EQ(apply_command(c, nav, defaults, 0, op), CommandResult::kAccepted);
  EXPECT_FALSE(op.stop_latched);
  EXPECT_EQ(op.last_command_id, 5u);
  ASSERT_TRUE(nav.status().has_goal);
  EXPECT_DOUBLE_EQ(nav.status().goal.tolerance_xy_m, 0.2);
  EXPECT_DOUBLE_EQ(nav.status().goal.tolerance_yaw_rad, 0.25);
  c.tolerance_xy_m = 0.5;
  c.tolerance_yaw_rad = 0.4;
  EXPECT_EQ(apply_command(c, nav, defaults, 0, op), CommandResult::kAccepted);  // queued
  EXPECT_EQ(apply_command(c, nav, defaults, 0, op), CommandResult::kQueueFull);
  EXPECT_EQ(op.last_result, CommandResult::kQueueFull);
}

TEST_F(ApplyTest, InvalidGoalIsRefusedAndKeepsTheStop) {
  op.stop_latched = true;
  ControlCommand c{CommandKind::kGoal, 1, std::nan(""), 0.0, 0.0, 0.0, 0.0};
  EXPECT_EQ(apply_command(c, nav, defaults, 0, op), CommandResult::kInvalid);
  EXPECT_TRUE(op.stop_latched);
}

TEST_F(ApplyTest, CancelAndStop) {
  ControlCommand g{CommandKind::kGoal, 1, 3.0, 4.0, 0.0, 0.0, 0.0};
  apply_command(g, nav, defaults, 0, op);
  apply_command({CommandKind::kCancel, 2}, nav, defaults, 10, op);
  EXPECT_EQ(nav.state(), navigator::MissionState::kIdle);
  EXPECT_EQ(nav.reason(), navigator::Reason::kCancelled);
  EXPECT_FALSE(op.stop_latched);
  apply_command(g, nav, defaults, 0, op);
  apply_command({CommandKind::kStop, 3}, nav, defaults, 20, op);
  EXPECT_EQ(nav.state(), navigator::MissionState::kIdle);
  EXPECT_TRUE(op.stop_latched);
  EXPECT_EQ(op.last_command_id, 3u);
}

TEST(Shutdown, DoneAfterTheRobotRestsForTheHoldTime) {
  ShutdownOptions o;
  o.rest_hold_s = 0.2;
  o.timeout_s = 3.0;
  ShutdownSequence s(o);
  constexpr std::int64_t kMs = 1'000'000;
  EXPECT_FALSE(s.step(0, 0.0, 0.0));  // not requested: nothing happens
  s.request(1000 * kMs);
  s.request(1500 * kMs);  // idempotent
  EXPECT_FALSE(s.step(1000 * kMs, 0.5, 0.0));
  EXPECT_FALSE(s.step(1100 * kMs, 0.011, 0.0));  // just above the rest speed
  EXPECT_FALSE(s.step(1200 * kMs, 0.01, 0.02));  // at rest from here
  EXPECT_FALSE(s.step(1399 * kMs, 0.0, 0.0));
  EXPECT_TRUE(s.step(1400 * kMs, 0.0, 0.0));
  EXPECT_FALSE(s.timed_out());
}

TEST(Shutdown, TimesOutWhenTheBaseNeverReportsRest) {
  ShutdownSequence s(ShutdownOptions{});
  constexpr std::int64_t kMs = 1'000'000;
  s.request(0);
  EXPECT_FALSE(s.step(2999 * kMs, 0.3, 0.0));
  EXPECT_TRUE(s.step(3000 * kMs, 0.3, 0.0));
  EXPECT_TRUE(s.timed_out());
  EXPECT_TRUE(s.done());
}

}  // namespace
}  // namespace incline::core::service
