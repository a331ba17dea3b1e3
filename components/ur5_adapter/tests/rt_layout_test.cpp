// Packet layout from the byte offsets in docs/reference/ur-protocol.md §2.3, built byte by byte
// here (independent of rt::encode), for every size a CB3 3.x or e-Series 5.x controller sends.
#include <gtest/gtest.h>

#include <cmath>
#include <cstring>
#include <limits>
#include <vector>

#include "lamina/core/errors.hpp"
#include "lamina/ur5/rt/rt_packet.hpp"

namespace rt = lamina::ur5::rt;

namespace {

// Big-endian IEEE-754 written by hand, most significant byte first.
void put_double(std::vector<std::uint8_t>& b, std::size_t off, double v) {
  std::uint64_t bits;
  std::memcpy(&bits, &v, 8);
  for (int i = 0; i < 8; ++i)
    b[off + static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(bits >> (56 - 8 * i));
}

// A message of `size` bytes where every double slot holds a value derived from its offset,
// except the integer-coded fields, which hold valid codes.
std::vector<std::uint8_t> reference_packet(std::size_t size) {
  std::vector<std::uint8_t> b(size, 0);
  b[0] = static_cast<std::uint8_t>(size >> 24);
  b[1] = static_cast<std::uint8_t>(size >> 16);
  b[2] = static_cast<std::uint8_t>(size >> 8);
  b[3] = static_cast<std::uint8_t>(size);
  for (std::size_t off = 4; off + 8 <= size; off += 8)
    put_double(b, off, 0.5 + 0.001 * static_cast<double>(off));
  put_double(b, 756, 7.0);                                                // robot mode RUNNING
  for (std::size_t j = 0; j < 6; ++j) put_double(b, 764 + 8 * j, 253.0);  // joint modes RUNNING
  put_double(b, 812, 3.0);                     // safety mode PROTECTIVE_STOP
  if (size >= 1060) put_double(b, 1052, 2.0);  // program state
  if (size >= 1116) put_double(b, 1108, 1.0);  // safety status NORMAL
  return b;
}

double at(std::size_t off) { return 0.5 + 0.001 * static_cast<double>(off); }

}  // namespace

class RtLayout : public ::testing::TestWithParam<std::size_t> {};

TEST_P(RtLayout, FieldsSitAtTheReferenceOffsets) {
  const std::size_t size = GetParam();
  const auto bytes = reference_packet(size);
  rt::RtState s;
  ASSERT_EQ(rt::decode(bytes.data(), bytes.size(), s), rt::DecodeError::kNone);
  EXPECT_EQ(s.message_size, size);
  EXPECT_DOUBLE_EQ(s.time_s, at(4));
  for (std::size_t j = 0; j < 6; ++j) {
    EXPECT_DOUBLE_EQ(s.q_target_rad[j], at(12 + 8 * j));
    EXPECT_DOUBLE_EQ(s.q_actual_rad[j], at(252 + 8 * j));
    EXPECT_DOUBLE_EQ(s.qd_actual_rad_s[j], at(300 + 8 * j));
    EXPECT_DOUBLE_EQ(s.tcp_pose_actual[j], at(444 + 8 * j));
    EXPECT_DOUBLE_EQ(s.tcp_speed_actual[j], at(492 + 8 * j));
    EXPECT_DOUBLE_EQ(s.tcp_force[j], at(540 + 8 * j));
    EXPECT_DOUBLE_EQ(s.tcp_pose_target[j], at(588 + 8 * j));
    EXPECT_DOUBLE_EQ(s.v_actual[j], at(996 + 8 * j));
    EXPECT_EQ(s.joint_modes[j], 253);
  }
  EXPECT_DOUBLE_EQ(s.digital_input_bits, at(684));
  EXPECT_DOUBLE_EQ(s.controller_timer_s, at(740));
  EXPECT_EQ(s.robot_mode, 7);
  EXPECT_EQ(s.safety_mode, 3);
  EXPECT_DOUBLE_EQ(s.speed_scaling, at(940));
  EXPECT_DOUBLE_EQ(s.v_robot, at(980));
  EXPECT_EQ(s.has_program_state, size >= 1060);
  if (size >= 1060) {
    EXPECT_DOUBLE_EQ(s.digital_outputs, at(1044));
    EXPECT_EQ(s.program_state, 2);
  }
  EXPECT_EQ(s.has_elbow, size >= 1108);
  if (size >= 1108) {
    EXPECT_DOUBLE_EQ(s.elbow_position_m[0], at(1060));
    EXPECT_DOUBLE_EQ(s.elbow_velocity_m_s[2], at(1100));
  }
  EXPECT_EQ(s.has_safety_status, size >= 1116);
  if (size >= 1116) {
    EXPECT_EQ(s.safety_status, 1);
  }
  EXPECT_EQ(s.has_payload, size >= 1220);
  if (size >= 1220) {
    EXPECT_DOUBLE_EQ(s.payload_mass_kg, at(1140));
    EXPECT_DOUBLE_EQ(s.payload_cog_m[0], at(1148));
    EXPECT_DOUBLE_EQ(s.payload_inertia[5], at(1212));
  }
}

TEST_P(RtLayout, EncoderWritesTheSameBytesAsTheReference) {
  const std::size_t size = GetParam();
  const auto bytes = reference_packet(size);
  rt::RtState s;
  ASSERT_EQ(rt::decode(bytes.data(), bytes.size(), s), rt::DecodeError::kNone);
  std::vector<std::uint8_t> encoded;
  rt::encode(s, size, encoded);
  ASSERT_EQ(encoded.size(), size);
  // Reserved blocks are not decoded, so they come back as zero; every decoded field must match.
  const std::size_t reserved[][2] = {{156, 252}, {348, 444}, {692, 740}, {748, 756},
                                     {820, 868}, {892, 940}, {956, 972}, {1116, 1140}};
  for (std::size_t i = 0; i < size; ++i) {
    bool skip = false;
    for (const auto& r : reserved) skip = skip || (i >= r[0] && i < r[1]);
    if (i >= 108 && i < 156) skip = true;  // qdd target: not carried by RtState
    if (skip) continue;
    ASSERT_EQ(encoded[i], bytes[i]) << "byte " << i << " of a " << size << "-byte packet";
  }
}

INSTANTIATE_TEST_SUITE_P(AllVersions, RtLayout,
                         ::testing::Values(1044, 1060, 1108, 1116, 1140, 1220));

TEST(RtVersions, SizeFollowsTheSoftwareVersion) {
  const std::pair<const char*, std::size_t> cases[] = {
      {"3.0", 1044},  {"3.1", 1044},  {"3.2", 1060},   {"3.4", 1060},  {"3.5", 1108},
      {"3.9", 1108},  {"3.10", 1116}, {"3.13", 1116},  {"3.14", 1140}, {"3.15", 1140},
      {"5.0", 1108},  {"5.3", 1108},  {"5.4", 1116},   {"5.8", 1116},  {"5.9", 1140},
      {"5.10", 1220}, {"5.11", 1220}, {"5.11.6", 1220}};
  for (const auto& [text, size] : cases)
    EXPECT_EQ(rt::packet_size_for(rt::parse_version(text)), size) << text;
  EXPECT_DOUBLE_EQ(rt::parse_version("3.15").period_s(), 0.008);
  EXPECT_DOUBLE_EQ(rt::parse_version("5.11").period_s(), 0.002);
  EXPECT_THROW(rt::parse_version("1.8"), lamina::core::InvalidArgument);
  EXPECT_THROW(rt::parse_version("five"), lamina::core::InvalidArgument);
  EXPECT_THROW(rt::parse_version("5."), lamina::core::InvalidArgument);
}

TEST(RtDecode, ANewerLongerLayoutDecodesItsKnownPrefix) {
  auto bytes = reference_packet(1220);
  bytes.resize(1300, 0xAB);
  bytes[2] = 1300 >> 8;
  bytes[3] = 1300 & 0xFF;
  rt::RtState s;
  ASSERT_EQ(rt::decode(bytes.data(), bytes.size(), s), rt::DecodeError::kNone);
  EXPECT_DOUBLE_EQ(s.tcp_pose_actual[0], at(444));
  EXPECT_TRUE(s.has_payload);
}

TEST(RtDecode, RefusesWhatIsNotAWholeValidMessage) {
  rt::RtState s;
  auto b = reference_packet(1116);
  EXPECT_EQ(rt::decode(b.data(), 3, s), rt::DecodeError::kTooShort);
  EXPECT_EQ(rt::decode(b.data(), 1000, s), rt::DecodeError::kTooShort);
  auto longer = b;
  longer.push_back(0);
  EXPECT_EQ(rt::decode(longer.data(), longer.size(), s), rt::DecodeError::kSizeMismatch);
  auto cb2 = reference_packet(1044);
  cb2[2] = 812 >> 8;
  cb2[3] = 812 & 0xFF;
  EXPECT_EQ(rt::decode(cb2.data(), 812, s), rt::DecodeError::kUnsupportedSize);

  auto nan_time = b;
  put_double(nan_time, 4, std::numeric_limits<double>::quiet_NaN());
  EXPECT_EQ(rt::decode(nan_time.data(), nan_time.size(), s), rt::DecodeError::kNotFinite);
  auto inf_pose = b;
  put_double(inf_pose, 444 + 16, std::numeric_limits<double>::infinity());
  EXPECT_EQ(rt::decode(inf_pose.data(), inf_pose.size(), s), rt::DecodeError::kNotFinite);
  auto half_mode = b;
  put_double(half_mode, 756, 7.5);
  EXPECT_EQ(rt::decode(half_mode.data(), half_mode.size(), s), rt::DecodeError::kBadEnum);
  auto bad_safety = b;
  put_double(bad_safety, 812, -4.0);
  EXPECT_EQ(rt::decode(bad_safety.data(), bad_safety.size(), s), rt::DecodeError::kBadEnum);
}

TEST(RtModes, NamesMatchTheDashboardSpelling) {
  EXPECT_STREQ(rt::robot_mode_name(7), "RUNNING");
  EXPECT_STREQ(rt::robot_mode_name(3), "POWER_OFF");
  EXPECT_STREQ(rt::safety_mode_name(3), "PROTECTIVE_STOP");
  EXPECT_STREQ(rt::safety_mode_name(1), "NORMAL");
}
