# The job store: jobs, history, checkpoints and outputs in one SQLite file (sqlite3 only here).
add_library(sandpile_store STATIC job_store.cpp job_store_sweeps.cpp job_store_outputs.cpp job_store_schema.cpp
            storage_health.cpp)
target_include_directories(sandpile_store PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_store PUBLIC sandpile_engine sandpile_protocol PRIVATE SQLite::SQLite3)
