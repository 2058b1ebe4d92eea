# core/localization: AMCL (particle filter localization on a known map). Real-time safe after
# init; see amcl.h.
incline_library(NAME incline_core_localization
                SOURCES motion_model.cpp likelihood_field.cpp kld_sampling.cpp
                        low_variance_resampler.cpp amcl.cpp log_localizer.cpp
                LIBS incline_core_common incline_maps_grid incline_maps_distance incline_maps_carmen
                     Eigen3::Eigen)
incline_app_link(incline_core_localization)
incline_test(NAME core_localization_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/localization_test.cpp
             LIBS incline_core_localization)
incline_bench(NAME localization_bench
              SOURCES ${PROJECT_SOURCE_DIR}/tests/bench/localization_bench.cpp
              LIBS incline_core_localization incline_maps_carmen)
incline_test(NAME core_localization_csail_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/localization_csail_test.cpp
             LIBS incline_core_localization incline_maps_carmen LABELS slow)
incline_test(NAME core_localization_realtime_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/localization_realtime_test.cpp
             LIBS incline_core_localization incline_rt incline_rt_alloc_hook)
if(TARGET incline_drivers_sim)
  incline_test(NAME core_localization_cafe_test
               SOURCES ${PROJECT_SOURCE_DIR}/tests/core/localization_cafe_test.cpp
               LIBS incline_core_localization incline_maps_carmen incline_drivers_sim
               LABELS slow)
endif()
