# The libcamera backend against libcamera's virtual camera (a software camera: colour bars or a
# folder of JPEG frames). Runs only in a build against the vendored libcamera 0.7.1
# (scripts/build-libcamera-vendor.sh, scripts/ci-libcamera.sh), whose prefix lies inside this
# build tree: the test writes that prefix's virtual.yaml. Elsewhere (Debian's 0.0.3, a system
# libcamera) the tests skip with a message.
if(NOT TARGET PkgConfig::LIBCAMERA OR CMAKE_CROSSCOMPILING OR NOT POSEGRAPH_HAVE_OPENCV)
  return()
endif()
cmake_path(IS_PREFIX PROJECT_BINARY_DIR "${LIBCAMERA_PREFIX}" NORMALIZE _lc_vendored)

# The LD_PRELOAD stand-ins for sysfs media devices and /dev/udmabuf (libcamera_shim.c).
enable_language(C)
add_library(posegraph_libcamera_shim MODULE libcamera_shim.c)
target_compile_options(posegraph_libcamera_shim PRIVATE -Wall -Wextra $<$<BOOL:${POSEGRAPH_WERROR}>:-Werror>)
target_link_libraries(posegraph_libcamera_shim PRIVATE ${CMAKE_DL_LIBS})

posegraph_add_test(test_libcamera_virtual test_libcamera_virtual.cpp LABELS integration libcamera
  LIBS posegraph_hal posegraph_frame_folder posegraph_track posegraph_offline posegraph_daemon PkgConfig::MODBUS ${OpenCV_LIBS} ${CMAKE_DL_LIBS})
target_compile_definitions(test_libcamera_virtual PRIVATE
  POSEGRAPH_LIBCAMERA_VERSION=${POSEGRAPH_LIBCAMERA_VERSION}
  POSEGRAPH_LIBCAMERA_VENDORED=$<BOOL:${_lc_vendored}>
  POSEGRAPH_LIBCAMERA_VIRTUAL_YAML="${LIBCAMERA_PREFIX}/share/libcamera/pipeline/virtual/virtual.yaml"
  POSEGRAPH_LIBCAMERA_SHIM="$<TARGET_FILE:posegraph_libcamera_shim>"
  POSEGRAPH_LIBCAMERA_WORK="${CMAKE_CURRENT_BINARY_DIR}/virtual"
  POSEGRAPHD_PATH="$<TARGET_FILE:posegraphd>")
target_include_directories(test_libcamera_virtual PRIVATE ${PROJECT_SOURCE_DIR}/tests)
add_dependencies(test_libcamera_virtual posegraph_libcamera_shim posegraphd)
