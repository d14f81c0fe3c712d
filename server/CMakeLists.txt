# The job-spec layer: JSON job specs <-> the engine's JobConfig (the only JSON of specs).
add_library(sandpile_jobspec STATIC jobspec.cpp sweep.cpp job_limits.cpp)
target_include_directories(sandpile_jobspec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_jobspec PUBLIC sandpile_engine nlohmann_json::nlohmann_json)

# A job's outputs as JSON and CSV (results.json, spectrum), shared by sandpile-run and the server.
add_library(sandpile_results STATIC analysis_output.cpp job_results.cpp)
target_link_libraries(sandpile_results PUBLIC sandpile_jobspec)

# sandpile-run: one job spec, no server.
add_executable(sandpile-run run_main.cpp)
target_link_libraries(sandpile-run PRIVATE sandpile_results)

# The job runner: a worker pool of its own running jobs from the store.
add_library(sandpile_runner STATIC job_runner.cpp)
target_link_libraries(sandpile_runner PUBLIC sandpile_store sandpile_results)
find_package(Threads REQUIRED)
target_link_libraries(sandpile_runner PUBLIC Threads::Threads)

# sandpile-server: HTTP API + store + runner.
add_executable(sandpile-server server_main.cpp)
target_link_libraries(sandpile-server PRIVATE sandpile_http sandpile_runner)

# The job store: jobs, history, checkpoints and outputs in one SQLite file (sqlite3 only here).
add_library(sandpile_store STATIC job_store.cpp job_store_schema.cpp)
target_include_directories(sandpile_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_store PUBLIC sandpile_engine sandpile_protocol PRIVATE SQLite::SQLite3)

# The HTTP API (api/openapi.yaml): the handlers (api_*.cpp, no HTTP library) and the
# cpp-httplib adapter (http_api.cpp, the only file with httplib.h; Debian's compiled library,
# found with pkg-config).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(sandpile_api STATIC api_handlers.cpp api_outputs.cpp api_sweeps.cpp api_support.cpp)
target_include_directories(sandpile_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_api PUBLIC sandpile_store sandpile_runner sandpile_jobspec sandpile_plot sandpile_sweeps)
add_library(sandpile_http STATIC http_api.cpp)
target_link_libraries(sandpile_http PUBLIC sandpile_api PRIVATE PkgConfig::HTTPLIB)

# Sweeps on the store and the runner: status, dismissal, results pooled over replicas, plots.
add_library(sandpile_sweeps STATIC sweep_service.cpp sweep_results.cpp sweep_t_star.cpp)
target_link_libraries(sandpile_sweeps PUBLIC sandpile_runner sandpile_plot)

# sandpile-sweep: export a sweep to SLURM, import its results (docs/sweeps.md).
add_executable(sandpile-sweep sweep_main.cpp)
target_link_libraries(sandpile-sweep PRIVATE sandpile_store sandpile_results)

# sandpile-cost-bench: the cost model's estimate of a spec against the job run in-process
# (peak particles, particle-steps, peak resident memory); docs/reliability.md "Input limits".
add_executable(sandpile-cost-bench cost_bench_main.cpp)
target_link_libraries(sandpile-cost-bench PRIVATE sandpile_jobspec)

# sandpile-klr-breakdown: T_a of k_l, k_r over four particle sets (observables.k_lr_counts and
# its two criteria apart) on one spec; docs/model.md "What k_l and k_r count".
add_executable(sandpile-klr-breakdown klr_breakdown_main.cpp)
target_link_libraries(sandpile-klr-breakdown PRIVATE sandpile_jobspec)
