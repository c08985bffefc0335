include(GoogleTest)
# Cross builds list each program's tests when ctest runs (under the emulator), not at build
# time, so a cross build also succeeds where no emulator is installed.
if(CMAKE_CROSSCOMPILING)
  set(CMAKE_GTEST_DISCOVER_TESTS_DISCOVERY_MODE PRE_TEST)
endif()

posegraph_add_test(test_bvh test_bvh.cpp)
posegraph_add_test(test_motion_gen test_motion_gen.cpp)
posegraph_add_test(test_joints test_joints.cpp)
posegraph_add_test(test_camera_model test_camera_model.cpp)
posegraph_add_test(test_render test_render.cpp)
if(POSEGRAPH_HAVE_OPENCV)  # OpenCV is the reference here; cross builds may lack it
  posegraph_add_test(test_segment test_segment.cpp LIBS ${OpenCV_LIBS})
endif()
posegraph_add_test(test_scene_segment test_scene_segment.cpp)
posegraph_add_test(test_setup_check test_setup_check.cpp)
posegraph_add_test(test_encode test_encode.cpp)
posegraph_add_test(test_posture test_posture.cpp)
posegraph_add_test(test_graph_file test_graph_file.cpp)
posegraph_add_test(test_matcher test_matcher.cpp)
posegraph_add_test(test_path test_path.cpp)
posegraph_add_test(test_appearance test_appearance.cpp)
posegraph_add_test(test_tracker test_tracker.cpp LABELS integration)
posegraph_add_test(test_cmu test_cmu.cpp LABELS integration mocap)
posegraph_add_test(test_registers test_registers.cpp LIBS posegraph_modbus)
posegraph_add_test(test_modbus test_modbus.cpp LIBS posegraph_modbus PkgConfig::MODBUS Threads::Threads)
posegraph_add_test(test_hal_camera test_hal_camera.cpp LIBS posegraph_hal_mock ${OpenCV_LIBS}
  $<$<BOOL:${POSEGRAPH_HAVE_OPENCV}>:posegraph_file_camera>)
# Without OpenCV (a cross build) the file camera tests become a test of its stub.
target_compile_definitions(test_hal_camera PRIVATE POSEGRAPH_HAVE_OPENCV=$<BOOL:${POSEGRAPH_HAVE_OPENCV}>)
# The file camera module (daemon/backends.cpp): natively and with OpenCV only.
if(POSEGRAPH_HAVE_OPENCV AND NOT CMAKE_CROSSCOMPILING)
  posegraph_add_test(test_backends test_backends.cpp LIBS posegraph_daemon)
  target_compile_definitions(test_backends PRIVATE POSEGRAPHD_PATH="$<TARGET_FILE:posegraphd>"
    POSEGRAPH_DEFAULT_GRAPH="${PROJECT_BINARY_DIR}/systemd/default.pgraph"
    POSEGRAPH_FILE_CAMERA_MODULE_PATH="$<TARGET_FILE:posegraph_file_camera_module>"
    POSEGRAPH_FILE_CAMERA_MODULE_DIR="${POSEGRAPH_FILE_CAMERA_MODULE_DIR}")
  add_dependencies(test_backends posegraphd posegraph_file_camera_module default_graph)
endif()
posegraph_add_test(test_frame_folder test_frame_folder.cpp LIBS posegraph_frame_folder)
posegraph_add_test(test_hal_gpio test_hal_gpio.cpp LIBS posegraph_hal_mock)
posegraph_add_test(test_clock test_clock.cpp LIBS posegraph_hal_mock Threads::Threads)
posegraph_add_test(test_daemon_config test_daemon_config.cpp LIBS posegraph_daemon)
posegraph_add_test(test_status_word test_status_word.cpp LIBS posegraph_daemon)
posegraph_add_test(test_bounded_input test_bounded_input.cpp LIBS posegraph_daemon posegraph_toml)
posegraph_add_test(test_log test_log.cpp LIBS posegraph_modbus PkgConfig::MODBUS Threads::Threads)
posegraph_add_test(test_frame_queue test_frame_queue.cpp LIBS posegraph_daemon)
posegraph_add_test(test_daemon test_daemon.cpp LABELS integration LIBS posegraph_daemon_mock PkgConfig::MODBUS)
posegraph_add_test(test_posegraphd test_posegraphd.cpp LABELS integration LIBS posegraph_daemon PkgConfig::MODBUS ${OpenCV_LIBS})
target_compile_definitions(test_posegraphd PRIVATE POSEGRAPHD_PATH="$<TARGET_FILE:posegraphd>"
  POSEGRAPH_DEFAULT_GRAPH="${PROJECT_BINARY_DIR}/systemd/default.pgraph"
  POSEGRAPH_HAVE_OPENCV=$<BOOL:${POSEGRAPH_HAVE_OPENCV}>)
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  # The test runs under the emulator and execs posegraphd, a target binary: without
  # binfmt_misc that exec fails, so it runs "EMULATOR ARGS... posegraphd ..." (split on spaces).
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _posegraphd_emulator)
  target_compile_definitions(test_posegraphd PRIVATE POSEGRAPHD_EMULATOR="${_posegraphd_emulator}")
endif()
add_dependencies(test_posegraphd posegraphd)
if(TARGET default_graph)
  add_dependencies(test_posegraphd default_graph)
endif()
add_test(NAME systemd_unit COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-unit.sh ${PROJECT_BINARY_DIR})
# The native .deb installed into a fresh Debian 12 root (needs root, mmdebstrap and the
# mirror; skipped otherwise). Not part of a cross build's suite: it packages the host build.
if(NOT CMAKE_CROSSCOMPILING)
  add_test(NAME deb_install COMMAND ${PROJECT_SOURCE_DIR}/scripts/test-deb-install.sh)
  set_tests_properties(deb_install PROPERTIES SKIP_RETURN_CODE 77 LABELS package TIMEOUT 1800)
  # The Raspberry Pi OS flavour of the arm64 .deb, built and checked under qemu-user: off by
  # default (a cold run cross-builds libcamera 0.7.1 and posegraph; docs/daemon.md has the times).
  option(POSEGRAPH_TEST_DEB_RPI "Add the deb_rpi test (needs the arm64 cross toolchain)" OFF)
  if(POSEGRAPH_TEST_DEB_RPI)
    add_test(NAME deb_rpi COMMAND ${CMAKE_COMMAND} -E env POSEGRAPH_HOST_CLI=$<TARGET_FILE:posegraph>
                                  ${PROJECT_SOURCE_DIR}/scripts/test-deb-rpi.sh)
    set_tests_properties(deb_rpi PROPERTIES SKIP_RETURN_CODE 77 LABELS package TIMEOUT 3600)
  endif()
endif()
# The posegraph CLI as a program (under the emulator in a cross build).
posegraph_add_test(test_cli test_cli.cpp LABELS integration)
target_compile_definitions(test_cli PRIVATE POSEGRAPH_CLI_PATH="$<TARGET_FILE:posegraph>"
  POSEGRAPH_VERSION="${PROJECT_VERSION}")
if(CMAKE_CROSSCOMPILING AND CMAKE_CROSSCOMPILING_EMULATOR)
  list(JOIN CMAKE_CROSSCOMPILING_EMULATOR " " _cli_emulator)
  target_compile_definitions(test_cli PRIVATE POSEGRAPH_EMULATOR="${_cli_emulator}")
endif()
add_dependencies(test_cli posegraph)
# The man pages cover every option --help shows, and render without groff warnings.
add_test(NAME man_pages COMMAND ${PROJECT_SOURCE_DIR}/scripts/check-man.sh $<TARGET_FILE:posegraph>
  $<TARGET_FILE:posegraphd> ${PROJECT_BINARY_DIR}/docs/man ${CMAKE_CROSSCOMPILING_EMULATOR})
posegraph_add_test(test_facing test_facing.cpp LABELS integration mocap)
add_subdirectory(libcamera)  # the libcamera backend against the virtual camera (vendored build)
