# One GoogleTest executable per *_test.cpp file, so a suite builds and fails on its own.
include(GoogleTest)
file(GLOB TEST_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*_test.cpp)
foreach(src ${TEST_SOURCES})
  get_filename_component(name ${src} NAME_WE)
  add_executable(${name} ${src})
  target_link_libraries(${name} PRIVATE sandpile_engine sandpile_jobspec sandpile_store sandpile_plot sandpile_sweeps sandpile_api
                        GTest::gtest_main)
  target_compile_definitions(${name} PRIVATE
    SANDPILE_SOURCE_DIR="${PROJECT_SOURCE_DIR}" SANDPILE_BIN_DIR="${CMAKE_BINARY_DIR}/bin")
  # *_validation_test.cpp: the long studies, left out of the default suite (scripts/test.sh).
  if(name MATCHES "_validation_test$")
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS validation TIMEOUT 1800)
  else()
    gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES LABELS unit)
  endif()
endforeach()
# The integration suites run the real programs.
add_dependencies(server_test sandpile-server)
add_dependencies(durability_test sandpile-server)
add_dependencies(http_limits_test sandpile-server)
add_dependencies(client_test sandpile-server sandpile-client)
add_dependencies(python_example_test sandpile-server)  # examples/python against the real server
add_dependencies(accuracy_program_test sandpile-accuracy)

# The SLURM path of a sweep, on a real single-node SLURM started by the test (root only;
# skipped otherwise). Runs in the default suite: CI runs as root.
add_test(NAME slurm_sweep COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/slurm_sweep_test.sh ${CMAKE_BINARY_DIR}/bin)
set_tests_properties(slurm_sweep PROPERTIES LABELS "slurm" SKIP_RETURN_CODE 77 TIMEOUT 600)
add_dependencies(sweep_server_test sandpile-server)
add_dependencies(limits_server_test sandpile-server)
add_dependencies(ui_browser_test sandpile-server)  # and chromium-headless-shell (scripts/install-deps.sh)
add_dependencies(storage_faults_test sandpile-server)
add_dependencies(study_test sandpile-server sandpile-study)
add_dependencies(study_sensitivity_test sandpile-study)
add_dependencies(sleep_study_test sandpile-sleep-study)
# and its pure helpers in process (the cost of a resumed child)
target_sources(study_test PRIVATE ${PROJECT_SOURCE_DIR}/client/study_files.cpp ${PROJECT_SOURCE_DIR}/client/study_runs.cpp)
target_include_directories(study_test PRIVATE ${PROJECT_SOURCE_DIR}/client)
target_link_libraries(study_test PRIVATE sandpile_http_client)  # to dismiss a sweep by hand
# The report's statistics and their calibration (client/study_stats.h), in process.
target_sources(study_stats_test PRIVATE ${PROJECT_SOURCE_DIR}/client/study_stats.cpp)
target_include_directories(study_stats_test PRIVATE ${PROJECT_SOURCE_DIR}/client)

# GuardedServer (server/http/guarded_server.h) against the cpp-httplib it reaches into, below the
# library's public API: links the HTTP layer and the library itself (pkg-config, as server/http).
pkg_check_modules(TEST_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
target_link_libraries(guarded_server_test PRIVATE sandpile_http PkgConfig::TEST_HTTPLIB)
