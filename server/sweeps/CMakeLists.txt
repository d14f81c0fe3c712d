# Sweeps on the store and the runner: status, dismissal, results pooled over replicas, plots.
add_library(sandpile_sweeps STATIC sweep_service.cpp sweep_results.cpp sweep_t_star.cpp)
target_include_directories(sandpile_sweeps PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_sweeps PUBLIC sandpile_runner sandpile_plot)
