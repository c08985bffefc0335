# posegraph_log: the one logger (hal/log/log.h), at the bottom: hal, daemon and modbus use it.
add_library(posegraph_log STATIC log/log.cpp)
target_include_directories(posegraph_log PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_log PRIVATE posegraph_flags)
set_target_properties(posegraph_log PROPERTIES POSITION_INDEPENDENT_CODE ON)

# posegraph_hal: the hardware roles (hal/*.h) and their backends, each a sibling folder.
# libcamera and libgpiod are optional: without them make_libcamera_camera()/make_gpiod_gpio()
# build as stubs that report "built without ..." (libcamera_supported()/gpiod_supported()).
# So is OpenCV in a cross build (the file camera, below).
# The clock role and the system clock: their own library, shared with the file camera module.
add_library(posegraph_clock STATIC clock.cpp system/system_clock.cpp)
target_include_directories(posegraph_clock PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_clock PUBLIC Threads::Threads PRIVATE posegraph_flags)
set_target_properties(posegraph_clock PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(posegraph_hal STATIC hal.cpp)
target_include_directories(posegraph_hal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_hal
  PUBLIC posegraph_core posegraph_log posegraph_clock Threads::Threads
  PRIVATE posegraph_flags)
set_target_properties(posegraph_hal PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The frame-folder listing (no OpenCV): the file camera's and `posegraph track`'s.
add_library(posegraph_frame_folder STATIC file/frame_folder.cpp)
target_include_directories(posegraph_frame_folder PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_frame_folder PRIVATE posegraph_flags)
set_target_properties(posegraph_frame_folder PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(posegraph_hal PRIVATE posegraph_frame_folder)

# The file camera decodes with OpenCV, whose imgcodecs/videoio map ~250 shared libraries
# (~60 MB resident): so it is not in posegraph_hal but its own library, which posegraphd uses
# as a module loaded only for backend = "file" (daemon/CMakeLists.txt) and the tests link.
# A cross build without OpenCV gets a stub FileCamera in posegraph_hal whose start() reports
# NoCamera, "posegraphd was built without OpenCV".
if(POSEGRAPH_HAVE_OPENCV)
  add_library(posegraph_file_camera STATIC file/file_camera.cpp)
  target_include_directories(posegraph_file_camera PUBLIC ${PROJECT_SOURCE_DIR})
  target_link_libraries(posegraph_file_camera
    PUBLIC posegraph_core posegraph_clock
    PRIVATE posegraph_flags posegraph_frame_folder opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
  set_target_properties(posegraph_file_camera PROPERTIES POSITION_INDEPENDENT_CODE ON)
else()
  message(STATUS "posegraph_hal: OpenCV not found, the file camera backend is a stub")
  target_sources(posegraph_hal PRIVATE file/file_camera_stub.cpp)
endif()

# libcamera's version, from pkg-config, picks the API differences in libcamera_compat.h:
# 0.0.x (Debian 12) or 0.7.x (Raspberry Pi OS); set PKG_CONFIG_PATH to build against another.
if(TARGET PkgConfig::LIBCAMERA)
  if(NOT LIBCAMERA_VERSION MATCHES "^([0-9]+)\\.([0-9]+)\\.([0-9]+)")
    message(FATAL_ERROR "posegraph_hal: cannot read libcamera's pkg-config version '${LIBCAMERA_VERSION}'")
  endif()
  math(EXPR POSEGRAPH_LIBCAMERA_VERSION "${CMAKE_MATCH_1} * 10000 + ${CMAKE_MATCH_2} * 100 + ${CMAKE_MATCH_3}")
  set(POSEGRAPH_LIBCAMERA_VERSION ${POSEGRAPH_LIBCAMERA_VERSION} PARENT_SCOPE)
  message(STATUS "posegraph_hal: libcamera ${LIBCAMERA_VERSION} from ${LIBCAMERA_PREFIX}")
  target_sources(posegraph_hal PRIVATE libcamera/libcamera_camera.cpp)
  target_compile_definitions(posegraph_hal PRIVATE POSEGRAPH_LIBCAMERA_VERSION=${POSEGRAPH_LIBCAMERA_VERSION})
  target_link_libraries(posegraph_hal PRIVATE PkgConfig::LIBCAMERA)
else()
  message(STATUS "posegraph_hal: libcamera not found, the libcamera backend is a stub")
  target_sources(posegraph_hal PRIVATE libcamera/libcamera_camera_stub.cpp)
endif()

if(TARGET PkgConfig::LIBGPIOD)
  target_sources(posegraph_hal PRIVATE gpiod/gpiod_gpio.cpp)
  target_link_libraries(posegraph_hal PRIVATE PkgConfig::LIBGPIOD)
else()
  message(STATUS "posegraph_hal: libgpiod not found, the gpiod backend is a stub")
  target_sources(posegraph_hal PRIVATE gpiod/gpiod_gpio_stub.cpp)
endif()

# The doubles for tests and benchmarks (hal/mock/): a test-only library, never linked into
# posegraph_hal or posegraphd.
if(POSEGRAPH_BUILD_TESTS OR POSEGRAPH_BUILD_BENCH)
  add_subdirectory(mock)
endif()
