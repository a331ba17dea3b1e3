// Protocol unit tests: known CRC values and replies written out byte by byte here (the worked
// examples of ndi-protocol.md §2.3, §6.2, §7), independent of the simulator's encoder.
#include <gtest/gtest.h>

#include <cstring>

#include "lamina/ndi_adapter/protocol.hpp"

using namespace lamina::ndi;

namespace {
std::vector<uint8_t> from_hex(const std::string& hex) {
  std::vector<uint8_t> out;
  std::string digits;
  for (char c : hex) {
    if (c != ' ') digits.push_back(c);
  }
  for (std::size_t i = 0; i + 1 < digits.size(); i += 2)
    out.push_back(static_cast<uint8_t>(std::stoul(digits.substr(i, 2), nullptr, 16)));
  return out;
}
std::vector<ReplyFrame> drain(ReplyExtractor& x) {
  std::vector<ReplyFrame> out;
  while (auto f = x.next()) out.push_back(*f);
  return out;
}
// The reference's one-tool BX example: handle 0x0A valid, q = (1,0,0,0),
// t = (10.0, -20.5, -1500.25) mm, error 0.15 mm, port status 0x31, frame 1234.
const char* kBxExample =
    "c4a5 2d00 3043 01 0a01 0000803f 00000000 00000000 00000000 00002041 0000a4c1 0088bbc4 "
    "9a99193e "
    "31000000 d2040000 0000 fb60";
}  // namespace

TEST(Crc, KnownValues) {
  EXPECT_EQ(crc16("123456789"), 0xBB3D);
  EXPECT_EQ(crc16("INIT:"), 0xE3A5);
  EXPECT_EQ(crc16("OKAY"), 0xA896);
  EXPECT_EQ(crc16("RESET"), 0xBE6F);
  EXPECT_EQ(crc16("ERROR04"), 0x6802);
  EXPECT_EQ(crc16("ERROR0C"), 0x4E42);
  EXPECT_EQ(crc16("WARNING"), 0x7423);
  EXPECT_EQ(crc16("COMM:50000"), 0x0048);
  EXPECT_EQ(crc16("PHRQ:*********1****"), 0xA4C1);
  EXPECT_EQ(crc16("BX:0801"), 0x00EC);
  EXPECT_EQ(crc16("TX:0801"), 0xC19B);
  EXPECT_EQ(crc16(""), 0x0000);
  EXPECT_NE(crc16("INIT;"), 0xE3A5);
}

TEST(Framing, CommandsCarryTheirCrc) {
  EXPECT_EQ(frame_command("INIT"), "INIT:E3A5\r");
  EXPECT_EQ(frame_command("COMM", "50000"), "COMM:500000048\r");
  EXPECT_EQ(frame_command("TSTART"), "TSTART:5423\r");
  EXPECT_EQ(frame_command("PENA", "0AD"), "PENA:0ADAD1E\r");
  EXPECT_EQ(frame_command("BX", "0801"), "BX:080100EC\r");
}

TEST(Framing, ReplyKindsAndErrorMessages) {
  ReplyExtractor x;
  x.append("OKAYA896\rRESETBE6F\rERROR0C4E42\rWARNING02C28C\r0A30D4\r");
  const auto frames = drain(x);
  ASSERT_EQ(frames.size(), 5u);
  EXPECT_EQ(frames[0].kind, ReplyFrame::Kind::Okay);
  EXPECT_EQ(frames[1].kind, ReplyFrame::Kind::Reset);
  EXPECT_EQ(frames[2].kind, ReplyFrame::Kind::Error);
  EXPECT_EQ(frames[2].code, 0x0C);
  EXPECT_EQ(error_message(frames[2].code), "ERROR0C: command invalid in current mode");
  EXPECT_EQ(frames[3].kind, ReplyFrame::Kind::Warning);
  EXPECT_EQ(frames[3].code, 2);
  EXPECT_EQ(frames[4].kind, ReplyFrame::Kind::Data);
  EXPECT_EQ(frames[4].text, "0A");
  EXPECT_EQ(x.crc_errors(), 0u);
  EXPECT_NE(error_message(0x41).find("tool definition"), std::string::npos);
  EXPECT_NE(error_message(0x77).find("unknown"), std::string::npos);
  EXPECT_NE(warning_message(0x02).find("unique-geometry"), std::string::npos);
}

TEST(Framing, PartialRepliesWaitForTheRest) {
  ReplyExtractor x;
  x.append("OKA");
  EXPECT_FALSE(x.next());
  x.append("YA89");
  EXPECT_FALSE(x.next());
  x.append("6\r");
  auto f = x.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->kind, ReplyFrame::Kind::Okay);
  const auto bx = from_hex(kBxExample);
  x.append(bx.data(), 20);
  EXPECT_FALSE(x.next());
  x.append(bx.data() + 20, bx.size() - 20);
  f = x.next();
  ASSERT_TRUE(f);
  EXPECT_EQ(f->kind, ReplyFrame::Kind::Binary);
  EXPECT_EQ(f->binary, bx);
}

TEST(Framing, BadCrcIsDiscardedAndTheNextReplyIsFound) {
  ReplyExtractor x;
  x.append("OKAYA897\rOKAYA896\r");  // first CRC wrong by one bit
  const auto frames = drain(x);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].kind, ReplyFrame::Kind::Okay);
  EXPECT_EQ(x.crc_errors(), 1u);
}

TEST(Framing, GarbageBeforeARepliesIsSkipped) {
  ReplyExtractor x;
  x.append(std::string("\x13\xfe\x42zz", 5) + "OKAYA896\r");
  auto frames = drain(x);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].kind, ReplyFrame::Kind::Okay);
  EXPECT_EQ(x.discarded_bytes(), 5u);
  // Garbage (with a CR in it) before a binary reply.
  auto bx = from_hex(kBxExample);
  std::vector<uint8_t> stream = {0x55, 0x0D, 0xC4, 0x11, 0xA5};
  stream.insert(stream.end(), bx.begin(), bx.end());
  x.append(stream.data(), stream.size());
  frames = drain(x);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].kind, ReplyFrame::Kind::Binary);
  EXPECT_EQ(frames[0].binary, bx);
}

TEST(Framing, CorruptBinaryBodyIsDroppedThenTheStreamRecovers) {
  ReplyExtractor x;
  auto bad = from_hex(kBxExample);
  bad[20] ^= 0x40;
  x.append(bad.data(), bad.size());
  x.append("OKAYA896\r");
  const auto frames = drain(x);
  ASSERT_EQ(frames.size(), 1u);
  EXPECT_EQ(frames[0].kind, ReplyFrame::Kind::Okay);
  EXPECT_EQ(x.crc_errors(), 1u);
}

TEST(Framing, NeverEndingGarbageIsBounded) {
  ReplyExtractor x;
  std::string junk(ReplyExtractor::kMaxAsciiReply + 10, 'x');
  x.append(junk);
  EXPECT_FALSE(x.next());
  EXPECT_EQ(x.buffered(), 0u);
}

TEST(Tx, OneToolWorkedExample) {
  ReplyExtractor x;
  x.append("010A+10000+00000+00000+00000+001000-002050-150025+0150000000031000004D2\n0000D5A8\r");
  const auto f = x.next();
  ASSERT_TRUE(f);
  ASSERT_EQ(f->kind, ReplyFrame::Kind::Data);
  const auto r = parse_tx(f->text);
  ASSERT_EQ(r.handles.size(), 1u);
  const auto& h = r.handles[0];
  EXPECT_EQ(h.handle, 0x0A);
  EXPECT_EQ(h.state, HandleRecord::State::Valid);
  EXPECT_DOUBLE_EQ(h.q_tracker_tool[0], 1.0);
  EXPECT_DOUBLE_EQ(h.q_tracker_tool[1], 0.0);
  EXPECT_NEAR(h.p_tool_in_tracker_mm[0], 10.0, 1e-9);
  EXPECT_NEAR(h.p_tool_in_tracker_mm[1], -20.5, 1e-9);
  EXPECT_NEAR(h.p_tool_in_tracker_mm[2], -1500.25, 1e-9);
  EXPECT_NEAR(h.rms_error_mm, 0.15, 1e-12);
  EXPECT_EQ(h.port_status, 0x31u);
  EXPECT_EQ(h.frame_number, 1234u);
  EXPECT_EQ(r.system_status, 0);
}

TEST(Tx, SecondToolMissingAndOutOfVolumeFlags) {
  ReplyExtractor x;
  x.append(
      "020A+10000+00000+00000+00000+001000-002050-150025+"
      "0150000000031000004D2\n0BMISSING00000011000004D2\n0000091E\r");
  const auto f = x.next();
  ASSERT_TRUE(f);
  const auto r = parse_tx(f->text);
  ASSERT_EQ(r.handles.size(), 2u);
  EXPECT_EQ(r.handles[1].handle, 0x0B);
  EXPECT_EQ(r.handles[1].state, HandleRecord::State::Missing);
  EXPECT_EQ(r.handles[1].port_status, 0x11u);
  EXPECT_EQ(r.frame_number(), 1234u);
  // Partially out of volume (bit 7) with a transform (reply option 0800), and a disabled handle.
  const auto r2 = parse_tx(
      "020C-05000+05000+05000-05000-001234+000001+099999+00200000000B1000000FF\n0DDISABLED\n0010");
  ASSERT_EQ(r2.handles.size(), 2u);
  EXPECT_EQ(r2.handles[0].state, HandleRecord::State::Valid);
  EXPECT_TRUE(r2.handles[0].partially_out_of_volume());
  EXPECT_FALSE(r2.handles[0].out_of_volume());
  EXPECT_DOUBLE_EQ(r2.handles[0].q_tracker_tool[0], -0.5);
  EXPECT_NEAR(r2.handles[0].p_tool_in_tracker_mm[2], 999.99, 1e-9);
  EXPECT_EQ(r2.handles[1].state, HandleRecord::State::Disabled);
  EXPECT_EQ(r2.system_status, 0x0010);
}

TEST(Tx, MalformedRepliesThrowReadableErrors) {
  EXPECT_THROW(parse_tx("010A+10000"), NdiError);
  EXPECT_THROW(
      parse_tx("010A+1000x+00000+00000+00000+001000-002050-150025+0150000000031000004D2\n0000"),
      NdiError);
  EXPECT_THROW(parse_tx("010BMISSING00000011000004D2\n00"), NdiError);
  try {
    parse_tx("010A+10000\n0000");
    FAIL();
  } catch (const NdiError& e) {
    EXPECT_NE(std::string(e.what()).find("expected 67"), std::string::npos) << e.what();
  }
}

TEST(Bx, WorkedExampleDecodes) {
  const auto bytes = from_hex(kBxExample);
  ASSERT_EQ(bytes.size(), 53u);
  // Residue property: the CRC over everything but the last two bytes equals the trailer.
  EXPECT_EQ(crc16(bytes.data(), bytes.size() - 2),
            0x60FB);  // 51 bytes (the reference says 49: a slip)
  const auto r = parse_bx(bytes);
  ASSERT_EQ(r.handles.size(), 1u);
  const auto& h = r.handles[0];
  EXPECT_EQ(h.handle, 0x0A);
  EXPECT_EQ(h.state, HandleRecord::State::Valid);
  EXPECT_FLOAT_EQ(static_cast<float>(h.q_tracker_tool[0]), 1.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(h.p_tool_in_tracker_mm[0]), 10.0f);
  EXPECT_FLOAT_EQ(static_cast<float>(h.p_tool_in_tracker_mm[1]), -20.5f);
  EXPECT_FLOAT_EQ(static_cast<float>(h.p_tool_in_tracker_mm[2]), -1500.25f);
  EXPECT_FLOAT_EQ(static_cast<float>(h.rms_error_mm), 0.15f);
  EXPECT_EQ(h.port_status, 0x31u);
  EXPECT_EQ(h.frame_number, 1234u);
}

TEST(Bx, MissingAndDisabledHandles) {
  // Body: 3 handles: 0x01 missing (status 0x11, frame 7), 0x02 disabled, 0x03 missing OOV.
  std::vector<uint8_t> body = {0x03, 0x01, 0x02, 0x11, 0, 0, 0,    0x07, 0, 0, 0,    0x02, 0x04,
                               0x03, 0x02, 0x51, 0,    0, 0, 0x07, 0,    0, 0, 0x40, 0x00};
  std::vector<uint8_t> msg = {0xC4, 0xA5, static_cast<uint8_t>(body.size()), 0};
  const uint16_t hcrc = crc16(msg.data(), 4);
  msg.push_back(static_cast<uint8_t>(hcrc & 0xFF));
  msg.push_back(static_cast<uint8_t>(hcrc >> 8));
  msg.insert(msg.end(), body.begin(), body.end());
  const uint16_t bcrc = crc16(body.data(), body.size());
  msg.push_back(static_cast<uint8_t>(bcrc & 0xFF));
  msg.push_back(static_cast<uint8_t>(bcrc >> 8));
  const auto r = parse_bx(msg);
  ASSERT_EQ(r.handles.size(), 3u);
  EXPECT_EQ(r.handles[0].state, HandleRecord::State::Missing);
  EXPECT_EQ(r.handles[0].frame_number, 7u);
  EXPECT_EQ(r.handles[1].state, HandleRecord::State::Disabled);
  EXPECT_EQ(r.handles[2].state, HandleRecord::State::Missing);
  EXPECT_TRUE(r.handles[2].out_of_volume());
  EXPECT_EQ(r.system_status, 0x0040);
  // One flipped bit anywhere is refused.
  auto bad = msg;
  bad[10] ^= 1;
  EXPECT_THROW(parse_bx(bad), NdiError);
  // A length field that does not match.
  auto short_msg = msg;
  short_msg.pop_back();
  EXPECT_THROW(parse_bx(short_msg), NdiError);
}

TEST(Phsr, HandlesAndStatus) {
  const auto h = parse_phsr("020A0310B011");
  ASSERT_EQ(h.size(), 2u);
  EXPECT_EQ(h[0].handle, 0x0A);
  EXPECT_EQ(h[0].status, 0x031);
  EXPECT_EQ(h[1].handle, 0x0B);
  EXPECT_EQ(h[1].status, 0x011);
  EXPECT_TRUE(parse_phsr("00").empty());
  EXPECT_THROW(parse_phsr("020A031"), NdiError);
}

TEST(Comm, BaudCodes) {
  EXPECT_EQ(comm_baud_code(115200), '5');
  EXPECT_EQ(comm_baud_code(230400), 'A');
  EXPECT_EQ(comm_baud_from_code('6'), 921600);
  EXPECT_THROW(comm_baud_code(12345), NdiError);
}
