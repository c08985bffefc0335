#pragma once
// The Modbus register map as code (docs/registers.md is the same map for PLC programmers).
//
// Pose block, from address 0 (FC04 input registers, mirrored at the same addresses by FC03):
//   [0] status bits  [1] error code  [2..3] frame sequence  [4..5] timestamp ms  [6..7] node id
//   [8] confidence 0..10000  [9..10] latency us  [11..12] dropped frames  [13] joint count
//   [14] layout flags  [15] reserved (0)
//   [16 ..]           3 x joint_count angles, int16, 0.01 degree, normalised to (-180, 180]
//   [.. if floats]    3 x joint_count angles, float32 degrees, 2 registers each (word order below)
//   [last two]        the frame sequence again, so a block read in several requests can be
//                     checked for tearing: first and last sequence must be equal.
// Every 32-bit integer is two registers, HIGH WORD FIRST (the lower address holds bits 31..16).
// Floats use the configured word order (HighFirst = "ABCD", LowFirst = word-swapped "CDAB").
//
// Control block (FC03 reads, FC06/FC16 writes when writes are allowed), addresses 1000..1003:
//   [1000] re-acquire: write 1 to request a global re-search (reads 0)
//   [1001] reset counters: write 1 to reset the dropped-frames counter (reads 0)
//   [1002] output enable: write 1/0; reads the current state
//   [1003] reserved (reads 0, only 0 may be written)
#include <cstdint>
#include <span>

#include "daemon/snapshot.h"

namespace posegraph::daemon {

struct RegisterLayout {
  enum WordOrder : std::uint8_t { HighFirst, LowFirst };
  int joint_count = 0;  // joints published, 0..kMaxJoints; fixes the block size for good
  bool floats = false;  // also publish every angle as float32
  WordOrder word_order = HighFirst;  // of the float32 registers only
};

// Pose block addresses (FC03 and FC04).
namespace reg {
inline constexpr int kStatus = 0;
inline constexpr int kError = 1;
inline constexpr int kSequence = 2;  // 32-bit, high word first
inline constexpr int kTimestampMs = 4;
inline constexpr int kNode = 6;
inline constexpr int kConfidence = 8;
inline constexpr int kLatencyUs = 9;
inline constexpr int kDropped = 11;
inline constexpr int kJointCount = 13;
inline constexpr int kLayoutFlags = 14;
inline constexpr int kReserved = 15;
inline constexpr int kAngles = 16;  // first int16 angle

// Control block addresses (FC03 reads; FC06/FC16 writes).
inline constexpr int kControlBase = 1000;
inline constexpr int kControlReacquire = 1000;
inline constexpr int kControlResetCounters = 1001;
inline constexpr int kControlOutputEnable = 1002;
inline constexpr int kControlReserved = 1003;
inline constexpr int kControlCount = 4;
}  // namespace reg

// Register 14 bits.
inline constexpr std::uint16_t kLayoutFloats = 1u << 0;  // float32 angles present
inline constexpr std::uint16_t kLayoutFloatLowFirst = 1u
                                                      << 1;  // float words low first (with bit 0)

inline constexpr int kConfidenceMax = 10000;

bool layout_valid(const RegisterLayout& layout);  // joint_count within 0..kMaxJoints
// Registers in the pose block: 16 + 3 * joints (+ 6 * joints with floats) + 2.
int pose_block_size(const RegisterLayout& layout);
int float_angles_address(const RegisterLayout& layout);  // first float register (if floats)
int end_sequence_address(const RegisterLayout& layout);  // pose_block_size - 2

inline constexpr int kMaxPoseBlockSize = reg::kAngles + 9 * kMaxJoints + 2;
static_assert(kMaxPoseBlockSize <= reg::kControlBase,
              "pose block must end below the control block");

// Writes the pose block for `s` into regs[0 .. pose_block_size) (regs must be at least that
// long). With output disabled every angle reads 0 and kStatusOutputEnabled is clear; with it
// enabled the bit is set, whatever the snapshot says. Angle slots beyond s.joint_count read 0.
void encode_pose_block(const PoseSnapshot& s, const RegisterLayout& layout, bool output_enabled,
                       std::span<std::uint16_t> regs);

// An angle normalised to (-180, 180] degrees; non-finite angles give 0.
double normalize_angle_deg(double deg);
// The int16 register value: normalised, in 0.01 degree, rounded to nearest (ties away from
// zero), kept in (-18000, 18000] and saturated at +-32767; non-finite angles give 0.
std::int16_t angle_to_centideg(float deg);

// Control block. `address` is absolute (1000..1003).
bool control_range(int address, int count);  // [address, address + count) inside the block
bool control_value_valid(int address, std::uint16_t value);
void apply_control_write(int address, std::uint16_t value, ControlRequests& control);
void encode_control_block(const ControlRequests& control, std::span<std::uint16_t> regs);

}  // namespace posegraph::daemon
