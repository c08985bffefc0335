cmake_minimum_required(VERSION 3.22)
project(posegraph VERSION 0.1.0 LANGUAGES CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(POSEGRAPH_WERROR "Treat warnings as errors" OFF)
option(POSEGRAPH_BUILD_TESTS "Build the unit and integration tests" ON)
option(POSEGRAPH_BUILD_BENCH "Build the Google Benchmark programs" ON)

include(GNUInstallDirs)
include(cmake/PosegraphHelpers.cmake)

# One place for warnings and code generation flags; toolchain files hold none.
add_library(posegraph_flags INTERFACE)
target_compile_options(posegraph_flags INTERFACE
  -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic -Wconversion -Wno-sign-conversion
  # Bit-identical results across builds and architectures: no fused multiply-add contraction.
  -ffp-contract=off
  $<$<BOOL:${POSEGRAPH_WERROR}>:-Werror>)

find_package(PkgConfig REQUIRED)
find_package(OpenCV 4 REQUIRED COMPONENTS core imgproc imgcodecs videoio)
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(CLI11 CONFIG REQUIRED)
find_package(Threads REQUIRED)

add_subdirectory(algo)
add_subdirectory(cli)
# The hardware layer; libcamera and libgpiod are optional (stub backends without them, which
# report "not built with libcamera/libgpiod").
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
pkg_check_modules(LIBGPIOD IMPORTED_TARGET libgpiod)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_subdirectory(hal)
add_subdirectory(daemon)
add_subdirectory(systemd)

if(POSEGRAPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(POSEGRAPH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
