# The browser view under /ui/ (docs/ui.md): an HTML shell, one script and one style sheet
# (assets/), and the job-spec and sweep examples of api/examples/, all embedded in the binary
# so that nothing is loaded from outside (offline, a cluster without internet). embed.cmake
# writes them into one generated source as raw string literals; ui_assets.cpp serves them by
# path with the security headers (a Content-Security-Policy of the server's own files only).
file(GLOB UI_ASSET_FILES CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/assets/*)
file(GLOB UI_EXAMPLE_FILES CONFIGURE_DEPENDS ${PROJECT_SOURCE_DIR}/api/examples/*.json)
set(UI_EMBEDDED ${CMAKE_CURRENT_BINARY_DIR}/ui_embedded.cpp)
add_custom_command(
  OUTPUT ${UI_EMBEDDED}
  COMMAND ${CMAKE_COMMAND} -DASSET_DIR=${CMAKE_CURRENT_SOURCE_DIR}/assets
          -DEXAMPLE_DIR=${PROJECT_SOURCE_DIR}/api/examples -DOUTPUT=${UI_EMBEDDED}
          -P ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  DEPENDS ${UI_ASSET_FILES} ${UI_EXAMPLE_FILES} ${CMAKE_CURRENT_SOURCE_DIR}/embed.cmake
  COMMENT "Embedding the browser view and the examples"
  VERBATIM)
add_library(sandpile_ui STATIC ui_assets.cpp ${UI_EMBEDDED})
target_include_directories(sandpile_ui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_ui PRIVATE nlohmann_json::nlohmann_json)
