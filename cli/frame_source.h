#pragma once
// Frames from a video file or a folder of images (name order), for `track` and `plate`.
// Needs OpenCV.
#if POSEGRAPH_HAVE_OPENCV
#include <filesystem>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/videoio.hpp>
#include <string>
#include <vector>

#include "algo/core/image.h"
#include "algo/core/result.h"
#include "hal/file/frame_folder.h"

namespace posegraph::cli {

// Frames from a video file or a folder of images (name order), converted to the graph's size.
class FrameSource {
 public:
  Status open(const std::string& input) {
    std::error_code ec;
    if (std::filesystem::is_directory(input, ec)) {
      hal::FrameFolder folder = hal::list_frame_folder(input);
      if (folder.problem != hal::FrameFolder::Problem::None) return Error{folder.message};
      files_ = std::move(folder.files);
      return {};
    }
    if (!std::filesystem::exists(input, ec)) return Error{input + ": no such file or folder"};
    if (!cap_.open(input)) return Error{input + ": OpenCV cannot open this video"};
    video_ = true;
    return {};
  }
  double fps() { return video_ ? cap_.get(cv::CAP_PROP_FPS) : 0; }
  // Returns false at the end; err is set when a frame cannot be read.
  bool next(cv::Mat& frame, std::string& err) {
    if (video_) return cap_.read(frame);
    if (i_ >= files_.size()) return false;
    frame = cv::imread(files_[i_], cv::IMREAD_COLOR);
    if (frame.empty()) err = files_[i_] + ": cannot decode image";
    ++i_;
    return !frame.empty();
  }
  std::size_t count() const { return video_ ? 0 : files_.size(); }

 private:
  cv::VideoCapture cap_;
  bool video_ = false;
  std::vector<std::string> files_;
  std::size_t i_ = 0;
};

// A BGR24 view of a continuous 8-bit 3-channel image.
inline FrameView bgr_view(const cv::Mat& m) {
  return posegraph::bgr_view(m.data, m.cols, m.rows, static_cast<int>(m.step));
}

}  // namespace posegraph::cli
#endif
