# posegraphd: the capture daemon. The library holds everything but main(), so tests can build
# daemons from mock parts (mock/, test-only). The Modbus server is its own library (modbus/).
add_subdirectory(modbus)

add_library(posegraph_daemon STATIC
  backends.cpp
  capture.cpp
  config.cpp
  daemon.cpp
  frame_log.cpp
  frame_queue.cpp
  joint_map.cpp
  notify.cpp
  status_lines.cpp
  status_word.cpp
  vision.cpp)
target_include_directories(posegraph_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_daemon
  PUBLIC posegraph_track posegraph_hal posegraph_log posegraph_modbus PkgConfig::SYSTEMD
  PRIVATE posegraph_flags posegraph_toml)

add_executable(posegraphd main.cpp)
target_link_libraries(posegraphd PRIVATE posegraph_daemon posegraph_flags CLI11::CLI11)
target_compile_definitions(posegraphd PRIVATE
  POSEGRAPH_VERSION="${PROJECT_VERSION}"
  POSEGRAPH_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}")
install(TARGETS posegraphd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})

if(POSEGRAPH_BUILD_TESTS OR POSEGRAPH_BUILD_BENCH)
  add_subdirectory(mock)
endif()
