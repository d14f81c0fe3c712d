# sandpile-client: the command-line client of the job service. The API's types come from the
# protocol library (protocol/job_document.h) that the server uses too, not a copy, and no
# server library is linked; cpp-httplib (found with pkg-config, as in server/) appears in
# http_client.cpp alone.
pkg_check_modules(CLIENT_HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(sandpile_http_client STATIC http_client.cpp)
target_include_directories(sandpile_http_client PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_http_client PRIVATE PkgConfig::CLIENT_HTTPLIB)

add_executable(sandpile-client client_main.cpp client_commands.cpp client_wait.cpp client_output.cpp)
target_link_libraries(sandpile-client PRIVATE sandpile_http_client sandpile_protocol)

# sandpile-load-bench: keep-alive clients polling a running server (scripts/load-bench.sh).
find_package(Threads REQUIRED)
add_executable(sandpile-load-bench load_bench_main.cpp)
target_link_libraries(sandpile-load-bench PRIVATE sandpile_http_client Threads::Threads)

# sandpile-study: the paper's study through the API, part by part, and docs/reproduction.md
# from the committed results (client/study.h).
add_executable(sandpile-study study_main.cpp study_run.cpp study_series.cpp study_plan.cpp study_files.cpp study_runs.cpp study_report.cpp
               study_alpha.cpp study_a2d.cpp study_a2d_points.cpp study_avalanche.cpp study_fw_length.cpp study_modes.cpp study_stats.cpp study_sensitivity.cpp)
target_link_libraries(sandpile-study PRIVATE sandpile_http_client sandpile_protocol sandpile_plot sandpile_engine nlohmann_json::nlohmann_json)
