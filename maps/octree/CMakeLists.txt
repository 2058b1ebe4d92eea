# maps/octree: the 3D OctoMap of the paper's Sec. IV-A, fast cloud insertion, the frame queue.
incline_library(NAME incline_maps_octree
                SOURCES octree_map.cpp scan_integrator.cpp cloud_queue.cpp octree_mapper.cpp
                LIBS incline_core_common incline_rt incline_octomap Eigen3::Eigen)
incline_test(NAME maps_octree_test SOURCES ${PROJECT_SOURCE_DIR}/tests/maps/octree_test.cpp
             LIBS incline_maps_octree)
incline_bench(NAME octree_bench SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/octree_bench.cpp
              LIBS incline_maps_octree incline_drivers_sim)
