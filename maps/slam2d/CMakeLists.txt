# 2D laser SLAM: correlative scan matching, pose graph, Sparse Pose Adjustment, the relation
# metric, and the occupancy grid from scans at known poses.
incline_library(NAME incline_maps_slam2d
  SOURCES scan_points.cpp correlation_grid.cpp scan_matcher.cpp pose_graph.cpp slam2d.cpp
          relation_metric.cpp grid_builder.cpp offline_slam.cpp
  LIBS incline_core_common incline_maps_grid incline_maps_carmen Eigen3::Eigen)
incline_app_link(incline_maps_slam2d)

incline_test(NAME maps_slam2d_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/slam2d_test.cpp
             LIBS incline_maps_slam2d)
incline_test(NAME maps_slam2d_metric_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/slam2d_metric_test.cpp
             LIBS incline_maps_slam2d)
# Full runs on the real logs (a few seconds each in RelWithDebInfo; far longer under the
# sanitizers, which skip the slow label).
incline_test(NAME maps_slam2d_data_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/slam2d_data_test.cpp
             LIBS incline_maps_slam2d LABELS slow)
# The `incline slam` command as a user runs it.
incline_test(NAME maps_slam2d_cli_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/slam2d_cli_test.cpp
             LIBS incline_maps_slam2d nlohmann_json::nlohmann_json)
if(TARGET maps_slam2d_cli_test)
  target_compile_definitions(maps_slam2d_cli_test PRIVATE INCLINE_BINARY="$<TARGET_FILE:incline>")
  add_dependencies(maps_slam2d_cli_test incline)
endif()

incline_bench(NAME slam2d_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/slam2d_bench.cpp
              LIBS incline_maps_slam2d)
# SLAM on the simulated café's mapping tour, through the real drivers (loopback).
incline_test(NAME maps_slam2d_cafe_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/slam2d_cafe_test.cpp
             LIBS incline_maps_slam2d incline_drivers_sim LABELS slow)
