# The cpp-httplib adapter over the handlers (http_api.cpp, the only file of the server with
# httplib.h; Debian's compiled library, found with pkg-config).
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(sandpile_http STATIC http_api.cpp)
target_include_directories(sandpile_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_http PUBLIC sandpile_api PRIVATE PkgConfig::HTTPLIB)
