#pragma once
// What differs between the libcamera versions the backend builds against, in one place:
// Debian 12's 0.0.3 and the Raspberry Pi OS fork (0.7.x). CMake passes
// POSEGRAPH_LIBCAMERA_VERSION = major * 10000 + minor * 100 + patch, from libcamera's
// pkg-config version, so the choice is made at configure time.
#include <libcamera/libcamera.h>

#include <type_traits>
#include <utility>
#include <vector>

#ifndef POSEGRAPH_LIBCAMERA_VERSION
#error "POSEGRAPH_LIBCAMERA_VERSION is defined by hal/CMakeLists.txt from pkg-config"
#endif

namespace posegraph::hal::lc_compat {

// FrameBuffer::planes(): a const std::vector& in 0.0.x, a Span<const Plane> since.
#if POSEGRAPH_LIBCAMERA_VERSION < 100
using Planes = const std::vector<libcamera::FrameBuffer::Plane>&;
#else
using Planes = libcamera::Span<const libcamera::FrameBuffer::Plane>;
#endif
static_assert(std::is_same_v<decltype(std::declval<const libcamera::FrameBuffer&>().planes()), Planes>,
              "libcamera's FrameBuffer::planes() type does not match this version's compat entry");

inline Planes planes(const libcamera::FrameBuffer& buffer) { return buffer.planes(); }

}  // namespace posegraph::hal::lc_compat
