# The job-spec layer: JSON job specs <-> the engine's JobConfig (the only JSON of specs), the
# sweep request (grid, seeds, cost) and the per-job resource caps.
add_library(sandpile_jobspec STATIC jobspec.cpp jobspec_fields.cpp sweep.cpp job_limits.cpp)
target_include_directories(sandpile_jobspec PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_jobspec PUBLIC sandpile_engine nlohmann_json::nlohmann_json)
