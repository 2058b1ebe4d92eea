# core/service: what runs around the control loop for the `incline run` service — the control
# socket (line protocol + poll()-based server), the status snapshot and command dispatch, the
# SIGTERM watcher and shutdown sequence, the configuration loader, and the run report writer.
include(GNUInstallDirs)

incline_library(NAME incline_core_service
                SOURCES control_protocol.cpp service_status.cpp control_server.cpp signals.cpp
                        report.cpp config.cpp
                LIBS incline_core_common incline_core_navigator incline_core_safety incline_rt
                     nlohmann_json::nlohmann_json yaml-cpp)
target_compile_definitions(incline_core_service PRIVATE
  INCLINE_INSTALLED_CONFIG_DIR="${CMAKE_INSTALL_FULL_DATADIR}/incline/config")
incline_app_link(incline_core_service)

incline_test(NAME core_service_protocol_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/service_protocol_test.cpp
             LIBS incline_core_service incline_rt_alloc_hook)
incline_test(NAME core_service_server_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/service_server_test.cpp
             LIBS incline_core_service)
incline_test(NAME core_service_report_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/service_report_test.cpp
             LIBS incline_core_service)
incline_test(NAME core_service_config_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/service_config_test.cpp
             LIBS incline_core_service)
# config/tasks/ checked against the spec and the café's ground truth.
incline_test(NAME core_service_tasks_test
             SOURCES ${PROJECT_SOURCE_DIR}/tests/core/service_tasks_test.cpp
             LIBS incline_drivers_sim incline_maps_distance yaml-cpp)
