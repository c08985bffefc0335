#include "hal/file/file_camera.h"

#include <fcntl.h>
#include <sys/stat.h>
#include <unistd.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <mutex>
#include <opencv2/core.hpp>
#include <opencv2/imgcodecs.hpp>
#include <opencv2/imgproc.hpp>
#include <opencv2/videoio.hpp>
#include <vector>

#include "hal/detail/slot.h"
#include "hal/detail/status_message.h"
#include "hal/detail/unique_fd.h"
#include "hal/file/frame_folder.h"
#include "hal/system/system_clock.h"

namespace posegraph::hal {
namespace fs = std::filesystem;

namespace {

constexpr int kSlots = 2;

// Reads a whole file into `buf` (reusing its capacity). 0 or an errno value.
int read_file(const char* path, std::vector<std::uint8_t>& buf) {
  detail::UniqueFd fd(::open(path, O_RDONLY | O_CLOEXEC));
  if (!fd.valid()) return errno;
  struct stat st {};
  if (::fstat(fd.get(), &st) != 0) return errno;
  const auto size = static_cast<std::size_t>(st.st_size);
  buf.resize(size);
  std::size_t got = 0;
  while (got < size) {
    const ssize_t n = ::read(fd.get(), buf.data() + got, size - got);
    if (n < 0 && errno == EINTR) continue;
    if (n < 0) return errno;
    if (n == 0) break;  // shrank while reading
    got += static_cast<std::size_t>(n);
  }
  buf.resize(got);
  return 0;
}

}  // namespace

struct FileCamera::Impl {
  explicit Impl(FileCameraOptions o)
      : opts(std::move(o)),
        clock(opts.clock ? opts.clock : &own_clock) {}

  FileCameraOptions opts;
  SystemClock own_clock;
  const Clock* clock;

  CameraConfig cfg;
  std::string path;
  bool running = false;
  bool is_video = false;
  std::vector<std::string> files;  // folder frames in name order
  std::size_t next_file = 0;
  cv::VideoCapture video;
  std::uint64_t video_frames = 0;  // decoded since the last (re)start of the video

  std::vector<std::uint8_t> file_bytes;
  cv::Mat decoded;
  std::array<cv::Mat, kSlots> slots;
  int pending = -1;  // slot decoded but not yet handed out (capture thread only)
  double fps = 30.0;
  std::uint64_t period_ns = 0;
  std::uint64_t next_due_ns = 0;
  std::uint64_t sequence = 0;

  std::mutex mu;  // guards held and generation (release() may run on another thread)
  std::array<bool, kSlots> held{};
  std::uint32_t generation = 0;

  detail::StatusMessage message;

  CameraStatus open(const CameraConfig& c);
  CameraStatus decode_next(cv::Mat& dst);
  CameraStatus decode_folder(cv::Mat& dst);
  CameraStatus decode_video(cv::Mat& dst);
  void fit(cv::Mat& dst) const;
  bool wait_until_due(std::chrono::milliseconds timeout);
};

CameraStatus FileCamera::Impl::open(const CameraConfig& c) {
  path = opts.path.empty() ? c.id : opts.path;
  if (path.empty()) {
    message.set("file camera: no path given");
    return CameraStatus::NoCamera;
  }
  if (c.width <= 0 || c.height <= 0) {
    message.set("file camera: bad frame size %dx%d", c.width, c.height);
    return CameraStatus::Error;
  }
  std::error_code ec;
  const fs::file_status st = fs::status(path, ec);
  if (ec || !fs::exists(st)) {
    message.set("file camera: %s: %s", path.c_str(),
                ec ? ec.message().c_str() : "no such file or directory");
    return CameraStatus::NoCamera;
  }
  cfg = c;
  files.clear();
  next_file = 0;
  is_video = false;
  std::uintmax_t largest = 0;
  if (fs::is_directory(st)) {
    FrameFolder folder = list_frame_folder(path);
    if (folder.problem != FrameFolder::Problem::None) {
      message.set("file camera: %s", folder.message.c_str());
      return folder.problem == FrameFolder::Problem::NoFrames ? CameraStatus::NoCamera
                                                              : CameraStatus::Error;
    }
    files = std::move(folder.files);
    largest = folder.largest_bytes;
    fps = opts.fps > 0 ? opts.fps : 30.0;
  } else if (is_frame_image(path)) {
    files.push_back(path);
    const std::uintmax_t size = fs::file_size(path, ec);
    if (!ec) largest = size;
    fps = opts.fps > 0 ? opts.fps : 30.0;
  } else {
    if (!video.open(path) || !video.isOpened()) {
      message.set("file camera: %s: cannot open as a video", path.c_str());
      return CameraStatus::Error;
    }
    is_video = true;
    video_frames = 0;
    const double own = video.get(cv::CAP_PROP_FPS);
    fps = opts.fps > 0 ? opts.fps : (std::isfinite(own) && own > 0 && own <= 1000 ? own : 30.0);
  }
  file_bytes.reserve(static_cast<std::size_t>(std::min<std::uintmax_t>(largest, 64u << 20)));
  for (auto& s : slots) s.create(cfg.height, cfg.width, CV_8UC3);
  period_ns = static_cast<std::uint64_t>(std::llround(1e9 / fps));
  next_due_ns = clock->now_ns();
  sequence = 0;
  pending = -1;
  {
    std::lock_guard lock(mu);
    held.fill(false);
    ++generation;
  }
  running = true;
  message.clear();
  return CameraStatus::Ok;
}

CameraStatus FileCamera::Impl::decode_next(cv::Mat& dst) {
  return is_video ? decode_video(dst) : decode_folder(dst);
}

CameraStatus FileCamera::Impl::decode_folder(cv::Mat& dst) {
  if (next_file >= files.size()) {
    if (!opts.loop) {
      message.set("file camera: end of %s (%zu frames)", path.c_str(), files.size());
      return CameraStatus::EndOfStream;
    }
    next_file = 0;
  }
  const std::string& name = files[next_file++];
  const int err = read_file(name.c_str(), file_bytes);
  if (err != 0) {
    message.set("file camera: %s: %s", name.c_str(), std::strerror(err));
    return CameraStatus::BadFrame;
  }
  // Not imdecode(..., &decoded): when no decoder accepts the header it leaves `decoded` as it
  // was, and the previous image would be replayed instead of reporting the broken file. The
  // decoded image is freed and reallocated at the same size each frame (no growth); the frame
  // buffers handed out are the fixed slots.
  decoded.release();
  if (!file_bytes.empty()) {
    const cv::Mat bytes(1, static_cast<int>(file_bytes.size()), CV_8U, file_bytes.data());
    decoded = cv::imdecode(bytes, cv::IMREAD_COLOR);
  }
  if (decoded.empty()) {
    message.set("file camera: %s: cannot decode the image", name.c_str());
    return CameraStatus::BadFrame;
  }
  fit(dst);
  return CameraStatus::Ok;
}

CameraStatus FileCamera::Impl::decode_video(cv::Mat& dst) {
  if (!video.read(decoded) || decoded.empty()) {
    if (!opts.loop) {
      message.set("file camera: end of %s", path.c_str());
      return CameraStatus::EndOfStream;
    }
    const bool had_frames = video_frames > 0;
    video_frames = 0;
    // Seek back; backends that cannot seek are reopened.
    if (!had_frames || !video.set(cv::CAP_PROP_POS_FRAMES, 0) || !video.read(decoded) ||
        decoded.empty()) {
      if (!had_frames || !video.open(path) || !video.read(decoded) || decoded.empty()) {
        message.set("file camera: %s: no frame decodes after restarting the video", path.c_str());
        return CameraStatus::Error;
      }
    }
  }
  ++video_frames;
  if (decoded.type() != CV_8UC3) {
    message.set("file camera: %s: unexpected decoded pixel type %d", path.c_str(), decoded.type());
    return CameraStatus::BadFrame;
  }
  fit(dst);
  return CameraStatus::Ok;
}

// Copies or resizes `decoded` into the preallocated slot (same size and type: no reallocation).
void FileCamera::Impl::fit(cv::Mat& dst) const {
  if (decoded.cols == cfg.width && decoded.rows == cfg.height) {
    decoded.copyTo(dst);
  } else {
    const bool shrink = decoded.cols > cfg.width || decoded.rows > cfg.height;
    cv::resize(decoded, dst, cv::Size(cfg.width, cfg.height), 0, 0,
               shrink ? cv::INTER_AREA : cv::INTER_LINEAR);
  }
}

// Sleeps on the clock until next_due_ns; false (after sleeping `timeout`) when it is further,
// or at once when the clock does not move while waited on (a stepped MockClock).
bool FileCamera::Impl::wait_until_due(std::chrono::milliseconds timeout) {
  const std::uint64_t now = clock->now_ns();
  if (now >= next_due_ns) return true;
  const auto limit = static_cast<std::uint64_t>(std::chrono::nanoseconds(timeout).count());
  if (next_due_ns - now > limit) {
    clock->sleep_until(now + limit);
    return false;
  }
  return clock->sleep_until(next_due_ns);
}

FileCamera::FileCamera(FileCameraOptions opts) : lossless_(!opts.realtime), impl_(std::make_unique<Impl>(std::move(opts))) {}

FileCamera::~FileCamera() {
  stop();
}

CameraStatus FileCamera::start(const CameraConfig& cfg) {
  stop();
  try {
    return impl_->open(cfg);
  } catch (const std::exception& e) {  // OpenCV or allocation failure: never past the API
    impl_->running = false;
    impl_->message.set("file camera: %s: %s", impl_->path.c_str(), e.what());
    return CameraStatus::Error;
  }
}

void FileCamera::stop() {
  Impl& d = *impl_;
  d.running = false;
  d.pending = -1;
  if (d.video.isOpened()) d.video.release();
  std::lock_guard lock(d.mu);
  d.held.fill(false);
  ++d.generation;  // frames still out are stale now
}

CameraStatus FileCamera::next_frame(Frame& frame, std::chrono::milliseconds timeout) {
  Impl& d = *impl_;
  if (!d.running) {
    d.message.set("file camera: not started");
    return CameraStatus::Error;
  }
  std::uint32_t generation = 0;
  if (d.pending < 0) {
    int slot = -1;
    {
      std::lock_guard lock(d.mu);
      for (int i = 0; i < kSlots && slot < 0; ++i)
        if (!d.held[static_cast<std::size_t>(i)]) slot = i;
    }
    if (slot < 0) {
      d.message.set("file camera: both buffers are held by the caller (release() frames)");
      return CameraStatus::Error;
    }
    CameraStatus st = CameraStatus::Error;
    try {
      st = d.decode_next(d.slots[static_cast<std::size_t>(slot)]);
    } catch (const std::exception& e) {
      d.message.set("file camera: %s: %s", d.path.c_str(), e.what());
      st = CameraStatus::BadFrame;
    }
    if (st != CameraStatus::Ok) return st;
    d.pending = slot;
  }

  std::uint64_t stamp = 0;
  if (d.opts.realtime) {
    if (!d.wait_until_due(timeout)) {
      d.message.set("file camera: next frame not due within %lld ms",
                    static_cast<long long>(timeout.count()));
      return CameraStatus::Timeout;
    }
    const std::uint64_t now = d.clock->now_ns();
    if (now - d.next_due_ns >= d.period_ns) d.next_due_ns = now;  // late: restart the schedule
    stamp = d.next_due_ns;
    d.next_due_ns += d.period_ns;
  } else {
    stamp = d.clock->now_ns();
  }

  const int slot = d.pending;
  d.pending = -1;
  {
    std::lock_guard lock(d.mu);
    d.held[static_cast<std::size_t>(slot)] = true;
    generation = d.generation;
  }
  const cv::Mat& m = d.slots[static_cast<std::size_t>(slot)];
  frame.view = FrameView{};
  frame.view.format = PixelFormat::BGR24;
  frame.view.width = m.cols;
  frame.view.height = m.rows;
  frame.view.planes[0] = m.data;
  frame.view.strides[0] = static_cast<int>(m.step[0]);
  frame.timestamp_ns = stamp;
  frame.sequence = d.sequence++;
  frame.slot = detail::encode_slot(generation, slot);
  return CameraStatus::Ok;
}

void FileCamera::release(Frame& frame) {
  Impl& d = *impl_;
  {
    std::lock_guard lock(d.mu);
    const int i = detail::decode_slot(frame.slot, d.generation, kSlots);
    if (i >= 0) d.held[static_cast<std::size_t>(i)] = false;
  }
  frame.slot = -1;
  frame.view = FrameView{};
}

std::string FileCamera::message() const {
  return impl_->message.get();
}

double FileCamera::fps() const {
  return impl_->fps;
}

std::size_t FileCamera::frame_count() const {
  return impl_->is_video ? 0 : impl_->files.size();
}

}  // namespace posegraph::hal
