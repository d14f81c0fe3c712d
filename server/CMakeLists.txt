# The job-spec layer: JSON job specs <-> the engine's JobConfig (the only JSON of specs).
add_library(sandpile_jobspec STATIC jobspec.cpp)
target_include_directories(sandpile_jobspec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_jobspec PUBLIC sandpile_engine nlohmann_json::nlohmann_json)

# sandpile-run: one job spec, no server.
add_executable(sandpile-run run_main.cpp analysis_output.cpp)
target_link_libraries(sandpile-run PRIVATE sandpile_jobspec)
