# A job's outputs as JSON and CSV (results.json, spectrum), shared by sandpile-run and the server.
add_library(sandpile_results STATIC analysis_output.cpp job_results.cpp)
target_include_directories(sandpile_results PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_results PUBLIC sandpile_jobspec)
