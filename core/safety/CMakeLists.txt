# core/safety: the safety supervisor, last stage of the control cycle (pure, real-time safe).
incline_library(NAME incline_core_safety SOURCES safety_supervisor.cpp)
incline_test(NAME core_safety_test SOURCES ${PROJECT_SOURCE_DIR}/tests/core/safety_test.cpp
             LIBS incline_core_safety incline_rt_alloc_hook)
