# The engine: all physics and analysis; no HTTP, JSON or SQLite in here.
file(GLOB ENGINE_SOURCES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
add_library(sandpile_engine STATIC ${ENGINE_SOURCES})
target_include_directories(sandpile_engine PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(sandpile_engine PUBLIC Eigen3::Eigen PRIVATE PkgConfig::FFTW3)
# Four-lane (AVX) values live only inside code compiled for the "avx" target and never cross
# a call, so GCC's note that passing them would change the ABI is moot there.
set_source_files_properties(src/contact_law_table.cpp PROPERTIES COMPILE_OPTIONS -Wno-psabi)

add_executable(sandpile-bench bench/bench_main.cpp)
target_link_libraries(sandpile-bench PRIVATE sandpile_engine)

add_executable(sandpile-analysis-bench bench/analysis_bench_main.cpp)
target_link_libraries(sandpile-analysis-bench PRIVATE sandpile_engine)

# sandpile-accuracy: accuracy against cost per integrator x dt (docs/accuracy-cost.md); it
# draws its plots with the project's SVG writer (plot/svg_plot, below the engine's tools and the server).
add_executable(sandpile-accuracy bench/accuracy_main.cpp)
target_link_libraries(sandpile-accuracy PRIVATE sandpile_engine sandpile_plot)

# sandpile-stability-plots: the curves of docs/stability.md.
add_executable(sandpile-stability-plots bench/stability_plots_main.cpp)
target_link_libraries(sandpile-stability-plots PRIVATE sandpile_engine sandpile_plot)

# sandpile-sleep-bench: sleeping / awake, simulated time per wall second (docs/performance.md "Sleeping").
add_executable(sandpile-sleep-bench bench/sleep_bench_main.cpp)
target_link_libraries(sandpile-sleep-bench PRIVATE sandpile_engine)

# sandpile-sleep-study: sleeping's accuracy cost, resumable, its CSVs under docs/sleeping/.
add_executable(sandpile-sleep-study bench/sleep_study_main.cpp bench/sleep_study_report.cpp)
target_link_libraries(sandpile-sleep-study PRIVATE sandpile_engine)

# sandpile-sleep-drops: single drops on the same pile, awake against sleeping variants, paired
# (docs/sleeping.md "Mechanism").
add_executable(sandpile-sleep-drops bench/sleep_drops_main.cpp)
target_link_libraries(sandpile-sleep-drops PRIVATE sandpile_engine)

# sandpile-pile-drift: the fed pile preparation's survey over time, to choose its tolerances
# (docs/model.md "The initial pile").
add_executable(sandpile-pile-drift bench/pile_drift_main.cpp)
target_link_libraries(sandpile-pile-drift PRIVATE sandpile_engine)
