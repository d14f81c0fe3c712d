# The job runner: a worker pool of its own running jobs from the store.
find_package(Threads REQUIRED)
add_library(sandpile_runner STATIC job_runner.cpp)
target_include_directories(sandpile_runner PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_runner PUBLIC sandpile_store sandpile_results Threads::Threads)
