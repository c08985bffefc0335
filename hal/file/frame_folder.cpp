#include "hal/file/frame_folder.h"

#include <algorithm>
#include <cctype>

namespace posegraph::hal {
namespace fs = std::filesystem;

bool is_frame_image(const fs::path& p) {
  std::string ext = p.extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return ext == ".png" || ext == ".jpg" || ext == ".jpeg";
}

FrameFolder list_frame_folder(const std::string& dir) {
  FrameFolder out;
  std::error_code ec;
  for (fs::directory_iterator it(dir, ec), end; !ec && it != end; it.increment(ec)) {
    std::error_code fec;
    if (it->is_regular_file(fec) && is_frame_image(it->path())) {
      out.files.push_back(it->path().string());
      const std::uintmax_t size = it->file_size(fec);
      if (!fec) out.largest_bytes = std::max(out.largest_bytes, size);
    }
  }
  if (ec) {
    out.files.clear();
    out.problem = FrameFolder::Problem::Unreadable;
    out.message = dir + ": cannot list the folder: " + ec.message();
  } else if (out.files.empty()) {
    out.problem = FrameFolder::Problem::NoFrames;
    out.message = dir + ": no PNG or JPEG frames in the folder";
  }
  std::sort(out.files.begin(), out.files.end());
  return out;
}

}  // namespace posegraph::hal
