cmake_minimum_required(VERSION 3.25)
project(sandpile VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)

# Warnings on. Floating-point contraction off: FMA contraction would make results depend on
# the CPU, and the engine promises bit-identical results for the same spec and seed.
# -fno-math-errno lets sqrt compile to one instruction; it changes no result.
add_compile_options(-Wall -Wextra -Wpedantic -ffp-contract=off -fno-math-errno)

option(SANDPILE_BUILD_TESTS "Build the GoogleTest suites" ON)
# AddressSanitizer + UndefinedBehaviorSanitizer on everything we compile, stopping at the first
# report (-fno-sanitize-recover): scripts/test-sanitize.sh builds the whole suite so in
# build-asan, and scripts/fuzz.sh runs the parsers' fuzz targets there. Debian's compiled
# cpp-httplib, sqlite3 and FFTW are not instrumented (their calls are, and ASan's allocator
# covers what they allocate).
option(SANDPILE_SANITIZE "Build with -fsanitize=address,undefined" OFF)
if(SANDPILE_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-sanitize-recover=all -fno-omit-frame-pointer -g1)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(Eigen3 3.4 REQUIRED NO_MODULE)
find_package(PkgConfig REQUIRED)
pkg_check_modules(FFTW3 REQUIRED IMPORTED_TARGET fftw3)
find_package(nlohmann_json 3.10 REQUIRED)
find_package(SQLite3 REQUIRED)

add_subdirectory(plot)
add_subdirectory(protocol)
add_subdirectory(engine)
add_subdirectory(server)
add_subdirectory(tools)
add_subdirectory(client)

if(SANDPILE_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
