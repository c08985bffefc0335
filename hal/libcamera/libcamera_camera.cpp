#include "hal/libcamera/libcamera_camera.h"

#include <libcamera/libcamera.h>
#include <sys/mman.h>

#include <algorithm>
#include <array>
#include <atomic>
#include <cerrno>
#include <cmath>
#include <condition_variable>
#include <cstring>
#include <ctime>
#include <mutex>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <vector>

#include "hal/detail/slot.h"
#include "hal/detail/status_message.h"
#include "hal/libcamera/libcamera_compat.h"
#include "hal/log/log.h"

namespace posegraph::hal {
namespace {
namespace lc = libcamera;

// libcamera aborts the process when a second CameraManager is built, so every instance shares
// one, alive while any of them is started. Creation and the last release happen under one lock:
// a new manager is never built while the previous one is still being destroyed.
// It also records which camera ids an instance owns: Camera::acquire() is not synchronised
// within a process (two threads can both acquire one camera, and libcamera then aborts when
// both start it), so one instance claims an id here first and a second gets "camera busy".
class ManagerRegistry {
 public:
  static std::shared_ptr<lc::CameraManager> acquire(int& err) {
    std::lock_guard lock(mu());
    err = 0;
    if (auto m = weak().lock()) return m;
    auto m = std::make_shared<lc::CameraManager>();
    err = m->start();
    if (err < 0) return nullptr;  // destroyed here, under the lock
    weak() = m;
    return m;
  }
  static void release(std::shared_ptr<lc::CameraManager>& m) {
    std::lock_guard lock(mu());
    m.reset();
  }
  // False when another instance owns the camera.
  static bool claim(const std::string& id) {
    std::lock_guard lock(mu());
    return owned().insert(id).second;
  }
  static void unclaim(const std::string& id) {
    std::lock_guard lock(mu());
    owned().erase(id);
  }

 private:
  // Never destroyed: an instance may be stopped during static destruction.
  static std::mutex& mu() {
    static auto* m = new std::mutex;
    return *m;
  }
  static std::weak_ptr<lc::CameraManager>& weak() {
    static auto* w = new std::weak_ptr<lc::CameraManager>;
    return *w;
  }
  static std::set<std::string>& owned() {
    static auto* o = new std::set<std::string>;
    return *o;
  }
};

// A read-only mapping of a dmabuf, unmapped on destruction.
class Mapping {
 public:
  Mapping(void* addr, std::size_t len) : addr_(addr), len_(len) {}
  ~Mapping() {
    if (addr_ != MAP_FAILED) ::munmap(addr_, len_);
  }
  Mapping(Mapping&& o) noexcept
      : addr_(std::exchange(o.addr_, MAP_FAILED)), len_(std::exchange(o.len_, 0)) {}
  Mapping& operator=(Mapping&&) = delete;
  Mapping(const Mapping&) = delete;
  Mapping& operator=(const Mapping&) = delete;
  const std::uint8_t* data() const { return static_cast<const std::uint8_t*>(addr_); }

 private:
  void* addr_ = MAP_FAILED;
  std::size_t len_ = 0;
};

struct FormatChoice {
  lc::PixelFormat lc;
  PixelFormat ours;
};

// What the segmentation reads. libcamera's RGB888 is B,G,R in memory (our BGR24), BGR888 R,G,B.
const std::array<FormatChoice, 4>& readable_formats() {
  static const std::array<FormatChoice, 4> formats = {{
      {lc::formats::YUV420, PixelFormat::YUV420},
      {lc::formats::NV12, PixelFormat::NV12},
      {lc::formats::RGB888, PixelFormat::BGR24},
      {lc::formats::BGR888, PixelFormat::RGB24},
  }};
  return formats;
}

std::optional<PixelFormat> readable(const lc::PixelFormat& f) {
  for (const FormatChoice& c : readable_formats())
    if (c.lc == f) return c.ours;
  return std::nullopt;
}

std::uint64_t monotonic_ns() {
  timespec ts{};
  clock_gettime(CLOCK_MONOTONIC, &ts);
  return static_cast<std::uint64_t>(ts.tv_sec) * 1'000'000'000u +
         static_cast<std::uint64_t>(ts.tv_nsec);
}

class LibcameraCamera final : public Camera {
 public:
  LibcameraCamera() = default;
  ~LibcameraCamera() override { stop(); }
  LibcameraCamera(const LibcameraCamera&) = delete;
  LibcameraCamera& operator=(const LibcameraCamera&) = delete;

  CameraStatus start(const CameraConfig& cfg) override {
    std::lock_guard ctl(ctl_mu_);
    try {
      const CameraStatus st = start_locked(cfg);
      if (st != CameraStatus::Ok) stop_locked();
      return st;
    } catch (const std::exception& e) {  // allocation failure: never past the API
      message_.set("libcamera: start: %s", e.what());
      stop_locked();
      return CameraStatus::Error;
    }
  }

  void stop() override {
    std::lock_guard ctl(ctl_mu_);
    stop_locked();
  }

  CameraStatus next_frame(Frame& frame, std::chrono::milliseconds timeout) override {
    if (!running_.load()) {
      message_.set("libcamera: camera not started");
      return CameraStatus::Error;
    }
    lc::Request* r = nullptr;
    {
      std::unique_lock lock(mu_);
      if (!disconnected_ && count_ == 0 && in_camera_ == 0) {
        message_.set("libcamera: all %zu buffers are held by the caller (release() frames)",
                     held_.size());
        return CameraStatus::Error;
      }
      cv_.wait_for(lock, timeout, [this] { return disconnected_ || count_ > 0; });
      if (disconnected_) return CameraStatus::Disconnected;  // message set where detected
      if (count_ == 0) {
        message_.set("libcamera: camera %s: no frame within %lld ms", camera_->id().c_str(),
                     static_cast<long long>(timeout.count()));
        return CameraStatus::Timeout;
      }
      r = ring_[head_];
      head_ = (head_ + 1) % ring_.size();
      --count_;
      --in_camera_;
    }
    const auto index = static_cast<std::size_t>(r->cookie());
    if (r->status() == lc::Request::RequestCancelled) {
      std::lock_guard lock(mu_);
      disconnected_ = true;
      message_.set("libcamera: camera %s: request cancelled (the camera stopped streaming)",
                   camera_->id().c_str());
      return CameraStatus::Disconnected;
    }
    const lc::FrameBuffer* buffer = r->findBuffer(stream_);
    if (!buffer || buffer->metadata().status != lc::FrameMetadata::FrameSuccess) {
      message_.set("libcamera: camera %s: frame %u: capture error, dropped", camera_->id().c_str(),
                   buffer ? buffer->metadata().sequence : 0u);
      std::lock_guard ctl(ctl_mu_);
      requeue(index);
      return CameraStatus::BadFrame;
    }
    std::uint32_t generation = 0;
    {
      std::lock_guard lock(mu_);
      held_[index] = 1;
      generation = generation_;
    }
    const lc::FrameMetadata& md = buffer->metadata();
    frame.view = views_[index];
    frame.timestamp_ns = md.timestamp != 0 ? md.timestamp : monotonic_ns();
    frame.sequence = md.sequence;
    frame.slot = detail::encode_slot(generation, static_cast<int>(index));
    return CameraStatus::Ok;
  }

  void release(Frame& frame) override {
    {
      std::lock_guard ctl(ctl_mu_);
      int index = -1;
      {
        std::lock_guard lock(mu_);
        index = detail::decode_slot(frame.slot, generation_, static_cast<int>(held_.size()));
        if (index >= 0 && held_[static_cast<std::size_t>(index)] == 0) index = -1;
        if (index >= 0) held_[static_cast<std::size_t>(index)] = 0;
      }
      if (index >= 0 && running_.load()) requeue(static_cast<std::size_t>(index));
    }
    frame.slot = -1;
    frame.view = FrameView{};
  }

  std::string message() const override { return message_.get(); }
  const char* backend_name() const override { return "libcamera"; }
  StreamInfo stream_info() const override {
    std::lock_guard lock(info_mu_);
    return info_;
  }

 private:
  CameraStatus start_locked(const CameraConfig& cfg);
  CameraStatus map_buffers(PixelFormat format, unsigned int stride);
  void set_info(const CameraConfig& cfg, const lc::StreamConfiguration& sc,
                const std::vector<lc::PixelFormat>& offered, PixelFormat format, double fps);
  void stop_locked();
  void requeue(std::size_t index);  // ctl_mu_ held

  // libcamera's thread: hand over only.
  void on_request_completed(lc::Request* r) {
    std::lock_guard lock(mu_);
    if (count_ < ring_.size()) {
      ring_[(head_ + count_) % ring_.size()] = r;
      ++count_;
    }
    cv_.notify_one();
  }
  void on_camera_removed(std::shared_ptr<lc::Camera> cam) {
    std::lock_guard lock(mu_);
    if (!cam || cam.get() != active_) return;
    disconnected_ = true;
    message_.set("libcamera: camera %s was removed", cam->id().c_str());
    cv_.notify_all();
  }

  // Owner state; start/stop and requeue hold ctl_mu_ (lock order: ctl_mu_, then mu_).
  std::mutex ctl_mu_;
  std::shared_ptr<lc::CameraManager> cm_;
  std::shared_ptr<lc::Camera> camera_;
  bool claimed_ = false;  // in ManagerRegistry's owned ids
  bool acquired_ = false;
  bool started_ = false;
  bool completed_connected_ = false;
  bool removed_connected_ = false;
  std::unique_ptr<lc::CameraConfiguration> config_;
  lc::Stream* stream_ = nullptr;
  std::unique_ptr<lc::FrameBufferAllocator> allocator_;
  std::vector<std::unique_ptr<lc::Request>> requests_;  // index = cookie
  std::vector<Mapping> mappings_;
  std::vector<FrameView> views_;  // per request, into mappings_
  CameraConfig cfg_;
  std::atomic<bool> running_{false};

  // Shared with libcamera's thread.
  std::mutex mu_;
  std::condition_variable cv_;
  std::vector<lc::Request*> ring_;  // completed, not yet taken (fixed capacity)
  std::size_t head_ = 0, count_ = 0;
  std::size_t in_camera_ = 0;  // queued to libcamera or waiting in ring_
  std::vector<char> held_;     // per request: handed to the caller
  const lc::Camera* active_ = nullptr;
  bool disconnected_ = false;
  bool stopping_ = false;
  std::uint32_t generation_ = 0;

  detail::StatusMessage message_;
  mutable std::mutex info_mu_;
  StreamInfo info_;  // set by a successful start(), cleared by stop()
};

CameraStatus LibcameraCamera::start_locked(const CameraConfig& cfg) {
  stop_locked();
  cfg_ = cfg;
  if (cfg.width <= 0 || cfg.height <= 0) {
    message_.set("libcamera: bad frame size %dx%d", cfg.width, cfg.height);
    return CameraStatus::Error;
  }
  int err = 0;
  cm_ = ManagerRegistry::acquire(err);
  if (!cm_ && err == -ENODEV) {  // libcamera without udev finds no media devices in sysfs
    message_.set("no camera found (libcamera: no media devices: %s)", std::strerror(-err));
    return CameraStatus::NoCamera;
  }
  if (!cm_) {
    message_.set("libcamera: camera manager failed to start: %s", std::strerror(-err));
    return CameraStatus::Error;
  }
  cm_->cameraRemoved.connect(this, &LibcameraCamera::on_camera_removed);
  removed_connected_ = true;

  const std::vector<std::shared_ptr<lc::Camera>> cameras = cm_->cameras();
  if (cameras.empty()) {
    message_.set("no camera found");
    return CameraStatus::NoCamera;
  }
  camera_ = cfg.id.empty() ? cameras.front() : cm_->get(cfg.id);
  if (!camera_) {
    std::string ids;
    for (const auto& c : cameras) ids += (ids.empty() ? "" : ", ") + c->id();
    message_.set("no camera '%s' (libcamera has: %s)", cfg.id.c_str(), ids.c_str());
    return CameraStatus::NoCamera;
  }
  const char* id = camera_->id().c_str();
  if (!ManagerRegistry::claim(camera_->id())) {
    message_.set("camera busy: libcamera camera %s is already streaming to another posegraph camera in this process",
                 id);
    camera_.reset();
    return CameraStatus::Error;
  }
  claimed_ = true;
  {
    std::lock_guard lock(mu_);
    active_ = camera_.get();
  }
  if ((err = camera_->acquire()) < 0) {
    message_.set(err == -EBUSY ? "camera busy: libcamera camera %s is in use by another process (%s)"
                               : "libcamera: camera %s: cannot acquire: %s",
                 id, std::strerror(-err));
    return CameraStatus::Error;
  }
  acquired_ = true;

  const std::vector<lc::StreamRole> roles{lc::StreamRole::Viewfinder};
  config_ = camera_->generateConfiguration(roles);
  if (!config_ || config_->empty()) {
    message_.set("libcamera: camera %s: no viewfinder configuration", id);
    return CameraStatus::Error;
  }
  lc::StreamConfiguration& sc = config_->at(0);
  const std::vector<lc::PixelFormat> offered = sc.formats().pixelformats();
  std::vector<FormatChoice> order;
  for (const FormatChoice& c : readable_formats())
    if (c.ours == cfg.format) order.push_back(c);
  for (const FormatChoice& c : readable_formats())
    if (c.ours != cfg.format) order.push_back(c);
  std::optional<PixelFormat> format;
  for (const FormatChoice& c : order) {
    if (!offered.empty() && std::find(offered.begin(), offered.end(), c.lc) == offered.end())
      continue;
    sc.pixelFormat = c.lc;
    sc.size = lc::Size(static_cast<unsigned int>(cfg.width), static_cast<unsigned int>(cfg.height));
    if (config_->validate() == lc::CameraConfiguration::Invalid) continue;
    format = readable(sc.pixelFormat);
    if (format) break;
  }
  if (!format) {
    std::string names;
    for (const auto& f : offered) names += (names.empty() ? "" : ", ") + f.toString();
    message_.set(
        "libcamera: camera %s offers no format posegraph reads (YUV420, NV12, "
        "RGB888, BGR888); it offers: %s",
        id, names.c_str());
    return CameraStatus::Error;
  }
  if (sc.size.width != static_cast<unsigned int>(cfg.width) ||
      sc.size.height != static_cast<unsigned int>(cfg.height)) {
    message_.set("libcamera: camera %s cannot deliver %dx%d (nearest: %s)", id, cfg.width,
                 cfg.height, sc.size.toString().c_str());
    return CameraStatus::Error;
  }
  if ((err = camera_->configure(config_.get())) < 0) {
    message_.set("libcamera: camera %s: configure %s: %s", id, sc.toString().c_str(),
                 std::strerror(-err));
    return CameraStatus::Error;
  }
  stream_ = sc.stream();

  allocator_ = std::make_unique<lc::FrameBufferAllocator>(camera_);
  if ((err = allocator_->allocate(stream_)) < 0) {
    message_.set("libcamera: camera %s: cannot allocate buffers: %s", id, std::strerror(-err));
    return CameraStatus::Error;
  }
  const auto& buffers = allocator_->buffers(stream_);
  if (buffers.empty() || buffers.size() > static_cast<std::size_t>(detail::kMaxSlots)) {
    message_.set("libcamera: camera %s: %zu buffers allocated", id, buffers.size());
    return CameraStatus::Error;
  }
  const CameraStatus mapped = map_buffers(*format, sc.stride);
  if (mapped != CameraStatus::Ok) return mapped;
  for (std::size_t i = 0; i < buffers.size(); ++i) {
    std::unique_ptr<lc::Request> req = camera_->createRequest(i);
    if (!req || (err = req->addBuffer(stream_, buffers[i].get())) < 0) {
      message_.set("libcamera: camera %s: cannot create request %zu: %s", id, i,
                   std::strerror(req ? -err : ENOMEM));
      return CameraStatus::Error;
    }
    requests_.push_back(std::move(req));
  }
  {
    std::lock_guard lock(mu_);
    ring_.assign(requests_.size(), nullptr);
    head_ = count_ = 0;
    in_camera_ = 0;
    held_.assign(requests_.size(), 0);
    disconnected_ = false;
    stopping_ = false;
    ++generation_;
  }
  camera_->requestCompleted.connect(this, &LibcameraCamera::on_request_completed);
  completed_connected_ = true;

  lc::ControlList controls(camera_->controls());
  double fps = 0.0;
  const auto duration = camera_->controls().find(lc::controls::FrameDurationLimits.id());
  if (cfg.fps > 0 && duration != camera_->controls().end()) {
    auto us = static_cast<std::int64_t>(std::llround(1e6 / cfg.fps));
    const std::int64_t lo = duration->second.min().get<std::int64_t>();
    const std::int64_t hi = duration->second.max().get<std::int64_t>();
    if (lo > 0 && hi >= lo) us = std::clamp(us, lo, hi);
    const std::array<std::int64_t, 2> limits{us, us};
    controls.set(lc::controls::FrameDurationLimits, lc::Span<const std::int64_t, 2>(limits));
    fps = 1e6 / static_cast<double>(us);
  }
  if ((err = camera_->start(&controls)) < 0) {
    message_.set("libcamera: camera %s: start: %s", id, std::strerror(-err));
    return CameraStatus::Error;
  }
  started_ = true;
  set_info(cfg, sc, offered, *format, fps);
  running_.store(true);
  for (auto& req : requests_) {
    {
      std::lock_guard lock(mu_);
      ++in_camera_;
    }
    if ((err = camera_->queueRequest(req.get())) < 0) {
      message_.set("libcamera: camera %s: cannot queue a request: %s", id, std::strerror(-err));
      return CameraStatus::Error;
    }
  }
  message_.clear();
  return CameraStatus::Ok;
}

// Maps every buffer once and precomputes its FrameView. Planes sharing a dmabuf (one fd with
// offsets) share one mapping; a single-plane buffer of a planar format is split by the stride.
CameraStatus LibcameraCamera::map_buffers(PixelFormat format, unsigned int stride) {
  const char* id = camera_->id().c_str();
  const std::size_t w = static_cast<std::size_t>(cfg_.width);
  const std::size_t h = static_cast<std::size_t>(cfg_.height);
  const std::size_t cw = (w + 1) / 2, ch = (h + 1) / 2;
  const bool rgb = format == PixelFormat::BGR24 || format == PixelFormat::RGB24;
  const std::size_t planes_needed = format == PixelFormat::YUV420 ? 3 : rgb ? 1 : 2;
  const std::size_t s0 = stride != 0 ? stride : (rgb ? 3 * w : w);
  std::array<std::size_t, 3> strides{s0, 0, 0}, rows{h, ch, ch}, row_bytes{rgb ? 3 * w : w, 0, 0};
  if (format == PixelFormat::YUV420) {
    strides[1] = strides[2] = s0 / 2;
    row_bytes[1] = row_bytes[2] = cw;
  } else if (format == PixelFormat::NV12) {
    strides[1] = s0;
    row_bytes[1] = 2 * cw;
  }
  auto plane_bytes = [&](std::size_t i) { return strides[i] * (rows[i] - 1) + row_bytes[i]; };

  const auto& buffers = allocator_->buffers(stream_);
  mappings_.reserve(buffers.size() * 3);
  views_.reserve(buffers.size());
  for (const auto& b : buffers) {
    lc_compat::Planes planes = lc_compat::planes(*b);  // a const reference (0.0.3) or a span of const planes (0.7)
    if (planes.empty() || (planes.size() != 1 && planes.size() < planes_needed)) {
      message_.set("libcamera: camera %s: buffer has %zu planes, %zu needed", id, planes.size(),
                   planes_needed);
      return CameraStatus::Error;
    }
    std::array<const std::uint8_t*, 3> base{};
    const std::size_t n = std::min<std::size_t>(planes.size(), 3);
    for (std::size_t p = 0; p < n; ++p) {
      if (planes[p].offset == lc::FrameBuffer::Plane::kInvalidOffset) {
        message_.set("libcamera: camera %s: buffer plane without offset", id);
        return CameraStatus::Error;
      }
      const int fd = planes[p].fd.get();
      for (std::size_t q = 0; q < p && !base[p]; ++q)
        if (planes[q].fd.get() == fd) base[p] = base[q] - planes[q].offset + planes[p].offset;
      if (base[p]) continue;
      std::size_t len = 0;
      for (std::size_t q = p; q < planes.size(); ++q)
        if (planes[q].fd.get() == fd)
          len = std::max<std::size_t>(len, std::size_t{planes[q].offset} + planes[q].length);
      void* addr = ::mmap(nullptr, len, PROT_READ, MAP_SHARED, fd, 0);
      if (addr == MAP_FAILED) {
        message_.set("libcamera: camera %s: cannot map a buffer: %s", id, std::strerror(errno));
        return CameraStatus::Error;
      }
      mappings_.emplace_back(addr, len);
      base[p] = mappings_.back().data() + planes[p].offset;
    }
    FrameView v;
    v.format = format;
    v.width = cfg_.width, v.height = cfg_.height;
    if (planes.size() >= planes_needed) {
      for (std::size_t i = 0; i < planes_needed; ++i) {
        if (planes[i].length < plane_bytes(i)) {
          message_.set("libcamera: camera %s: plane %zu holds %u bytes, %zu needed", id, i,
                       planes[i].length, plane_bytes(i));
          return CameraStatus::Error;
        }
        v.planes[i] = base[i];
      }
    } else {  // one plane holding all of a planar format
      std::size_t offset = 0, need = 0;
      for (std::size_t i = 0; i < planes_needed; ++i) {
        v.planes[i] = base[0] + offset;
        need = offset + plane_bytes(i);
        offset += strides[i] * rows[i];
      }
      if (planes[0].length < need) {
        message_.set("libcamera: camera %s: buffer holds %u bytes, %zu needed", id,
                     planes[0].length, need);
        return CameraStatus::Error;
      }
    }
    for (std::size_t i = 0; i < planes_needed; ++i) v.strides[i] = static_cast<int>(strides[i]);
    views_.push_back(v);
  }
  return CameraStatus::Ok;
}

void LibcameraCamera::requeue(std::size_t index) {
  {
    std::lock_guard lock(mu_);
    if (disconnected_ || stopping_ || !started_) return;
    ++in_camera_;
  }
  lc::Request* r = requests_[index].get();
  r->reuse(lc::Request::ReuseBuffers);
  const int err = camera_->queueRequest(r);
  if (err < 0) {
    std::lock_guard lock(mu_);
    --in_camera_;
    disconnected_ = true;
    message_.set("libcamera: camera %s: cannot queue a request: %s", camera_->id().c_str(),
                 std::strerror(-err));
    cv_.notify_all();
  }
}

void LibcameraCamera::set_info(const CameraConfig& cfg, const lc::StreamConfiguration& sc,
                               const std::vector<lc::PixelFormat>& offered, PixelFormat format,
                               double fps) {
  std::string asked = "?", offers;
  for (const FormatChoice& c : readable_formats())
    if (c.ours == cfg.format) asked = c.lc.toString();
  for (const auto& f : offered) offers += (offers.empty() ? "" : ", ") + f.toString();
  char rate[48] = "frame rate not settable";
  if (fps > 0) std::snprintf(rate, sizeof rate, "%.3g fps", fps);
  char text[256];
  std::snprintf(text, sizeof text, "camera %s: %s %s stride %u, %s (asked %s; offers %s)",
                camera_->id().c_str(), sc.pixelFormat.toString().c_str(), sc.size.toString().c_str(),
                sc.stride, rate, asked.c_str(), offers.empty() ? "any" : offers.c_str());
  // What the camera settled on, once per start (the daemon logs the backend it streams from).
  log(LogLevel::Info, "camera", "libcamera: negotiated %s", text);
  std::lock_guard lock(info_mu_);
  info_.format = format;
  info_.width = static_cast<int>(sc.size.width);
  info_.height = static_cast<int>(sc.size.height);
  info_.stride = static_cast<int>(sc.stride);
  info_.fps = fps;
  info_.text = text;
}

void LibcameraCamera::stop_locked() {
  running_.store(false);
  {
    std::lock_guard lock(info_mu_);
    info_ = StreamInfo{};
  }
  {
    std::lock_guard lock(mu_);
    stopping_ = true;
    cv_.notify_all();
  }
  // Cancels what is queued; the completions arrive (and are ignored) before stop() returns.
  if (started_) camera_->stop();
  started_ = false;
  if (completed_connected_) camera_->requestCompleted.disconnect(this);
  completed_connected_ = false;
  if (removed_connected_) cm_->cameraRemoved.disconnect(this);
  removed_connected_ = false;
  {
    std::lock_guard lock(mu_);
    head_ = count_ = 0;
    in_camera_ = 0;
    std::fill(held_.begin(), held_.end(), 0);
    active_ = nullptr;
    disconnected_ = false;
    stopping_ = false;
    ++generation_;  // frames still held are stale
  }
  requests_.clear();
  views_.clear();
  mappings_.clear();
  if (allocator_ && stream_) allocator_->free(stream_);
  allocator_.reset();
  stream_ = nullptr;
  config_.reset();
  if (acquired_) camera_->release();
  acquired_ = false;
  if (claimed_) ManagerRegistry::unclaim(camera_->id());
  claimed_ = false;
  camera_.reset();
  if (cm_) ManagerRegistry::release(cm_);
}

}  // namespace

std::unique_ptr<Camera> make_libcamera_camera() {
  return std::make_unique<LibcameraCamera>();
}

bool libcamera_supported() {
  return true;
}

}  // namespace posegraph::hal
