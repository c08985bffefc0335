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
option(POSEGRAPH_FUZZ "Build the libFuzzer targets (tests/fuzz; clang, ASan+UBSan, own build folder)" OFF)

include(GNUInstallDirs)
include(cmake/PosegraphHelpers.cmake)
include(cmake/PosegraphLibrary.cmake)

# One place for warnings and code generation flags; toolchain files hold none.
add_library(posegraph_flags INTERFACE)
target_compile_options(posegraph_flags INTERFACE
  -Wall -Wextra -Wshadow -Wnon-virtual-dtor -Wpedantic -Wconversion -Wno-sign-conversion
  # Bit-identical results across builds and architectures: no fused multiply-add contraction.
  -ffp-contract=off
  $<$<BOOL:${POSEGRAPH_WERROR}>:-Werror>)

# The fuzz build instruments everything it links (scripts/fuzz.sh configures it).
if(POSEGRAPH_FUZZ)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "POSEGRAPH_FUZZ needs clang (libFuzzer): configure with CXX=clang++-14")
  endif()
  add_compile_options(-fsanitize=fuzzer-no-link,address,undefined -fno-sanitize-recover=undefined
                      -fno-omit-frame-pointer)
  add_link_options(-fsanitize=address,undefined)
endif()

find_package(PkgConfig REQUIRED)
# OpenCV is used only by the CLI, the file camera backend (hal/file) and some tests; algo and
# the rest of the daemon do without it. Natively it is required. A cross build (toolchains/)
# may lack it (Debian's libopencv-dev:arm64 does not co-install with the native one): then the
# file camera is a stub reporting "built without OpenCV", the CLI lacks render/track/demo, and
# the tests that need OpenCV are not built.
# POSEGRAPH_WITH_OPENCV=OFF builds natively as a cross build without OpenCV does (lean
# posegraphd, e.g. to measure what the ARM build's daemon holds in memory).
option(POSEGRAPH_WITH_OPENCV "Use OpenCV (file camera, CLI render/track/demo)" ON)
if(POSEGRAPH_WITH_OPENCV)
  find_package(OpenCV 4 QUIET COMPONENTS core imgproc imgcodecs videoio)
endif()
if(OpenCV_FOUND)
  set(POSEGRAPH_HAVE_OPENCV ON)
elseif(NOT CMAKE_CROSSCOMPILING AND POSEGRAPH_WITH_OPENCV)
  message(FATAL_ERROR "OpenCV 4 (core imgproc imgcodecs videoio) was not found. On Debian: "
    "apt-get install libopencv-dev (or run scripts/install-deps.sh); elsewhere set OpenCV_DIR "
    "to the folder holding OpenCVConfig.cmake.")
else()
  set(POSEGRAPH_HAVE_OPENCV OFF)
  message(STATUS "OpenCV 4 not found for ${CMAKE_SYSTEM_PROCESSOR}: the file camera is a stub; "
    "the posegraph CLI has no render/track/demo; the tests that need OpenCV are not built")
endif()
pkg_check_modules(TOMLPP REQUIRED IMPORTED_TARGET tomlplusplus)
find_package(Threads REQUIRED)

add_subdirectory(algo)
find_package(CLI11 CONFIG REQUIRED)  # header-only (Multi-Arch: foreign), also for cross builds
add_subdirectory(cli)
# systemd/ builds the installed default graph with `posegraph build`, which must run on the
# build machine: a cross build names a native posegraph here (graph files are the same on
# every architecture). scripts/cross-build.sh and scripts/package.sh pass it.
if(CMAKE_CROSSCOMPILING)
  set(POSEGRAPH_HOST_CLI "" CACHE FILEPATH "A native posegraph CLI to build the default graph with")
  if(POSEGRAPH_HOST_CLI)
    add_executable(posegraph_host IMPORTED)
    set_target_properties(posegraph_host PROPERTIES IMPORTED_LOCATION "${POSEGRAPH_HOST_CLI}")
  endif()
endif()
# The hardware layer; libcamera and libgpiod are optional (stub backends without them, which
# report "not built with libcamera/libgpiod").
pkg_check_modules(LIBCAMERA IMPORTED_TARGET libcamera)
pkg_check_modules(LIBGPIOD IMPORTED_TARGET libgpiod)
pkg_check_modules(SYSTEMD REQUIRED IMPORTED_TARGET libsystemd)
add_subdirectory(hal)
add_subdirectory(daemon)
add_subdirectory(systemd)
add_subdirectory(docs/man)

if(POSEGRAPH_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  add_subdirectory(tests)
endif()
if(POSEGRAPH_FUZZ)
  add_subdirectory(tests/fuzz)
endif()
if(POSEGRAPH_BUILD_BENCH)
  find_package(benchmark REQUIRED)
  add_subdirectory(bench)
endif()
install(FILES README.md docs/daemon.md docs/registers.md docs/graph-format.md docs/method-notes.md docs/architecture.md
        DESTINATION ${CMAKE_INSTALL_DOCDIR})
include(cmake/Packaging.cmake)
