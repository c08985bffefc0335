// The Modbus register map: every field of the pose block, the 32-bit and float word orders,
// angle rounding/normalisation, the tearing check and the control block. Expected values are
// written out by hand (not decoded with the code under test).
#include "daemon/modbus/registers.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <random>
#include <set>
#include <string>
#include <vector>

using namespace posegraph::daemon;

namespace {

std::vector<std::uint16_t> encode(const PoseSnapshot& s, const RegisterLayout& l,
                                  bool output = true) {
  std::vector<std::uint16_t> r(static_cast<std::size_t>(pose_block_size(l)), 0xDEAD);
  encode_pose_block(s, l, output, r);
  return r;
}

PoseSnapshot sample_snapshot() {
  PoseSnapshot s;
  s.status = kStatusOnline | kStatusReady | kStatusTracking;
  s.error = ErrorCode::CameraTimeout;
  s.sequence = 0x12345678u;
  s.timestamp_ms = 0x9ABCDEF0u;
  s.node = 0x00010002u;
  s.confidence = 8765;
  s.latency_us = 0x0003A5C1u;
  s.dropped = 0xFFFF0001u;
  s.joint_count = 2;
  const float a[6] = {10.0f, -20.5f, 179.99f, 0.0f, 45.25f, -0.01f};
  for (int i = 0; i < 6; ++i) s.angles_deg[static_cast<std::size_t>(i)] = a[i];
  return s;
}

std::uint16_t u(int v) {
  return static_cast<std::uint16_t>(static_cast<std::int16_t>(v));
}

}  // namespace

TEST(Registers, BlockSizeAndAddresses) {
  EXPECT_EQ(pose_block_size({0, false, RegisterLayout::HighFirst}), 18);
  EXPECT_EQ(pose_block_size({4, false, RegisterLayout::HighFirst}), 16 + 12 + 2);
  EXPECT_EQ(pose_block_size({4, true, RegisterLayout::HighFirst}), 16 + 12 + 24 + 2);
  EXPECT_EQ(pose_block_size({32, true, RegisterLayout::LowFirst}), 306);
  EXPECT_EQ(kMaxPoseBlockSize, 306);
  EXPECT_EQ(float_angles_address({4, true, RegisterLayout::HighFirst}), 28);
  EXPECT_EQ(end_sequence_address({4, true, RegisterLayout::HighFirst}), 52);
  EXPECT_TRUE(layout_valid({32, true, RegisterLayout::HighFirst}));
  EXPECT_FALSE(layout_valid({33, false, RegisterLayout::HighFirst}));
  EXPECT_FALSE(layout_valid({-1, false, RegisterLayout::HighFirst}));
}

TEST(Registers, EveryHeaderFieldHighWordFirst) {
  const RegisterLayout l{2, false, RegisterLayout::HighFirst};
  const auto r = encode(sample_snapshot(), l);
  ASSERT_EQ(r.size(), 24u);
  EXPECT_EQ(r[0], kStatusOnline | kStatusReady | kStatusTracking | kStatusOutputEnabled);
  EXPECT_EQ(r[1], 2);  // CameraTimeout
  EXPECT_EQ(r[2], 0x1234);
  EXPECT_EQ(r[3], 0x5678);
  EXPECT_EQ(r[4], 0x9ABC);
  EXPECT_EQ(r[5], 0xDEF0);
  EXPECT_EQ(r[6], 0x0001);
  EXPECT_EQ(r[7], 0x0002);
  EXPECT_EQ(r[8], 8765);
  EXPECT_EQ(r[9], 0x0003);
  EXPECT_EQ(r[10], 0xA5C1);
  EXPECT_EQ(r[11], 0xFFFF);
  EXPECT_EQ(r[12], 0x0001);
  EXPECT_EQ(r[13], 2);  // joint count
  EXPECT_EQ(r[14], 0);  // no floats
  EXPECT_EQ(r[15], 0);  // reserved
  EXPECT_EQ(r[16], 1000);
  EXPECT_EQ(r[17], u(-2050));
  EXPECT_EQ(r[18], 17999);
  EXPECT_EQ(r[19], 0);
  EXPECT_EQ(r[20], 4525);
  EXPECT_EQ(r[21], u(-1));
  EXPECT_EQ(r[22], 0x1234);  // sequence again at the end
  EXPECT_EQ(r[23], 0x5678);
}

TEST(Registers, ConfidenceIsClampedAndStatusBitFollowsOutputEnable) {
  PoseSnapshot s = sample_snapshot();
  s.confidence = 12000;
  s.status = kStatusOnline | kStatusOutputEnabled | kStatusStale;
  const RegisterLayout l{2, false, RegisterLayout::HighFirst};
  EXPECT_EQ(encode(s, l)[reg::kConfidence], 10000);
  EXPECT_EQ(encode(s, l, true)[reg::kStatus], kStatusOnline | kStatusOutputEnabled | kStatusStale);
  EXPECT_EQ(encode(s, l, false)[reg::kStatus], kStatusOnline | kStatusStale);
  s.status = kStatusOnline;  // the bit comes from the live control state, not the snapshot
  EXPECT_EQ(encode(s, l, true)[reg::kStatus], kStatusOnline | kStatusOutputEnabled);
}

TEST(Registers, AngleRoundingAndNormalisation) {
  struct Case {
    float deg;
    int centi;
  };
  const Case cases[] = {
      {0.0f, 0},         {12.345f, 1235},    {12.344f, 1234},     {-12.345f, -1235},
      {0.125f, 13},      {-0.125f, -13},     {0.004f, 0},         {-0.006f, -1},
      {180.0f, 18000},   {-180.0f, 18000},   {190.0f, -17000},    {-190.0f, 17000},
      {360.0f, 0},       {540.0f, 18000},    {720.5f, 50},        {-725.0f, -500},
      {179.994f, 17999}, {-179.996f, 18000}, {-179.994f, -17999}, {1.0e6f, -8000},
  };
  for (const Case& c : cases) EXPECT_EQ(angle_to_centideg(c.deg), c.centi) << "angle " << c.deg;
  EXPECT_EQ(angle_to_centideg(std::numeric_limits<float>::quiet_NaN()), 0);
  EXPECT_EQ(angle_to_centideg(std::numeric_limits<float>::infinity()), 0);
  EXPECT_EQ(angle_to_centideg(-std::numeric_limits<float>::infinity()), 0);
  EXPECT_DOUBLE_EQ(normalize_angle_deg(-180.0), 180.0);
  EXPECT_DOUBLE_EQ(normalize_angle_deg(270.0), -90.0);
  EXPECT_DOUBLE_EQ(normalize_angle_deg(-450.0), -90.0);
}

TEST(Registers, AnglesAlwaysWithinInt16AndHalfOpenRange) {
  std::mt19937 rng(7);
  std::uniform_real_distribution<float> small(-1000.0f, 1000.0f);
  std::uniform_real_distribution<float> expo(-38.0f, 38.0f);
  for (int i = 0; i < 20000; ++i) {
    const float a = i % 2 ? small(rng) : std::copysign(std::pow(10.0f, expo(rng)), small(rng));
    const int c = angle_to_centideg(a);
    EXPECT_GT(c, -18000) << a;
    EXPECT_LE(c, 18000) << a;
    if (std::fabs(a) < 1000.0f) {  // exact reference: the nearest multiple of 0.01 degree
      double ref = std::fmod(static_cast<double>(a), 360.0);
      if (ref > 180.0) ref -= 360.0;
      if (ref <= -180.0) ref += 360.0;
      // -180.00 and +180.00 are the same angle: compare on the circle.
      EXPECT_LE(std::fabs(std::remainder(c - ref * 100.0, 36000.0)), 0.5 + 1e-6) << a;
    }
  }
  for (float a : {std::numeric_limits<float>::max(), -std::numeric_limits<float>::max(),
                  std::numeric_limits<float>::denorm_min()}) {
    EXPECT_GT(angle_to_centideg(a), -18000) << a;
    EXPECT_LE(angle_to_centideg(a), 18000) << a;
  }
}

TEST(Registers, FloatsInBothWordOrders) {
  PoseSnapshot s;
  s.sequence = 77;
  s.joint_count = 1;
  s.angles_deg[0] = 0.1f;    // 0x3DCCCCCD
  s.angles_deg[1] = -90.5f;  // 0xC2B50000
  s.angles_deg[2] = 270.0f;  // normalised to -90.0 = 0xC2B40000
  const RegisterLayout hi{1, true, RegisterLayout::HighFirst};
  const auto r = encode(s, hi);
  ASSERT_EQ(r.size(), 16u + 3 + 6 + 2);
  EXPECT_EQ(r[reg::kLayoutFlags], kLayoutFloats);
  EXPECT_EQ(r[16], 10);
  EXPECT_EQ(r[17], u(-9050));
  EXPECT_EQ(r[18], u(-9000));
  const std::vector<std::uint16_t> want_hi{0x3DCC, 0xCCCD, 0xC2B5, 0x0000, 0xC2B4, 0x0000};
  EXPECT_EQ(std::vector<std::uint16_t>(r.begin() + 19, r.begin() + 25), want_hi);

  const RegisterLayout lo{1, true, RegisterLayout::LowFirst};
  const auto q = encode(s, lo);
  EXPECT_EQ(q[reg::kLayoutFlags], kLayoutFloats | kLayoutFloatLowFirst);
  const std::vector<std::uint16_t> want_lo{0xCCCD, 0x3DCC, 0x0000, 0xC2B5, 0x0000, 0xC2B4};
  EXPECT_EQ(std::vector<std::uint16_t>(q.begin() + 19, q.begin() + 25), want_lo);
  EXPECT_EQ(q[25], 0);
  EXPECT_EQ(q[26], 77);

  // The word order flag is only meaningful (and only set) with floats.
  EXPECT_EQ(encode(s, {1, false, RegisterLayout::LowFirst})[reg::kLayoutFlags], 0);
}

TEST(Registers, SequenceAtStartAndEndForEveryLayout) {
  PoseSnapshot s = sample_snapshot();
  s.sequence = 0xCAFEF00Du;
  for (int j : {0, 1, 5, 11, 32})
    for (bool f : {false, true}) {
      const RegisterLayout l{j, f, RegisterLayout::HighFirst};
      const auto r = encode(s, l);
      const std::size_t n = r.size();
      EXPECT_EQ(r[2], 0xCAFE);
      EXPECT_EQ(r[3], 0xF00D);
      EXPECT_EQ(r[n - 2], 0xCAFE) << j << " joints, floats " << f;
      EXPECT_EQ(r[n - 1], 0xF00D) << j << " joints, floats " << f;
      EXPECT_EQ(r[reg::kJointCount], j);
    }
}

TEST(Registers, OutputDisabledZeroesEveryAngleButKeepsTheRest) {
  PoseSnapshot s = sample_snapshot();
  const RegisterLayout l{2, true, RegisterLayout::HighFirst};
  const auto on = encode(s, l, true);
  const auto off = encode(s, l, false);
  ASSERT_EQ(off.size(), 16u + 6 + 12 + 2);
  for (std::size_t i = 16; i < 16 + 18; ++i) EXPECT_EQ(off[i], 0) << "register " << i;
  EXPECT_NE(on[16], 0);
  EXPECT_NE(on[22], 0);  // first float
  EXPECT_EQ(off[reg::kStatus] & kStatusOutputEnabled, 0);
  EXPECT_NE(on[reg::kStatus] & kStatusOutputEnabled, 0);
  for (int i = 1; i < 16; ++i)
    EXPECT_EQ(off[static_cast<std::size_t>(i)], on[static_cast<std::size_t>(i)]);
  EXPECT_EQ(off[34], 0x1234);
  EXPECT_EQ(off[35], 0x5678);
}

TEST(Registers, JointCountMismatchAndBufferBounds) {
  PoseSnapshot s = sample_snapshot();  // 2 joints in the snapshot
  for (float& a : s.angles_deg) a = 1.0f;
  // Layout with more joints than the snapshot: the extra slots read 0.
  const RegisterLayout l4{4, false, RegisterLayout::HighFirst};
  auto r = encode(s, l4);
  for (int i = 0; i < 6; ++i) EXPECT_EQ(r[static_cast<std::size_t>(16 + i)], 100);
  for (int i = 6; i < 12; ++i) EXPECT_EQ(r[static_cast<std::size_t>(16 + i)], 0);
  EXPECT_EQ(r[reg::kJointCount], 4);  // the layout's count: it fixes the addresses
  // Snapshot with more joints than the layout (or nonsense): only the layout's are written.
  s.joint_count = 200;
  const RegisterLayout l1{1, true, RegisterLayout::HighFirst};
  std::vector<std::uint16_t> big(400, 0xAAAA);
  encode_pose_block(s, l1, true, big);
  const std::size_t n = static_cast<std::size_t>(pose_block_size(l1));
  for (std::size_t i = n; i < big.size(); ++i)
    ASSERT_EQ(big[i], 0xAAAA) << "wrote past the block at " << i;
  EXPECT_EQ(big[n - 1], 0x5678);
}

TEST(Registers, ControlBlock) {
  EXPECT_TRUE(control_range(1000, 4));
  EXPECT_TRUE(control_range(1003, 1));
  EXPECT_FALSE(control_range(999, 2));
  EXPECT_FALSE(control_range(1002, 3));
  EXPECT_FALSE(control_range(1000, 0));
  EXPECT_FALSE(control_range(0, 1));

  EXPECT_TRUE(control_value_valid(1000, 1));
  EXPECT_TRUE(control_value_valid(1000, 0));
  EXPECT_FALSE(control_value_valid(1000, 2));
  EXPECT_FALSE(control_value_valid(1002, 0xFFFF));
  EXPECT_TRUE(control_value_valid(1003, 0));
  EXPECT_FALSE(control_value_valid(1003, 1));
  EXPECT_FALSE(control_value_valid(1004, 0));

  ControlRequests c;
  std::uint16_t regs[4] = {9, 9, 9, 9};
  encode_control_block(c, regs);
  EXPECT_EQ(regs[0], 0);
  EXPECT_EQ(regs[1], 0);
  EXPECT_EQ(regs[2], 1);
  EXPECT_EQ(regs[3], 0);

  apply_control_write(1000, 0, c);
  EXPECT_FALSE(c.reacquire.load());
  apply_control_write(1000, 1, c);
  EXPECT_TRUE(c.reacquire.load());
  apply_control_write(1001, 1, c);
  EXPECT_TRUE(c.reset_counters.load());
  apply_control_write(1002, 0, c);
  EXPECT_FALSE(c.output_enabled.load());
  encode_control_block(c, regs);
  EXPECT_EQ(regs[0], 0);  // triggers read 0 even while pending
  EXPECT_EQ(regs[2], 0);
  apply_control_write(1002, 1, c);
  EXPECT_TRUE(c.output_enabled.load());
}

TEST(Registers, ErrorCodeNamesAreDistinct) {
  std::set<std::string> names;
  for (int e = 0; e <= 7; ++e) {
    const std::string n = error_code_name(static_cast<ErrorCode>(e));
    EXPECT_NE(n, "?") << e;
    names.insert(n);
  }
  EXPECT_EQ(names.size(), 8u);
  EXPECT_STREQ(error_code_name(ErrorCode::None), "none");
  EXPECT_STREQ(error_code_name(ErrorCode::CameraTimeout), "camera_timeout");
  EXPECT_STREQ(error_code_name(static_cast<ErrorCode>(99)), "?");
}
