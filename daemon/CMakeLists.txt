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
  plate_keeper.cpp
  setup_monitor.cpp
  vision.cpp)
target_include_directories(posegraph_daemon PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_daemon
  PUBLIC posegraph_track posegraph_hal posegraph_log posegraph_modbus PkgConfig::SYSTEMD
  PRIVATE posegraph_flags posegraph_toml posegraph_offline)

add_executable(posegraphd main.cpp)
target_link_libraries(posegraphd PRIVATE posegraph_daemon posegraph_flags CLI11::CLI11)
target_compile_definitions(posegraphd PRIVATE
  POSEGRAPH_VERSION="${PROJECT_VERSION}"
  POSEGRAPH_SYSCONFDIR="${CMAKE_INSTALL_FULL_SYSCONFDIR}")
install(TARGETS posegraphd RUNTIME DESTINATION ${CMAKE_INSTALL_SBINDIR})

# The file camera (and OpenCV, ~60 MB resident) as a module posegraphd loads only for
# backend = "file" (backends.cpp): libdir/posegraph/posegraph_file_camera.so, found relative to
# posegraphd, in the build tree as installed.
if(POSEGRAPH_HAVE_OPENCV)
  file(RELATIVE_PATH _module_dir ${CMAKE_INSTALL_FULL_SBINDIR} ${CMAKE_INSTALL_FULL_LIBDIR}/posegraph)
  set(POSEGRAPH_FILE_CAMERA_MODULE_DIR ${_module_dir} PARENT_SCOPE)  # for tests/test_backends
  add_library(posegraph_file_camera_module MODULE ${PROJECT_SOURCE_DIR}/hal/file/file_camera_module.cpp)
  set_target_properties(posegraph_file_camera_module PROPERTIES
    OUTPUT_NAME posegraph_file_camera PREFIX ""
    LIBRARY_OUTPUT_DIRECTORY ${CMAKE_CURRENT_BINARY_DIR}/${_module_dir}
    CXX_VISIBILITY_PRESET hidden)
  target_link_libraries(posegraph_file_camera_module PRIVATE posegraph_file_camera posegraph_flags)
  target_link_options(posegraph_file_camera_module PRIVATE -Wl,--exclude-libs,ALL)
  if(NOT POSEGRAPH_FUZZ)  # the sanitizer runtimes leave symbols for the program to define
    target_link_options(posegraph_file_camera_module PRIVATE -Wl,--no-undefined)
  endif()
  set_property(SOURCE backends.cpp APPEND PROPERTY COMPILE_DEFINITIONS
    POSEGRAPH_FILE_CAMERA_MODULE="${_module_dir}/posegraph_file_camera.so")
  target_link_libraries(posegraph_daemon PRIVATE ${CMAKE_DL_LIBS})
  add_dependencies(posegraphd posegraph_file_camera_module)
  install(TARGETS posegraph_file_camera_module LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR}/posegraph)
endif()

if(POSEGRAPH_BUILD_TESTS OR POSEGRAPH_BUILD_BENCH)
  add_subdirectory(mock)
endif()
