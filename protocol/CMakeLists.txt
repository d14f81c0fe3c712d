# The HTTP API's request/response types (job status, status and problem documents,
# a job's cost from its results; api/openapi.yaml), shared by the server and the client: only nlohmann::json, so the client
# links this and no server library (engine <- server <- client, nothing pointing up).
add_library(sandpile_protocol STATIC job_document.cpp job_cost.cpp)
target_include_directories(sandpile_protocol PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_protocol PUBLIC nlohmann_json::nlohmann_json)
