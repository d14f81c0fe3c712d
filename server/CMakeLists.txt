# The job service, one folder per library (each gives its folder as a PUBLIC include directory,
# so "job_store.h"-style includes work wherever the library is linked). The layers, bottom up:
#   spec/    sandpile_jobspec  the JSON job spec <-> JobConfig, the sweep request, the per-job caps
#   results/ sandpile_results  a job's outputs as JSON and CSV (shared with sandpile-run)
#   store/   sandpile_store    jobs, history, checkpoints, outputs, sweeps in one SQLite file
#   runner/  sandpile_runner   the worker pool running jobs from the store
#   sweeps/  sandpile_sweeps   sweeps on the store and the runner: status, pooled results, plots
#   ui/      sandpile_ui       the browser view's pages and files, embedded (docs/ui.md)
#   api/     sandpile_api      the HTTP API's handlers as plain functions (no HTTP library)
#   http/    sandpile_http     the cpp-httplib adapter and the connection handling
# The programs that are not the server (sandpile-run, sandpile-sweep, the cost and k_l/k_r
# benches) are in tools/.
add_subdirectory(spec)
add_subdirectory(results)
add_subdirectory(store)
add_subdirectory(runner)
add_subdirectory(sweeps)
add_subdirectory(ui)
add_subdirectory(api)
add_subdirectory(http)

# sandpile-server: HTTP API + store + runner.
add_executable(sandpile-server server_main.cpp)
target_link_libraries(sandpile-server PRIVATE sandpile_http sandpile_runner)
