# core/planning: the global planner (VSS-RRT, Sec. V-A of the paper) and its baselines, the
# footprint configuration space they share, and the reference grid searches for benchmarks.
incline_library(NAME incline_core_planning
                SOURCES footprint_map.cpp nearest_index.cpp path_smoother.cpp global_planner.cpp
                        grid_search.cpp movingai_map.cpp length_bound.cpp
                        crossing_bound.cpp route_time.cpp mover_way.cpp
                LIBS incline_core_common incline_maps_grid incline_maps_distance)
incline_app_link(incline_core_planning)

incline_test(NAME core_planning_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/planning_test.cpp
                     ${PROJECT_SOURCE_DIR}/tests/core/planning_harness_test.cpp
             LIBS incline_core_planning incline_drivers_sim)
incline_test(NAME core_planning_route_time_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/planning_route_time_test.cpp
             LIBS incline_core_planning)
incline_test(NAME core_planning_mover_way_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/planning_mover_way_test.cpp
             LIBS incline_core_planning)
incline_test(NAME core_planning_alloc_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/planning_alloc_test.cpp
             LIBS incline_core_planning incline_drivers_sim incline_rt incline_rt_alloc_hook)

# OMPL is an optional, bench-only peer (find_package(ompl) is QUIET at the top level). Its
# config also lists boost_serialization/filesystem/system and ode development libraries that
# Debian's libompl-dev does not pull in; libompl.so carries its own runtime dependencies, so
# only it is linked.
set(_planning_have_ompl OFF)
if(ompl_FOUND OR OMPL_FOUND)
  find_library(INCLINE_OMPL_LIBRARY NAMES ompl HINTS ${OMPL_LIBRARY_DIRS})
  if(INCLINE_OMPL_LIBRARY)
    set(_planning_have_ompl ON)
  endif()
endif()
incline_bench(NAME mover_way_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/mover_way_bench.cpp
              LIBS incline_core_planning)
incline_bench(NAME planning_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/planning_bench.cpp
              LIBS incline_core_planning incline_drivers_sim)
if(TARGET planning_bench AND _planning_have_ompl)
  target_compile_definitions(planning_bench PRIVATE INCLINE_HAVE_OMPL=1)
  target_include_directories(planning_bench SYSTEM PRIVATE ${OMPL_INCLUDE_DIRS})
  target_link_libraries(planning_bench PRIVATE ${INCLINE_OMPL_LIBRARY})
endif()

# The `incline plan` command as a user runs it.
incline_test(NAME core_planning_cli_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/planning_cli_test.cpp
             LIBS incline_maps_grid nlohmann_json::nlohmann_json)
if(TARGET core_planning_cli_test)
  target_compile_definitions(core_planning_cli_test PRIVATE INCLINE_BINARY="$<TARGET_FILE:incline>")
  add_dependencies(core_planning_cli_test incline)
endif()
