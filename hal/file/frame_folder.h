#pragma once
// A folder of recorded frames: its PNG/JPEG files in file-name order (zero-pad the numbers).
// One listing for the file camera (hal/file) and `posegraph track`; decoding is theirs.
#include <cstdint>
#include <filesystem>
#include <string>
#include <vector>

namespace posegraph::hal {

// True for names ending in .png, .jpg or .jpeg (any case).
bool is_frame_image(const std::filesystem::path& p);

struct FrameFolder {
  enum class Problem : std::uint8_t { None, Unreadable, NoFrames };
  std::vector<std::string> files;  // full paths, sorted by name
  std::uintmax_t largest_bytes = 0;
  Problem problem = Problem::None;
  std::string message;  // "DIR: why" when problem != None
};

// The regular PNG/JPEG files in `dir` (not its subfolders). Unreadable when the folder cannot be
// listed, NoFrames when it holds no such file; `message` names the folder either way.
FrameFolder list_frame_folder(const std::string& dir);

}  // namespace posegraph::hal
