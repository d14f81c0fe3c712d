# Programs beside the server: they link the job-spec, results and store libraries of server/,
# never its HTTP layer. Their binaries go to build/bin like every other program.

# sandpile-run: one job spec, no server.
add_executable(sandpile-run run_main.cpp)
target_link_libraries(sandpile-run PRIVATE sandpile_results)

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
