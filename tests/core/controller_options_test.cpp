// controller_options(): the configuration file's keep_clear section reaches the filter, and the
// filter accepts what the configuration accepts.
#include <limits>
#include <string>

#include <gtest/gtest.h>

#include "core/controller/options.h"
#include "core/local_planner/local_planner.h"
#include "core/service/config.h"

namespace incline::core::controller {
namespace {

service::Config parse_ok(const std::string& yaml) {
  auto r = service::parse_config(yaml, "t.yaml", std::string(INCLINE_SOURCE_DIR) + "/config");
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error());
  return r.ok() ? r->config : service::Config{};
}

bool parses(const std::string& yaml) {
  return service::parse_config(yaml, "t.yaml", std::string(INCLINE_SOURCE_DIR) + "/config").ok();
}

TEST(ControllerOptions, KeepClearSectionReachesTheFilter) {
  const auto c = parse_ok(
      "keep_clear:\n  enabled: false\n  watch_gap_m: 1.1\n  approach_speed_mps: 0.4\n"
      "  yield_time_s: 1.5\n  back_off_gap_m: 0.25\n  back_off_time_s: 0.9\n"
      "  back_off_speed_mps: 0.2\n  hold_s: 0.7\n  emergency_margin_m: 0.15\n");
  const auto k = controller_options(c, Mode::kNavigate).local_planner.keep_clear;
  EXPECT_FALSE(k.enabled);
  EXPECT_DOUBLE_EQ(k.watch_gap_m, 1.1);
  EXPECT_DOUBLE_EQ(k.approach_speed_mps, 0.4);
  EXPECT_DOUBLE_EQ(k.yield_time_s, 1.5);
  EXPECT_DOUBLE_EQ(k.back_off_gap_m, 0.25);
  EXPECT_DOUBLE_EQ(k.back_off_time_s, 0.9);
  EXPECT_DOUBLE_EQ(k.back_off_speed_mps, 0.2);
  EXPECT_DOUBLE_EQ(k.hold_s, 0.7);
  EXPECT_DOUBLE_EQ(k.emergency_margin_m, 0.15);
}

TEST(ControllerOptions, KeepClearMoverPathFieldsReachTheFilter) {
  const auto c = parse_ok(
      "keep_clear:\n  leave_mover_paths: false\n  mover_path_horizon_s: 5.0\n"
      "  mover_path_margin_m: 0.2\n  leave_speed_mps: 0.5\n  leave_reverse_speed_mps: 0.25\n"
      "  leave_turn_rate_radps: 0.7\n  leave_standoff_m: 0.08\n  leave_switch_s: 0.4\n"
      "  leave_check_max_m: 1.5\n  mover_memory_s: 1.5\n  mover_reacquire_m: 0.4\n");
  const auto k = controller_options(c, Mode::kNavigate).local_planner.keep_clear;
  EXPECT_FALSE(k.leave_mover_paths);
  EXPECT_DOUBLE_EQ(k.mover_path_horizon_s, 5.0);
  EXPECT_DOUBLE_EQ(k.mover_path_margin_m, 0.2);
  EXPECT_DOUBLE_EQ(k.leave_speed_mps, 0.5);
  EXPECT_DOUBLE_EQ(k.leave_reverse_speed_mps, 0.25);
  EXPECT_DOUBLE_EQ(k.leave_turn_rate_radps, 0.7);
  EXPECT_DOUBLE_EQ(k.leave_standoff_m, 0.08);
  EXPECT_DOUBLE_EQ(k.leave_switch_s, 0.4);
  EXPECT_DOUBLE_EQ(k.leave_check_max_m, 1.5);
  EXPECT_DOUBLE_EQ(k.mover_memory_s, 1.5);
  EXPECT_DOUBLE_EQ(k.mover_reacquire_m, 0.4);
}

TEST(ControllerOptions, LocalizationJumpGateReachesAmcl) {
  const auto c = parse_ok(
      "localization:\n  jump_gate_xy_m: 0.7\n  jump_gate_yaw_rad: 0.4\n"
      "  jump_confirm_updates: 5\n  jump_keep_fraction: 0.3\n  jump_min_match_gain: 0.05\n");
  const auto a = controller_options(c, Mode::kNavigate).amcl;
  EXPECT_DOUBLE_EQ(a.jump_gate_xy_m, 0.7);
  EXPECT_DOUBLE_EQ(a.jump_gate_yaw_rad, 0.4);
  EXPECT_EQ(a.jump_confirm_updates, 5);
  EXPECT_DOUBLE_EQ(a.jump_keep_fraction, 0.3);
  EXPECT_DOUBLE_EQ(a.jump_min_match_gain, 0.05);
  // The file's defaults are AMCL's own.
  const auto d = controller_options(service::Config{}, Mode::kNavigate).amcl;
  const AmclOptions own;
  EXPECT_DOUBLE_EQ(d.jump_gate_xy_m, own.jump_gate_xy_m);
  EXPECT_DOUBLE_EQ(d.jump_gate_yaw_rad, own.jump_gate_yaw_rad);
  EXPECT_EQ(d.jump_confirm_updates, own.jump_confirm_updates);
  EXPECT_DOUBLE_EQ(d.jump_keep_fraction, own.jump_keep_fraction);
  EXPECT_DOUBLE_EQ(d.jump_min_match_gain, own.jump_min_match_gain);
  // The ranges' edges: the file accepts what AMCL accepts, and not beyond.
  for (const char* bad :
       {"localization:\n  jump_confirm_updates: 0\n", "localization:\n  jump_gate_yaw_rad: 0\n",
        "localization:\n  jump_keep_fraction: 1.01\n", "localization:\n  jump_gate_xy_m: -0.1\n",
        "localization:\n  jump_min_match_gain: -0.01\n",
        "localization:\n  jump_min_match_gain: 1.01\n"}) {
    EXPECT_FALSE(
        service::parse_config(bad, "t.yaml", std::string(INCLINE_SOURCE_DIR) + "/config").ok())
        << bad;
  }
  EXPECT_TRUE(parse_ok("localization:\n  jump_gate_xy_m: 0\n  jump_confirm_updates: 1\n"
                       "  jump_keep_fraction: 0\n  jump_min_match_gain: 0\n")
                  .localization.jump_gate_xy_m == 0.0);
}

TEST(ControllerOptions, DefaultsAreTheFiltersOwn) {
  // The file's defaults are the filter's built-in ones (config/incline.yaml equals Config{},
  // checked by the config test), so a run without the section behaves as before it existed.
  const auto k = controller_options(service::Config{}, Mode::kNavigate).local_planner.keep_clear;
  const KeepClearOptions d;
  EXPECT_EQ(k.enabled, d.enabled);
  EXPECT_DOUBLE_EQ(k.watch_gap_m, d.watch_gap_m);
  EXPECT_DOUBLE_EQ(k.approach_speed_mps, d.approach_speed_mps);
  EXPECT_DOUBLE_EQ(k.yield_time_s, d.yield_time_s);
  EXPECT_DOUBLE_EQ(k.back_off_gap_m, d.back_off_gap_m);
  EXPECT_DOUBLE_EQ(k.back_off_time_s, d.back_off_time_s);
  EXPECT_DOUBLE_EQ(k.back_off_speed_mps, d.back_off_speed_mps);
  EXPECT_DOUBLE_EQ(k.hold_s, d.hold_s);
  EXPECT_DOUBLE_EQ(k.emergency_margin_m, d.emergency_margin_m);
  EXPECT_EQ(k.leave_mover_paths, d.leave_mover_paths);
  EXPECT_DOUBLE_EQ(k.mover_path_horizon_s, d.mover_path_horizon_s);
  EXPECT_DOUBLE_EQ(k.mover_path_margin_m, d.mover_path_margin_m);
  EXPECT_DOUBLE_EQ(k.leave_speed_mps, d.leave_speed_mps);
  EXPECT_DOUBLE_EQ(k.leave_reverse_speed_mps, d.leave_reverse_speed_mps);
  EXPECT_DOUBLE_EQ(k.leave_turn_rate_radps, d.leave_turn_rate_radps);
  EXPECT_DOUBLE_EQ(k.leave_standoff_m, d.leave_standoff_m);
  EXPECT_DOUBLE_EQ(k.leave_switch_s, d.leave_switch_s);
  EXPECT_DOUBLE_EQ(k.leave_check_max_m, d.leave_check_max_m);
  EXPECT_DOUBLE_EQ(k.mover_memory_s, d.mover_memory_s);
  EXPECT_DOUBLE_EQ(k.mover_reacquire_m, d.mover_reacquire_m);
}

TEST(ControllerOptions, TheFilterAcceptsTheConfigurationsLimits) {
  // The edges of the accepted ranges initialise the local planner (no error at start-up for a
  // file the loader accepted).
  for (const char* yaml :
       {"keep_clear:\n  back_off_gap_m: 0.05\n", "keep_clear:\n  back_off_gap_m: 0.79\n",
        "keep_clear:\n  back_off_time_s: 0.01\n  hold_s: 0\n  emergency_margin_m: 0\n",
        "keep_clear:\n  back_off_speed_mps: 0.3\n",
        "keep_clear:\n  leave_speed_mps: 1.0\n  leave_reverse_speed_mps: 0.3\n",
        "keep_clear:\n  mover_path_margin_m: 0\n  leave_turn_rate_radps: 0\n"
        "  leave_standoff_m: 0\n  leave_switch_s: 0\n  mover_memory_s: 0\n"
        "  mover_reacquire_m: 0\n"}) {
    const auto o = controller_options(parse_ok(yaml), Mode::kNavigate);
    LocalPlanner lp;
    const auto r = lp.init(o.local_planner);
    EXPECT_TRUE(r.ok()) << yaml << (r.ok() ? "" : r.error());
  }
}

// The band controller's turn and ramp options (branch turns): from the file, with their caps.
TEST(ControllerOptionsTurns, LocalPlannerTurnAndRampFieldsReachTheController) {
  const auto c = parse_ok(
      "local_planner:\n  roll_off_angle_rad: 0.4\n  roll_off_clearance_m: 0.2\n"
      "  slope_edge_clearance_m: 0.05\n  slope_edge_min_pitch_rad: 0.05\n"
      "  yaw_goal_tolerance_rad: 0.12\n");
  const auto ctl = controller_options(c, Mode::kNavigate).local_planner.control;
  EXPECT_DOUBLE_EQ(ctl.roll_off_heading_rad, 0.4);
  EXPECT_DOUBLE_EQ(ctl.roll_off_clearance_m, 0.2);
  EXPECT_DOUBLE_EQ(ctl.slope_edge_clearance_m, 0.05);
  EXPECT_DOUBLE_EQ(ctl.slope_edge_min_pitch_rad, 0.05);
  EXPECT_DOUBLE_EQ(ctl.yaw_goal_tolerance_rad, 0.12);
  const auto ctl2 =
      controller_options(parse_ok("local_planner:\n  goal_approach_miss_fraction: 0.3\n"
                                  "  early_goal_turn_lag_s: -1\n"),
                         Mode::kNavigate)
          .local_planner.control;
  EXPECT_DOUBLE_EQ(ctl2.goal_approach_miss_fraction, 0.3);
  EXPECT_DOUBLE_EQ(ctl2.early_goal_turn_lag_s, -1.0);
  const BandControllerOptions own;
  const auto d = controller_options(service::Config{}, Mode::kNavigate).local_planner.control;
  EXPECT_DOUBLE_EQ(d.goal_approach_miss_fraction, own.goal_approach_miss_fraction);
  EXPECT_DOUBLE_EQ(d.early_goal_turn_lag_s, own.early_goal_turn_lag_s);
  for (const char* bad : {"local_planner:\n  goal_approach_miss_fraction: 1.01\n",
                          "local_planner:\n  goal_approach_miss_fraction: -0.01\n",
                          "local_planner:\n  early_goal_turn_lag_s: 1.01\n"}) {
    EXPECT_FALSE(parses(bad)) << bad;
  }
  // The edges the file accepts initialise the local planner.
  LocalPlanner lp;
  const auto r =
      lp.init(controller_options(parse_ok("local_planner:\n  goal_approach_miss_fraction: 1\n"
                                          "  early_goal_turn_lag_s: 1\n"),
                                 Mode::kNavigate)
                  .local_planner);
  EXPECT_TRUE(r.ok()) << (r.ok() ? "" : r.error());
  EXPECT_FALSE(service::parse_config("local_planner:\n  slope_edge_clearance_m: -0.1\n", "t.yaml",
                                     std::string(INCLINE_SOURCE_DIR) + "/config")
                   .ok());
  EXPECT_FALSE(service::parse_config("local_planner:\n  yaw_goal_tolerance_rad: 0\n", "t.yaml",
                                     std::string(INCLINE_SOURCE_DIR) + "/config")
                   .ok());
}

TEST(ControllerOptionsTurns, CapsOnBothSides) {
  service::Config c;  // navigator tolerance 0.3 rad; the controller's 0.18 (≤ 0.6 · 0.3)
  auto ctl = controller_options(c, Mode::kNavigate).local_planner.control;
  EXPECT_NEAR(ctl.yaw_goal_tolerance_rad, 0.18, 1e-12);
  c.local_planner.yaw_goal_tolerance_rad = 0.19;  // above 0.6 · 0.3: capped
  ctl = controller_options(c, Mode::kNavigate).local_planner.control;
  EXPECT_NEAR(ctl.yaw_goal_tolerance_rad, 0.18, 1e-12);
  c.local_planner.yaw_goal_tolerance_rad = 0.17;  // below: as given
  ctl = controller_options(c, Mode::kNavigate).local_planner.control;
  EXPECT_NEAR(ctl.yaw_goal_tolerance_rad, 0.17, 1e-12);
  // The roll-off angle stays below the angle that starts a turn in place (0.6 · 0.95).
  c.local_planner.roll_off_angle_rad = 0.56;
  ctl = controller_options(c, Mode::kNavigate).local_planner.control;
  EXPECT_NEAR(ctl.roll_off_heading_rad, 0.56, 1e-12);
  c.local_planner.roll_off_angle_rad = 0.58;
  ctl = controller_options(c, Mode::kNavigate).local_planner.control;
  EXPECT_NEAR(ctl.roll_off_heading_rad, 0.57, 1e-12);
  EXPECT_LT(ctl.roll_off_heading_rad, ctl.rotate_in_place_above_rad);
  // The heading dead band: off by default; as given up to half the turn-in-place angle (0.3),
  // capped above.
  EXPECT_DOUBLE_EQ(ctl.heading_slow_deadband_rad, 0.0);
  EXPECT_DOUBLE_EQ(ctl.heading_slow_deadband_rad,
                   BandControllerOptions{}.heading_slow_deadband_rad);
  for (const auto& [given, used] : {std::pair{0.29, 0.29}, {0.31, 0.3}, {0.1, 0.1}}) {
    service::Config d = c;
    d.local_planner.heading_slow_deadband_rad = given;
    EXPECT_NEAR(
        controller_options(d, Mode::kNavigate).local_planner.control.heading_slow_deadband_rad,
        used, 1e-12)
        << given;
  }
  for (const auto& [text, ok] : {std::pair{"0", true}, {"-0.01", false}, {"3.2", false}}) {
    EXPECT_EQ(service::parse_config(
                  std::string("local_planner:\n  heading_slow_deadband_rad: ") + text + "\n",
                  "t.yaml", std::string(INCLINE_SOURCE_DIR) + "/config")
                  .ok(),
              ok)
        << text;
  }
  // The goal approach aims half the controller's xy tolerance (0.09 m) short.
  EXPECT_NEAR(ctl.goal_stop_short_m, 0.045, 1e-12);
  // The defaults: the ramp credit is the traverse map's slope-edge band.
  EXPECT_DOUBLE_EQ(ctl.slope_edge_clearance_m, 0.10);
}

// The slope's free-way rule: on by default (0.1 s of lag), off below zero, its range checked,
// and both ends of the range initialise the local planner.
TEST(ControllerOptionsTurns, SlopeFreeWayLagReachesTheControllerWithinItsRange) {
  EXPECT_DOUBLE_EQ(controller_options(service::Config{}, Mode::kNavigate)
                       .local_planner.control.slope_free_way_lag_s,
                   0.1);
  for (const double lag : {-1.0, 0.0, 0.25, 1.0}) {
    const std::string text =
        "local_planner:\n  slope_free_way_lag_s: " + std::to_string(lag) + "\n";
    const auto o = controller_options(parse_ok(text), Mode::kNavigate).local_planner;
    EXPECT_DOUBLE_EQ(o.control.slope_free_way_lag_s, lag) << text;
    LocalPlanner lp;
    const auto r = lp.init(o);
    EXPECT_TRUE(r.ok()) << text << (r.ok() ? "" : r.error());
  }
  for (const char* bad : {"local_planner:\n  slope_free_way_lag_s: 1.01\n",
                          "local_planner:\n  slope_free_way_lag_s: -1.01\n",
                          "local_planner:\n  slope_free_way_lag_s: .nan\n"}) {
    EXPECT_FALSE(parses(bad)) << bad;
  }
  LocalPlannerOptions o;
  o.control.slope_free_way_lag_s = 1.5;  // the planner's own check, for callers without a file
  LocalPlanner lp;
  EXPECT_FALSE(lp.init(o).ok());
}

// The band's sweep of the movers' way: 1 s by default (the config's and the planner's own
// default agree), off at 0, and the range checked on both sides in the file and in the planner.
TEST(ControllerOptionsTurns, MoverSweepReachesTheBandWithinItsRange) {
  EXPECT_DOUBLE_EQ(
      controller_options(service::Config{}, Mode::kNavigate).local_planner.band_mover_sweep_s, 1.0);
  EXPECT_DOUBLE_EQ(LocalPlannerOptions{}.band_mover_sweep_s, 1.0);
  for (const double s : {0.0, 0.5, 5.0}) {
    const std::string text = "local_planner:\n  mover_sweep_s: " + std::to_string(s) + "\n";
    const auto o = controller_options(parse_ok(text), Mode::kNavigate).local_planner;
    EXPECT_DOUBLE_EQ(o.band_mover_sweep_s, s) << text;
    LocalPlanner lp;
    const auto r = lp.init(o);
    EXPECT_TRUE(r.ok()) << text << (r.ok() ? "" : r.error());
  }
  for (const char* bad :
       {"local_planner:\n  mover_sweep_s: -0.01\n", "local_planner:\n  mover_sweep_s: 5.01\n",
        "local_planner:\n  mover_sweep_s: .nan\n"}) {
    EXPECT_FALSE(parses(bad)) << bad;
  }
  for (const double bad : {-0.01, std::numeric_limits<double>::infinity()}) {
    LocalPlannerOptions o;
    o.band_mover_sweep_s = bad;
    LocalPlanner lp;
    EXPECT_FALSE(lp.init(o).ok()) << bad;
  }
}

}  // namespace
}  // namespace incline::core::controller
