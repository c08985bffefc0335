#include "frame_queue.h"

#include <cstring>

#include "hal/system/system_clock.h"

namespace posegraph::daemon {
namespace {
const hal::SystemClock kSystemClock;
}

FrameQueue::FrameQueue(int depth, int width, int height, const hal::Clock* clock)
    : depth_(depth),
      slots_(static_cast<std::size_t>(depth + 2)),
      state_(static_cast<std::size_t>(depth + 2), State::Free),
      fifo_(static_cast<std::size_t>(depth)),
      clock_(clock ? *clock : kSystemClock),
      capacity_(static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 3) {
  for (QueuedFrame& s : slots_) s.data.resize(capacity_);
}

namespace {
// Copies one plane row by row into dst with a tight stride; returns bytes written.
std::size_t copy_plane(std::uint8_t* dst, const std::uint8_t* src, int src_stride, int row_bytes, int rows) {
  for (int y = 0; y < rows; ++y)
    std::memcpy(dst + static_cast<std::size_t>(y) * row_bytes, src + static_cast<std::size_t>(y) * src_stride,
                static_cast<std::size_t>(row_bytes));
  return static_cast<std::size_t>(row_bytes) * static_cast<std::size_t>(rows);
}
}  // namespace

bool FrameQueue::push(const hal::Frame& f, bool lossless, const std::atomic<bool>& stop) {
  const FrameView& v = f.view;
  const int w = v.width, h = v.height;
  std::size_t need = 0;
  switch (v.format) {
    case PixelFormat::BGR24:
    case PixelFormat::RGB24: need = static_cast<std::size_t>(w) * h * 3; break;
    case PixelFormat::YUV420:
    case PixelFormat::NV12: need = static_cast<std::size_t>(w) * h + 2 * static_cast<std::size_t>((w + 1) / 2) * ((h + 1) / 2); break;
  }
  if (w <= 0 || h <= 0 || need > capacity_ || !v.planes[0]) return false;

  int slot = -1;
  {
    std::unique_lock lock(mu_);
    if (lossless)
      cv_.wait(lock, [&] { return count_ < depth_ || stop.load(); });
    if (stop.load() && lossless) return false;
    for (std::size_t i = 0; i < slots_.size(); ++i)
      if (state_[i] == State::Free) {
        slot = static_cast<int>(i);
        break;
      }
    if (slot < 0) return false;  // cannot happen: depth + 2 slots
    state_[static_cast<std::size_t>(slot)] = State::Writing;
  }
  QueuedFrame& q = slots_[static_cast<std::size_t>(slot)];
  q.view = FrameView{};
  q.view.format = v.format;
  q.view.width = w, q.view.height = h;
  std::uint8_t* p = q.data.data();
  const int cw = (w + 1) / 2, ch = (h + 1) / 2;
  switch (v.format) {
    case PixelFormat::BGR24:
    case PixelFormat::RGB24:
      q.view.planes[0] = p, q.view.strides[0] = w * 3;
      copy_plane(p, v.planes[0], v.strides[0], w * 3, h);
      break;
    case PixelFormat::YUV420:
      q.view.planes[0] = p, q.view.strides[0] = w;
      p += copy_plane(p, v.planes[0], v.strides[0], w, h);
      q.view.planes[1] = p, q.view.strides[1] = cw;
      p += copy_plane(p, v.planes[1], v.strides[1], cw, ch);
      q.view.planes[2] = p, q.view.strides[2] = cw;
      copy_plane(p, v.planes[2], v.strides[2], cw, ch);
      break;
    case PixelFormat::NV12:
      q.view.planes[0] = p, q.view.strides[0] = w;
      p += copy_plane(p, v.planes[0], v.strides[0], w, h);
      q.view.planes[1] = p, q.view.strides[1] = 2 * cw;
      copy_plane(p, v.planes[1], v.strides[1], 2 * cw, ch);
      break;
  }
  q.timestamp_ns = f.timestamp_ns;
  q.sequence = f.sequence;
  {
    std::lock_guard lock(mu_);
    if (count_ == depth_) {  // full: the oldest waiting frame makes room
      const int old = fifo_[static_cast<std::size_t>(head_)];
      state_[static_cast<std::size_t>(old)] = State::Free;
      head_ = (head_ + 1) % depth_;
      --count_;
      ++dropped_;
    }
    fifo_[static_cast<std::size_t>((head_ + count_) % depth_)] = slot;
    ++count_;
    state_[static_cast<std::size_t>(slot)] = State::Queued;
  }
  cv_.notify_all();
  return true;
}

QueuedFrame* FrameQueue::pop(std::chrono::milliseconds timeout) {
  const std::uint64_t deadline =
      clock_.now_ns() + static_cast<std::uint64_t>(std::chrono::nanoseconds(timeout).count());
  std::unique_lock lock(mu_);
  while (count_ == 0 && !kicked_) {
    const bool woken = clock_.wait_until(lock, cv_, deadline);
    if (!woken && (count_ == 0 || clock_.now_ns() < deadline)) break;  // timed out
  }
  kicked_ = false;
  if (count_ == 0) return nullptr;
  const int slot = fifo_[static_cast<std::size_t>(head_)];
  head_ = (head_ + 1) % depth_;
  --count_;
  state_[static_cast<std::size_t>(slot)] = State::Reading;
  lock.unlock();
  cv_.notify_all();  // a lossless producer may be waiting for room
  return &slots_[static_cast<std::size_t>(slot)];
}

void FrameQueue::done(QueuedFrame* f) {
  if (!f) return;
  std::lock_guard lock(mu_);
  state_[static_cast<std::size_t>(f - slots_.data())] = State::Free;
}

void FrameQueue::kick() {
  {
    std::lock_guard lock(mu_);
    kicked_ = true;
  }
  cv_.notify_all();
}

void FrameQueue::wake() { cv_.notify_all(); }

}  // namespace posegraph::daemon
