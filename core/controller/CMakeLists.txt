# core/controller: the wiring of the robot — the control-thread stages on the executive, the
# map/plan thread's workers, the service thread, the loopback runs (nav, map, demo) and the
# service (`incline run`). All cross-thread traffic goes through rt/ queues and mailboxes.
incline_library(NAME incline_core_controller
                SOURCES options.cpp map_bundle.cpp mapping_setup.cpp mapping_profile.cpp control_loop.cpp plan_worker.cpp
                        log_format.cpp nav_run.cpp map_run.cpp run_picture.cpp service_run.cpp
                LIBS incline_core_common incline_core_localization incline_core_local_planner
                     incline_core_navigator incline_core_planning incline_core_safety
                     incline_core_service incline_drivers_sim incline_drivers_segway
                     incline_drivers_hokuyo incline_drivers_rgbd incline_maps_costmap
                     incline_maps_grid incline_maps_octree incline_maps_slam2d incline_maps_traverse incline_rt incline_rt_profile nlohmann_json::nlohmann_json
                     yaml-cpp PkgConfig::CAIRO)
incline_app_link(incline_core_controller)

# End-to-end scenarios (tests/integration). The allocation hook is linked so the control
# thread's zero-allocation claim is checked, not assumed.
incline_test(NAME integration_nav_test SOURCES ${PROJECT_SOURCE_DIR}/tests/integration/nav_test.cpp
             LIBS incline_core_controller incline_rt_alloc_hook TIMEOUT 600)
# `incline profile --load mapping` underneath (real time: a 2 s run).
incline_test(NAME integration_mapping_profile_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/integration/mapping_profile_test.cpp
             LIBS incline_core_controller incline_rt_alloc_hook TIMEOUT 120)
# `incline run` as systemd runs it (spawns the binary; real time, so labelled slow).
incline_test(NAME integration_service_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/integration/service_test.cpp
             LIBS incline_core_controller nlohmann_json::nlohmann_json LABELS slow TIMEOUT 300)
if(TARGET integration_service_test)
  target_compile_definitions(integration_service_test PRIVATE
    INCLINE_BINARY="$<TARGET_FILE:incline>")
  add_dependencies(integration_service_test incline)
endif()

# Seeds 1–20 of every café task (issue 9's targets; docs/benchmarks.md).
incline_bench(NAME controller_nav_seeds_bench
              SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/nav_seeds_bench.cpp
              LIBS incline_core_controller incline_rt_alloc_hook)

# The plan worker's anytime improvement (margin, deferral, preemption across threads).
incline_test(NAME core_controller_plan_worker_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/controller_plan_worker_test.cpp
             LIBS incline_core_controller)

# The configuration's mapping onto the modules' options.
incline_test(NAME core_controller_options_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/controller_options_test.cpp
             LIBS incline_core_controller)
