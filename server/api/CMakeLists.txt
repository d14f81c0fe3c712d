# The HTTP API's handlers (api/openapi.yaml at the top of the tree is their contract): plain
# ApiRequest -> ApiResponse functions over the store, the runner and the sweep service, with
# no HTTP library.
add_library(sandpile_api STATIC api_handlers.cpp api_outputs.cpp api_sweeps.cpp api_support.cpp api_storage.cpp)
target_include_directories(sandpile_api PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_api PUBLIC sandpile_store sandpile_runner sandpile_jobspec sandpile_plot sandpile_sweeps)
# The browser view's pages and files under /ui/ (server/ui, docs/ui.md), served by api_ui.cpp.
target_sources(sandpile_api PRIVATE api_ui.cpp)
target_link_libraries(sandpile_api PUBLIC sandpile_ui)
# GET /openapi.yaml (api_openapi.cpp): api/openapi.yaml built in, regenerated when it changes.
set(OPENAPI_HEADER ${CMAKE_CURRENT_BINARY_DIR}/generated/openapi_yaml.h)
add_custom_command(OUTPUT ${OPENAPI_HEADER}
  COMMAND ${CMAKE_COMMAND} -DINPUT=${PROJECT_SOURCE_DIR}/api/openapi.yaml -DOUTPUT=${OPENAPI_HEADER}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/openapi_embed.cmake
  DEPENDS ${PROJECT_SOURCE_DIR}/api/openapi.yaml ${CMAKE_CURRENT_SOURCE_DIR}/openapi_embed.cmake
  COMMENT "Embedding api/openapi.yaml")
target_sources(sandpile_api PRIVATE api_openapi.cpp ${OPENAPI_HEADER})
target_include_directories(sandpile_api PRIVATE ${CMAKE_CURRENT_BINARY_DIR}/generated)
