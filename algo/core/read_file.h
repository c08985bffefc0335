#pragma once
// One bounded reader for every file posegraph takes from outside (configuration, camera file,
// BVH, graph): regular files only, refused before any byte is read if they are a directory,
// FIFO, device or socket, or larger than the cap for their kind. Opening uses O_NONBLOCK, so a
// FIFO with no writer cannot hang the caller, and nothing grows without bound (/dev/zero).
#include <cstddef>
#include <cstdint>
#include <functional>
#include <string>

#include "algo/core/result.h"

namespace posegraph {

// Size caps per kind of file. Generous for real files, small enough to refuse at once.
inline constexpr std::uint64_t kMaxConfigBytes = 1u << 20;   // posegraphd.toml
inline constexpr std::uint64_t kMaxCameraBytes = 64u << 10;  // camera.toml
inline constexpr std::uint64_t kMaxBvhBytes = 512u << 20;    // one BVH clip
inline constexpr std::uint64_t kMaxGraphBytes = sizeof(std::size_t) >= 8 ? std::uint64_t{16} << 30
                                                                         : std::uint64_t{1} << 30;

// Reads the whole of PATH into the buffer that `buffer(size)` returns (called once, with the
// file's size; it may throw std::bad_alloc, which is reported as an error). WHAT names the
// kind of file in messages ("configuration file", "graph file"): "PATH: cannot read WHAT: why".
Status read_regular_file_into(const std::string& path, std::uint64_t max_bytes, const char* what,
                              const std::function<void*(std::size_t)>& buffer);

// The same into a string.
Result<std::string> read_regular_file(const std::string& path, std::uint64_t max_bytes, const char* what);

}  // namespace posegraph
