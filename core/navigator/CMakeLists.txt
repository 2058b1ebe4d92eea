# core/navigator: the mission state machine (pure, real-time safe).
incline_library(NAME incline_core_navigator SOURCES navigator.cpp LIBS incline_core_common)
incline_test(NAME core_navigator_test SOURCES ${PROJECT_SOURCE_DIR}/tests/core/navigator_test.cpp
             LIBS incline_core_navigator incline_rt_alloc_hook)
