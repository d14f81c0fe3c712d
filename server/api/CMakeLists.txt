# The HTTP API's handlers (api/openapi.yaml at the top of the tree is their contract): plain
# ApiRequest -> ApiResponse functions over the store, the runner and the sweep service, with
# no HTTP library.
add_library(sandpile_api STATIC api_handlers.cpp api_outputs.cpp api_sweeps.cpp api_support.cpp api_storage.cpp)
target_include_directories(sandpile_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_api PUBLIC sandpile_store sandpile_runner sandpile_jobspec sandpile_plot sandpile_sweeps)
# The browser view's pages and files under /ui/ (server/ui, docs/ui.md), served by api_ui.cpp.
target_sources(sandpile_api PRIVATE api_ui.cpp)
target_link_libraries(sandpile_api PUBLIC sandpile_ui)
