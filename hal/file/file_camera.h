#pragma once
// A Camera that replays a video file (anything cv::VideoCapture opens) or a folder of PNG/JPEG
// frames in file-name order (zero-pad the numbers), so the whole daemon runs on a PC. Frames
// are BGR24 at the configured size (resized when the recording differs), decoded into two
// buffers allocated by start(): the caller may hold one frame while the next one decodes.
//
// Pacing (realtime): frame k is due at start + k / fps on the clock and is stamped with that
// time (a frame the caller fetches more than one period late is stamped "now" and the schedule
// restarts from it, so a slow consumer slows the replay rather than getting a burst).
// next_frame() sleeps on the clock until the frame is due (at most `timeout`); a stepped
// MockClock answers Timeout at once instead, so a test advances the clock by 1/fps per frame.
// Not realtime: frames as fast as they are fetched, stamped "now", and lossless().
#include <cstddef>
#include <memory>
#include <string>

#include "hal/camera.h"
#include "hal/clock.h"

namespace posegraph::hal {

struct FileCameraOptions {
  std::string path;  // video, folder of frames or one image; "" = CameraConfig::id
  bool realtime = true;
  bool loop = true;              // restart at the end; false: EndOfStream
  double fps = 0;                // 0: the video's own rate, or 30 for folders
  const Clock* clock = nullptr;  // timestamps and pacing; nullptr = SystemClock
};

// Threading: start/stop/next_frame from one thread; release() from any thread (also while
// next_frame() runs); message() from any thread. Frames are invalid after stop().
class FileCamera final : public Camera {
 public:
  explicit FileCamera(FileCameraOptions opts);
  ~FileCamera() override;
  FileCamera(const FileCamera&) = delete;
  FileCamera& operator=(const FileCamera&) = delete;

  // NoCamera when the path does not exist or a folder holds no frames; Error when the file
  // cannot be opened as video.
  CameraStatus start(const CameraConfig& cfg) override;
  void stop() override;
  // BadFrame for an image that does not decode (it is skipped); EndOfStream at the end
  // without loop; Error when both buffers are held by the caller.
  CameraStatus next_frame(Frame& frame, std::chrono::milliseconds timeout) override;
  void release(Frame& frame) override;
  std::string message() const override;
  const char* backend_name() const override { return "file"; }
  bool lossless() const override { return lossless_; }  // not realtime: every frame, in order

  double fps() const;               // the replay rate chosen by start()
  std::size_t frame_count() const;  // frames in the folder; 0 for a video (unknown)

 private:
  struct Impl;
  bool lossless_;
  std::unique_ptr<Impl> impl_;
};

}  // namespace posegraph::hal
