# drivers/sim: the simulated building and robot that the real drivers talk to (loopback mode).
incline_library(NAME incline_drivers_sim
                SOURCES world.cpp world_truth.cpp noise.cpp raycaster.cpp laser_model.cpp depth_model.cpp
                        terrain.cpp collision.cpp robot_model.cpp task.cpp teleop.cpp
                        sim_rmp100.cpp sim_utm30lx.cpp sim_depth_camera.cpp loopback.cpp
                        world_render.cpp
                LIBS incline_core_common incline_maps_grid incline_rt incline_drivers_can
                     incline_drivers_segway incline_drivers_hokuyo incline_drivers_rgbd yaml-cpp
                     Eigen3::Eigen Threads::Threads PkgConfig::CAIRO)
incline_app_link(incline_drivers_sim)
incline_test(NAME sim_world_test SOURCES ${PROJECT_SOURCE_DIR}/tests/sim/world_test.cpp
             LIBS incline_drivers_sim)
incline_test(NAME sim_raycast_test SOURCES ${PROJECT_SOURCE_DIR}/tests/sim/raycast_test.cpp
             LIBS incline_drivers_sim)
incline_test(NAME sim_robot_test SOURCES ${PROJECT_SOURCE_DIR}/tests/sim/robot_test.cpp
             LIBS incline_drivers_sim)
incline_test(NAME sim_task_test SOURCES ${PROJECT_SOURCE_DIR}/tests/sim/task_test.cpp
             LIBS incline_drivers_sim)
incline_test(NAME sim_loopback_test SOURCES ${PROJECT_SOURCE_DIR}/tests/sim/loopback_test.cpp
             LIBS incline_drivers_sim)
incline_test(NAME sim_tour_test SOURCES ${PROJECT_SOURCE_DIR}/tests/sim/tour_test.cpp
             LIBS incline_drivers_sim LABELS slow)
incline_bench(NAME sim_raycast_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/sim_raycast_bench.cpp
              LIBS incline_drivers_sim)
incline_bench(NAME sim_loopback_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/sim_loopback_bench.cpp
              LIBS incline_drivers_sim)
if(INCLINE_BUILD_TESTS)
  add_test(NAME sim_cli_world
           COMMAND sh ${PROJECT_SOURCE_DIR}/tests/sim/cli_world_test.sh $<TARGET_FILE:incline>
                   ${PROJECT_SOURCE_DIR} ${CMAKE_BINARY_DIR}/tests/sim_cli)
  set_tests_properties(sim_cli_world PROPERTIES TIMEOUT 60)
endif()
