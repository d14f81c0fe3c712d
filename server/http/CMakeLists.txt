# The HTTP layer: the cpp-httplib adapter over the handlers (http_api.cpp), the one class that
# uses cpp-httplib below its public API (guarded_server.cpp; tests/guarded_server_test.cpp pins
# what it relies on), and the connections (connection_pool.cpp, no HTTP library). cpp-httplib
# is Debian's compiled library, found with pkg-config.
pkg_check_modules(HTTPLIB REQUIRED IMPORTED_TARGET cpp-httplib)
add_library(sandpile_http STATIC http_api.cpp guarded_server.cpp connection_pool.cpp)
target_include_directories(sandpile_http PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(sandpile_http PUBLIC sandpile_api PRIVATE PkgConfig::HTTPLIB)
