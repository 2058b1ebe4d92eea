# core/local_planner: elastic band, differential-drive band controller, rotation recovery and
# the LocalPlanner that combines them. Real-time safe after init.
incline_library(NAME incline_core_local_planner
                SOURCES elastic_band.cpp band_controller.cpp rotation_recovery.cpp
                        local_planner.cpp keep_clear.cpp obstacle_tracker.cpp free_way.cpp
                LIBS incline_core_common incline_maps_costmap incline_maps_distance)
incline_test(NAME core_local_planner_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/local_planner_test.cpp
             LIBS incline_core_local_planner)
incline_test(NAME core_obstacle_tracker_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/obstacle_tracker_test.cpp
             LIBS incline_core_local_planner)
incline_test(NAME core_local_planner_realtime_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/local_planner_realtime_test.cpp
             LIBS incline_core_local_planner incline_rt incline_rt_alloc_hook)
incline_bench(NAME local_planner_bench
              SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/local_planner_bench.cpp
              LIBS incline_core_local_planner)
