# posegraph_log: the one logger (hal/log/log.h), at the bottom: hal, daemon and modbus use it.
add_library(posegraph_log STATIC log/log.cpp)
target_include_directories(posegraph_log PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_log PRIVATE posegraph_flags)
set_target_properties(posegraph_log PROPERTIES POSITION_INDEPENDENT_CODE ON)

# posegraph_hal: the hardware roles (hal/*.h) and their backends, each a sibling folder.
# libcamera and libgpiod are optional: without them make_libcamera_camera()/make_gpiod_gpio()
# build as stubs that report "built without ..." (libcamera_supported()/gpiod_supported()).
# So is OpenCV in a cross build (the file camera, below).
add_library(posegraph_hal STATIC
  hal.cpp
  clock.cpp
  system/system_clock.cpp
)
target_include_directories(posegraph_hal PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_hal
  PUBLIC posegraph_core posegraph_log Threads::Threads
  PRIVATE posegraph_flags)
set_target_properties(posegraph_hal PROPERTIES POSITION_INDEPENDENT_CODE ON)

# The frame-folder listing (no OpenCV): the file camera's and `posegraph track`'s.
add_library(posegraph_frame_folder STATIC file/frame_folder.cpp)
target_include_directories(posegraph_frame_folder PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(posegraph_frame_folder PRIVATE posegraph_flags)
set_target_properties(posegraph_frame_folder PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(posegraph_hal PRIVATE posegraph_frame_folder)

# The file camera decodes with OpenCV; a cross build without OpenCV gets a stub FileCamera
# whose start() reports NoCamera, "posegraphd was built without OpenCV".
if(POSEGRAPH_HAVE_OPENCV)
  target_sources(posegraph_hal PRIVATE file/file_camera.cpp)
  target_link_libraries(posegraph_hal
    PRIVATE opencv_core opencv_imgproc opencv_imgcodecs opencv_videoio)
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
