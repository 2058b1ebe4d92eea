# maps/traverse: multi-layer maps and the traversable map (the paper's Sec. IV-B), the
# height-map method for comparison, map directory outputs, scoring against a world's truth.
incline_library(NAME incline_maps_traverse
                SOURCES voxel_columns.cpp traversable_map.cpp map_outputs.cpp
                LIBS incline_core_common incline_maps_grid incline_maps_distance incline_octomap
                     PkgConfig::CAIRO)
# Scoring needs the simulated world's truth; kept apart so the robot's library does not.
incline_library(NAME incline_maps_traverse_eval SOURCES traverse_score.cpp
                LIBS incline_maps_traverse incline_drivers_sim)
incline_app_link(incline_maps_traverse_eval incline_maps_octree)
incline_test(NAME maps_traverse_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/traverse_test.cpp
             LIBS incline_maps_traverse_eval incline_maps_octree)
incline_test(NAME maps_traverse_cli_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/traverse_cli_test.cpp
             LIBS incline_maps_traverse incline_maps_octree nlohmann_json::nlohmann_json)
if(TARGET maps_traverse_cli_test)
  target_compile_definitions(maps_traverse_cli_test PRIVATE INCLINE_BINARY="$<TARGET_FILE:incline>")
  add_dependencies(maps_traverse_cli_test incline)
endif()
incline_test(NAME maps_traverse_cafe_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/traverse_cafe_test.cpp
             LIBS incline_maps_traverse_eval incline_maps_octree nlohmann_json::nlohmann_json
             LABELS slow)
if(TARGET maps_traverse_cafe_test)
  target_compile_definitions(maps_traverse_cafe_test PRIVATE INCLINE_BINARY="$<TARGET_FILE:incline>")
  add_dependencies(maps_traverse_cafe_test incline)
endif()
incline_bench(NAME traverse_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/traverse_bench.cpp
              LIBS incline_maps_traverse incline_maps_octree incline_drivers_sim)
incline_test(NAME maps_traverse_robustness_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/traverse_robustness_test.cpp
             LIBS incline_maps_traverse_eval incline_maps_octree LABELS slow)
