#include "hal/mock/mock_camera.h"

#include <algorithm>
#include <utility>

#include "hal/detail/slot.h"

namespace posegraph::hal {

struct MockCamera::Data {
  PixelFormat format = PixelFormat::BGR24;
  int width = 0, height = 0;
  std::vector<std::uint8_t> bytes;
  std::size_t offsets[3] = {0, 0, 0};
  int strides[3] = {0, 0, 0};

  // Lays out tightly packed planes; false when `bytes` has the wrong size.
  bool layout() {
    const std::size_t w = static_cast<std::size_t>(width), h = static_cast<std::size_t>(height);
    const std::size_t cw = (w + 1) / 2, ch = (h + 1) / 2;
    std::size_t need = 0;
    switch (format) {
      case PixelFormat::BGR24:
      case PixelFormat::RGB24:
        strides[0] = 3 * width;
        need = w * h * 3;
        break;
      case PixelFormat::YUV420:
        strides[0] = width, strides[1] = strides[2] = static_cast<int>(cw);
        offsets[1] = w * h, offsets[2] = w * h + cw * ch;
        need = w * h + 2 * cw * ch;
        break;
      case PixelFormat::NV12:
        strides[0] = width, strides[1] = static_cast<int>(2 * cw);
        offsets[1] = w * h;
        need = w * h + 2 * cw * ch;
        break;
    }
    return width > 0 && height > 0 && bytes.size() == need;
  }

  FrameView view() const {
    FrameView v;
    v.format = format;
    v.width = width, v.height = height;
    const int planes = format == PixelFormat::YUV420 ? 3 : format == PixelFormat::NV12 ? 2 : 1;
    for (int i = 0; i < planes; ++i) {
      v.planes[i] = bytes.data() + offsets[i];
      v.strides[i] = strides[i];
    }
    return v;
  }
};

MockCamera::MockCamera(const Clock& clock) : clock_(clock) {}

MockCamera::~MockCamera() = default;

CameraStatus MockCamera::start(const CameraConfig& cfg) {
  std::lock_guard lock(mu_);
  running_ = false;
  if (fail_starts_ > 0) {
    --fail_starts_;
    message_.set("mock camera: no camera (scripted, %d more failing starts)", fail_starts_);
    return CameraStatus::NoCamera;
  }
  if (cfg.width <= 0 || cfg.height <= 0) {
    message_.set("mock camera: bad size %dx%d", cfg.width, cfg.height);
    return CameraStatus::Error;
  }
  cfg_ = cfg;
  running_ = true;
  disconnected_ = false;
  for (auto& h : held_) h.reset();
  ++generation_;
  ++starts_;
  message_.clear();
  return CameraStatus::Ok;
}

void MockCamera::stop() {
  std::lock_guard lock(mu_);
  running_ = false;
  cv_.notify_all();
}

CameraStatus MockCamera::next_frame(Frame& frame, std::chrono::milliseconds timeout) {
  const std::uint64_t deadline =
      clock_.now_ns() + static_cast<std::uint64_t>(std::chrono::nanoseconds(timeout).count());
  std::unique_lock lock(mu_);
  for (;;) {
    if (!running_) {
      message_.set("mock camera: not started");
      return CameraStatus::Error;
    }
    if (disconnected_) {
      message_.set("mock camera: disconnected (scripted)");
      return CameraStatus::Disconnected;
    }
    // Something to wait for: a stall, or nothing queued. The wait is on the clock, woken by
    // the script; a clock that does not move while waited on answers Timeout at once.
    const std::uint64_t now = clock_.now_ns();
    const bool have_frame =
        !injects_.empty() || cursor_ < frames_.size() || (loop_ && !frames_.empty());
    std::uint64_t until = 0;
    if (now < stall_until_ns_) {
      message_.set("mock camera: stalled (scripted)");
      until = std::min(stall_until_ns_, deadline);
    } else if (!have_frame) {
      message_.set("mock camera: no frame queued");
      until = deadline;
    }
    if (until != 0) {
      if (now >= deadline) return CameraStatus::Timeout;
      if (!clock_.wait_until(lock, cv_, until) && clock_.now_ns() < until) return CameraStatus::Timeout;
      continue;
    }

    int slot = -1;
    for (int i = 0; i < kSlots; ++i) {
      if (!held_[static_cast<std::size_t>(i)]) {
        slot = i;
        break;
      }
    }
    if (slot < 0) {
      message_.set("mock camera: all %d buffers are held by the caller (release() frames)", kSlots);
      return CameraStatus::Error;
    }

    std::shared_ptr<const Data> data;
    if (!injects_.empty()) {
      const Inject inject = injects_.front();
      injects_.pop_front();
      if (inject == Inject::Garbage) {
        PixelFormat format = PixelFormat::BGR24;
        if (!frames_.empty()) format = frames_[cursor_ < frames_.size() ? cursor_ : 0]->format;
        data = make_noise(format, cfg_.width, cfg_.height);
      } else {
        data = make_noise(PixelFormat::BGR24, std::max(2, cfg_.width / 2),
                          std::max(2, cfg_.height / 2));
      }
    } else {
      if (cursor_ >= frames_.size()) cursor_ = 0;  // have_frame: looping
      data = frames_[cursor_++];
    }

    if (data->width != cfg_.width || data->height != cfg_.height) {
      ++bad_;
      message_.set("mock camera: frame of %dx%d, configured %dx%d: dropped", data->width,
                   data->height, cfg_.width, cfg_.height);
      return CameraStatus::BadFrame;
    }
    frame.view = data->view();
    frame.timestamp_ns = now;
    frame.sequence = sequence_++;
    frame.slot = detail::encode_slot(generation_, slot);
    held_[static_cast<std::size_t>(slot)] = std::move(data);
    ++delivered_;
    return CameraStatus::Ok;
  }
}

void MockCamera::release(Frame& frame) {
  std::shared_ptr<const Data> drop;  // freed outside the lock
  {
    std::lock_guard lock(mu_);
    const int i = detail::decode_slot(frame.slot, generation_, kSlots);
    if (i >= 0) drop = std::move(held_[static_cast<std::size_t>(i)]);
  }
  frame.slot = -1;
  frame.view = FrameView{};
}

std::string MockCamera::message() const {
  return message_.get();
}

void MockCamera::queue_frame(const Image8& bgr) {
  if (bgr.channels != 3) return;
  queue_raw(PixelFormat::BGR24, bgr.width, bgr.height, bgr.data);
}

void MockCamera::queue_raw(PixelFormat format, int width, int height,
                           std::vector<std::uint8_t> data) {
  auto d = std::make_shared<Data>();
  d->format = format;
  d->width = width, d->height = height;
  d->bytes = std::move(data);
  if (!d->layout()) return;
  std::lock_guard lock(mu_);
  frames_.push_back(std::move(d));
  cv_.notify_all();
}

void MockCamera::clear_frames() {
  std::lock_guard lock(mu_);
  frames_.clear();  // held frames stay alive through held_
  cursor_ = 0;
}

void MockCamera::set_loop(bool loop) {
  std::lock_guard lock(mu_);
  loop_ = loop;
  cv_.notify_all();
}

void MockCamera::stall(std::chrono::milliseconds d) {
  std::lock_guard lock(mu_);
  stall_until_ns_ =
      clock_.now_ns() + static_cast<std::uint64_t>(std::chrono::nanoseconds(d).count());
}

void MockCamera::disconnect() {
  std::lock_guard lock(mu_);
  disconnected_ = true;
  cv_.notify_all();
}

void MockCamera::fail_starts(int n) {
  std::lock_guard lock(mu_);
  fail_starts_ = std::max(0, n);
}

void MockCamera::garbage() {
  std::lock_guard lock(mu_);
  injects_.push_back(Inject::Garbage);
  cv_.notify_all();
}

void MockCamera::wrong_size() {
  std::lock_guard lock(mu_);
  injects_.push_back(Inject::WrongSize);
  cv_.notify_all();
}

std::uint64_t MockCamera::frames_delivered() const {
  std::lock_guard lock(mu_);
  return delivered_;
}

std::uint64_t MockCamera::bad_frames() const {
  std::lock_guard lock(mu_);
  return bad_;
}

int MockCamera::starts() const {
  std::lock_guard lock(mu_);
  return starts_;
}

int MockCamera::held() const {
  std::lock_guard lock(mu_);
  return static_cast<int>(
      std::count_if(held_.begin(), held_.end(), [](const auto& h) { return h != nullptr; }));
}

bool MockCamera::running() const {
  std::lock_guard lock(mu_);
  return running_;
}

CameraConfig MockCamera::config() const {
  std::lock_guard lock(mu_);
  return cfg_;
}

// Called with mu_ held. Allocates: fault injection is a test-only path.
std::shared_ptr<const MockCamera::Data> MockCamera::make_noise(PixelFormat format, int width,
                                                               int height) {
  auto d = std::make_shared<Data>();
  d->format = format;
  d->width = width, d->height = height;
  const std::size_t w = static_cast<std::size_t>(width), h = static_cast<std::size_t>(height);
  const std::size_t c = ((w + 1) / 2) * ((h + 1) / 2);
  const bool rgb = format == PixelFormat::BGR24 || format == PixelFormat::RGB24;
  d->bytes.resize(rgb ? w * h * 3 : w * h + 2 * c);
  for (auto& b : d->bytes) {
    noise_state_ ^= noise_state_ << 13;  // xorshift64
    noise_state_ ^= noise_state_ >> 7;
    noise_state_ ^= noise_state_ << 17;
    b = static_cast<std::uint8_t>(noise_state_ >> 56);
  }
  d->layout();
  return d;
}

}  // namespace posegraph::hal
