# Plots as SVG text (pure functions of their data: no engine, no HTTP, no JSON): spectra, time
# series and points with error bars. The lowest layer beside the engine: the engine's study
# programs (engine/bench) and the server both draw with it, and it depends on neither.
add_library(sandpile_plot STATIC svg_plot.cpp)
target_include_directories(sandpile_plot PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
