#include "daemon/modbus/registers.h"

#include <algorithm>
#include <bit>
#include <cassert>
#include <cmath>

namespace posegraph::daemon {

const char* error_code_name(ErrorCode e) {
  switch (e) {
    case ErrorCode::None:
      return "none";
    case ErrorCode::NoCamera:
      return "no_camera";
    case ErrorCode::CameraTimeout:
      return "camera_timeout";
    case ErrorCode::CameraDisconnected:
      return "camera_disconnected";
    case ErrorCode::BadFrames:
      return "bad_frames";
    case ErrorCode::CameraError:
      return "camera_error";
    case ErrorCode::GpioError:
      return "gpio_error";
    case ErrorCode::EndOfInput:
      return "end_of_input";
  }
  return "?";
}

namespace {

int clamped_joints(const RegisterLayout& layout) {
  return std::clamp(layout.joint_count, 0, kMaxJoints);
}

// 32-bit values: high word at the lower address, the convention of the whole map.
void put_u32(std::span<std::uint16_t> regs, int at, std::uint32_t v) {
  regs[static_cast<std::size_t>(at)] = static_cast<std::uint16_t>(v >> 16);
  regs[static_cast<std::size_t>(at) + 1] = static_cast<std::uint16_t>(v & 0xFFFFu);
}

}  // namespace

bool layout_valid(const RegisterLayout& layout) {
  return layout.joint_count >= 0 && layout.joint_count <= kMaxJoints &&
         (layout.word_order == RegisterLayout::HighFirst ||
          layout.word_order == RegisterLayout::LowFirst);
}

int pose_block_size(const RegisterLayout& layout) {
  const int j = clamped_joints(layout);
  return reg::kAngles + 3 * j + (layout.floats ? 6 * j : 0) + 2;
}

int float_angles_address(const RegisterLayout& layout) {
  return reg::kAngles + 3 * clamped_joints(layout);
}

int end_sequence_address(const RegisterLayout& layout) {
  return pose_block_size(layout) - 2;
}

double normalize_angle_deg(double deg) {
  if (!std::isfinite(deg)) return 0.0;
  double x = std::fmod(deg, 360.0);  // (-360, 360), sign of deg
  if (x > 180.0) {
    x -= 360.0;
  } else if (x <= -180.0) {
    x += 360.0;
  }
  return x;
}

std::int16_t angle_to_centideg(float deg) {
  if (!std::isfinite(deg)) return 0;
  long c = std::lround(normalize_angle_deg(static_cast<double>(deg)) * 100.0);
  // Rounding can land on -180.00 (e.g. -179.996), which is +180.00 in (-180, 180].
  if (c <= -18000) c += 36000;
  return static_cast<std::int16_t>(std::clamp(c, -32767L, 32767L));
}

void encode_pose_block(const PoseSnapshot& s, const RegisterLayout& layout, bool output_enabled,
                       std::span<std::uint16_t> regs) {
  const int size = pose_block_size(layout);
  assert(regs.size() >= static_cast<std::size_t>(size));
  if (regs.size() < static_cast<std::size_t>(size)) return;
  const int joints = clamped_joints(layout);
  std::fill_n(regs.begin(), size, std::uint16_t{0});

  std::uint16_t status = static_cast<std::uint16_t>(s.status & ~kStatusOutputEnabled);
  if (output_enabled) status = static_cast<std::uint16_t>(status | kStatusOutputEnabled);
  regs[reg::kStatus] = status;
  regs[reg::kError] = static_cast<std::uint16_t>(s.error);
  put_u32(regs, reg::kSequence, s.sequence);
  put_u32(regs, reg::kTimestampMs, s.timestamp_ms);
  put_u32(regs, reg::kNode, s.node);
  regs[reg::kConfidence] = std::min<std::uint16_t>(s.confidence, kConfidenceMax);
  put_u32(regs, reg::kLatencyUs, s.latency_us);
  put_u32(regs, reg::kDropped, s.dropped);
  regs[reg::kJointCount] = static_cast<std::uint16_t>(joints);
  std::uint16_t flags = 0;
  if (layout.floats) {
    flags |= kLayoutFloats;
    if (layout.word_order == RegisterLayout::LowFirst) flags |= kLayoutFloatLowFirst;
  }
  regs[reg::kLayoutFlags] = flags;
  regs[reg::kReserved] = 0;

  const int published = output_enabled ? 3 * std::min<int>(joints, s.joint_count) : 0;
  for (int i = 0; i < published; ++i) {
    const float a = s.angles_deg[static_cast<std::size_t>(i)];
    regs[static_cast<std::size_t>(reg::kAngles + i)] =
        static_cast<std::uint16_t>(angle_to_centideg(a));
    if (layout.floats) {
      const float f = static_cast<float>(normalize_angle_deg(static_cast<double>(a)));
      const std::uint32_t bits = std::bit_cast<std::uint32_t>(f);
      const std::size_t at = static_cast<std::size_t>(float_angles_address(layout) + 2 * i);
      const auto hi = static_cast<std::uint16_t>(bits >> 16);
      const auto lo = static_cast<std::uint16_t>(bits & 0xFFFFu);
      const bool low_first = layout.word_order == RegisterLayout::LowFirst;
      regs[at] = low_first ? lo : hi;
      regs[at + 1] = low_first ? hi : lo;
    }
  }
  put_u32(regs, size - 2, s.sequence);
}

bool control_range(int address, int count) {
  return count >= 1 && address >= reg::kControlBase &&
         address + count <= reg::kControlBase + reg::kControlCount;
}

bool control_value_valid(int address, std::uint16_t value) {
  switch (address) {
    case reg::kControlReacquire:
    case reg::kControlResetCounters:
    case reg::kControlOutputEnable:
      return value <= 1;
    case reg::kControlReserved:
      return value == 0;
    default:
      return false;
  }
}

void apply_control_write(int address, std::uint16_t value, ControlRequests& control) {
  switch (address) {
    case reg::kControlReacquire:
      if (value == 1) control.reacquire.store(true);
      break;
    case reg::kControlResetCounters:
      if (value == 1) control.reset_counters.store(true);
      break;
    case reg::kControlOutputEnable:
      control.output_enabled.store(value == 1);
      break;
    default:
      break;
  }
}

void encode_control_block(const ControlRequests& control, std::span<std::uint16_t> regs) {
  assert(regs.size() >= static_cast<std::size_t>(reg::kControlCount));
  if (regs.size() < static_cast<std::size_t>(reg::kControlCount)) return;
  regs[0] = 0;  // re-acquire is a trigger
  regs[1] = 0;  // so is reset counters
  regs[2] = control.output_enabled.load() ? 1 : 0;
  regs[3] = 0;
}

}  // namespace posegraph::daemon
