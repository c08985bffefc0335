#pragma once
// Plain image buffers and views. Views never own; buffers are allocated once and reused.
#include <cstdint>
#include <vector>

namespace posegraph {

struct Rect {
  int x = 0, y = 0, width = 0, height = 0;
  bool empty() const { return width <= 0 || height <= 0; }
  bool operator==(const Rect&) const = default;
};

enum class PixelFormat : std::uint8_t {
  BGR24,    // OpenCV's default colour order, 3 bytes per pixel
  RGB24,
  YUV420,   // planar I420: Y plane, then U and V at half resolution (libcamera "YUV420")
  NV12,     // Y plane, then interleaved UV at half resolution
};

// A colour frame as delivered by a decoder or a camera (no ownership).
struct FrameView {
  PixelFormat format = PixelFormat::BGR24;
  int width = 0, height = 0;
  const std::uint8_t* planes[3] = {nullptr, nullptr, nullptr};
  int strides[3] = {0, 0, 0};  // bytes per row of each plane
};

// A BGR24 view of interleaved rows: an Image8, or a decoded picture (OpenCV's CV_8UC3:
// data, cols, rows, step).
inline FrameView bgr_view(const std::uint8_t* data, int width, int height, int stride) {
  FrameView v;
  v.format = PixelFormat::BGR24;
  v.width = width, v.height = height;
  v.planes[0] = data;
  v.strides[0] = stride;
  return v;
}

// Owning interleaved 8-bit image (1 or 3 channels).
struct Image8 {
  int width = 0, height = 0, channels = 1;
  std::vector<std::uint8_t> data;

  Image8() = default;
  Image8(int w, int h, int c, std::uint8_t fill = 0)
      : width(w), height(h), channels(c), data(static_cast<std::size_t>(w) * h * c, fill) {}
  int stride() const { return width * channels; }
  std::uint8_t* row(int y) { return data.data() + static_cast<std::size_t>(y) * stride(); }
  const std::uint8_t* row(int y) const {
    return data.data() + static_cast<std::size_t>(y) * stride();
  }
  // A BGR24 (channels == 3) view of this image.
  FrameView view_bgr() const { return bgr_view(data.data(), width, height, stride()); }
};

}  // namespace posegraph
