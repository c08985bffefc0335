# posegraphd: the capture daemon. The library holds everything but main(), so tests can build
# daemons from mock parts.
include(${CMAKE_CURRENT_SOURCE_DIR}/modbus.cmake)

add_library(posegraph_daemon STATIC
  config.cpp
  daemon.cpp
  frame_log.cpp
  frame_queue.cpp
  log.cpp
  notify.cpp
  status_lines.cpp)
target_include_directories(posegraph_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_daemon
  PUBLIC posegraph_track posegraph_hal posegraph_modbus PkgConfig::SYSTEMD
  PRIVATE posegraph_flags posegraph_toml)

add_executable(posegraphd main.cpp)
target_link_libraries(posegraphd PRIVATE posegraph_daemon posegraph_flags)
target_compile_definitions(posegraphd PRIVATE
  POSEGRAPH_VERSION="${PROJECT_VERSION}"
  POSEGRAPH_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}")
install(TARGETS posegraphd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})
