// The RTDE protocol layer alone: the captured controller packages of UR's client library
// (../shared/docs/reference/ur-protocol.md §5.1) decode to what they say, every request and
// reply round-trips between the client's and the controller's side, and bad bytes or refused
// recipes are errors that name what was wrong.
#include <gtest/gtest.h>

#include <cstring>

#include "lamina/ur5/rtde/rtde.hpp"

namespace rtde = lamina::ur5::rtde;

namespace {

std::vector<std::uint8_t> bytes(std::initializer_list<int> b) {
  std::vector<std::uint8_t> out;
  for (int x : b) out.push_back(static_cast<std::uint8_t>(x));
  return out;
}

rtde::Package one(const std::vector<std::uint8_t>& wire) {
  rtde::PackageReader r;
  r.feed(wire.data(), wire.size());
  auto p = r.next();
  EXPECT_TRUE(p.has_value());
  EXPECT_FALSE(r.next().has_value()) << "one package, nothing left";
  return p.value_or(rtde::Package{});
}

}  // namespace

TEST(Rtde, CapturedControllerPackagesDecode) {
  EXPECT_TRUE(rtde::parse_accepted(one(bytes({0x00, 0x04, 0x56, 0x01})),
                                   rtde::PackageType::kRequestProtocolVersion));
  const auto v = rtde::parse_urcontrol_version(
      one(bytes({0x00, 0x13, 0x76, 0, 0, 0, 5, 0, 0, 0, 8, 0, 0, 0, 0, 0, 0, 0, 0})));
  EXPECT_EQ(v.major, 5u);
  EXPECT_EQ(v.minor, 8u);
  EXPECT_TRUE(
      rtde::parse_accepted(one(bytes({0x00, 0x04, 0x53, 0x01})), rtde::PackageType::kStart));
  // URCL's capture says size 0x11 for these 19 bytes (its parser reads the buffer it is given,
  // not the size); the size a controller sends, and this framer honours, is 0x13.
  auto setup = bytes({0x00, 0x13, 0x4f, 0x01});
  for (char c : std::string("DOUBLE,VECTOR6D")) setup.push_back(static_cast<std::uint8_t>(c));
  const auto recipe = rtde::parse_setup_reply(one(setup), 2, {"timestamp", "actual_TCP_pose"});
  EXPECT_EQ(recipe.id, 1);
  ASSERT_EQ(recipe.types.size(), 2u);
  EXPECT_EQ(recipe.types[1], rtde::FieldType::kVector6d);
  // {timestamp = 16412.206, target_speed_fraction = 1.0}
  const auto data = one(bytes({0x00, 0x14, 0x55, 0x01, 0x40, 0xd0, 0x07, 0x0d, 0x2f, 0x1a,
                               0x9f, 0xbe, 0x3f, 0xf0, 0,    0,    0,    0,    0,    0}));
  rtde::Recipe two{1,
                   {"timestamp", "target_speed_fraction"},
                   {rtde::FieldType::kDouble, rtde::FieldType::kDouble}};
  const auto values = rtde::parse_data_package(data, 2, two);
  EXPECT_NEAR(std::get<double>(values[0]), 16412.206, 1e-9);
  EXPECT_EQ(std::get<double>(values[1]), 1.0);
}

TEST(Rtde, ANegotiationRoundTripsBetweenClientAndController) {
  for (const std::uint16_t protocol : {std::uint16_t{1}, std::uint16_t{2}}) {
    EXPECT_EQ(rtde::parse_protocol_request(one(rtde::request_protocol_version(protocol))),
              protocol);
    const std::vector<std::string> names = {"timestamp",  "actual_TCP_pose", "actual_TCP_force",
                                            "robot_mode", "runtime_state",   "speed_scaling"};
    const auto req =
        rtde::parse_setup_outputs_request(one(rtde::setup_outputs(protocol, 500, names)), protocol);
    EXPECT_EQ(req.names, names);
    EXPECT_EQ(req.frequency_hz, protocol >= 2 ? 500.0 : 0.0);
    const auto recipe = rtde::parse_setup_reply(
        one(rtde::reply_setup(rtde::PackageType::kSetupOutputs, protocol, 3, names, true)),
        protocol, names);
    EXPECT_EQ(recipe.id, protocol >= 2 ? 3 : 0);
    const std::vector<rtde::Value> sent = {123.456,
                                           std::array<double, 6>{0.4, -0.1, 0.3, 0, 3.14, 0},
                                           std::array<double, 6>{1, 2, -15.5, 0, 0, 0},
                                           std::int32_t{7},
                                           std::uint32_t{2},
                                           0.75};
    const auto got =
        rtde::parse_data_package(one(rtde::data_package(protocol, recipe, sent)), protocol, recipe);
    ASSERT_EQ(got.size(), sent.size());
    for (std::size_t i = 0; i < got.size(); ++i) EXPECT_EQ(got[i], sent[i]) << names[i];
  }
  // Inputs: the speed slider.
  const std::vector<std::string> in = {"speed_slider_mask", "speed_slider_fraction"};
  EXPECT_EQ(rtde::parse_setup_inputs_request(one(rtde::setup_inputs(in))), in);
  const auto recipe = rtde::parse_setup_reply(
      one(rtde::reply_setup(rtde::PackageType::kSetupInputs, 2, 1, in, false)), 2, in);
  EXPECT_EQ(recipe.types[0], rtde::FieldType::kUint32);
  const auto text = rtde::parse_text_message(one(rtde::text_message({"speed 40 %", "lamina", 3})));
  EXPECT_EQ(text.message, "speed 40 %");
  EXPECT_EQ(text.source, "lamina");
  EXPECT_EQ(text.level, 3);
}

TEST(Rtde, RefusalsAndBadBytesNameWhatWasWrong) {
  const std::vector<std::string> names = {"timestamp", "actual_TCP_posture", "speed_slider_mask"};
  const auto reply = one(rtde::reply_setup(rtde::PackageType::kSetupOutputs, 2, 1, names, true));
  try {
    rtde::parse_setup_reply(reply, 2, names);
    FAIL() << "an unknown field accepted";
  } catch (const rtde::RtdeError& e) {
    EXPECT_NE(std::string(e.what()).find("actual_TCP_posture (NOT_FOUND)"), std::string::npos)
        << e.what();
    EXPECT_NE(std::string(e.what()).find("speed_slider_mask (NOT_FOUND)"), std::string::npos)
        << "an input is not an output: " << e.what();
  }
  rtde::PackageReader r;
  const auto bad_size = bytes({0x00, 0x02, 0x55});
  r.feed(bad_size.data(), bad_size.size());
  EXPECT_THROW(r.next(), rtde::RtdeError);
  rtde::PackageReader t;
  const auto bad_type = bytes({0x00, 0x04, 0x58, 0x01});
  t.feed(bad_type.data(), bad_type.size());
  EXPECT_THROW(t.next(), rtde::RtdeError);
  // A package split across reads waits for its rest.
  rtde::PackageReader split;
  const auto wire = rtde::start();
  split.feed(wire.data(), 2);
  EXPECT_FALSE(split.next().has_value());
  split.feed(wire.data() + 2, wire.size() - 2);
  EXPECT_TRUE(split.next().has_value());
  // A data package shorter or longer than its recipe, or of another recipe.
  rtde::Recipe recipe{2, {"timestamp"}, {rtde::FieldType::kDouble}};
  auto short_one = one(rtde::data_package(2, recipe, {1.0}));
  short_one.payload.pop_back();
  EXPECT_THROW(rtde::parse_data_package(short_one, 2, recipe), rtde::RtdeError);
  auto long_one = one(rtde::data_package(2, recipe, {1.0}));
  long_one.payload.push_back(0);
  EXPECT_THROW(rtde::parse_data_package(long_one, 2, recipe), rtde::RtdeError);
  rtde::Recipe other = recipe;
  other.id = 3;
  EXPECT_THROW(rtde::parse_data_package(one(rtde::data_package(2, recipe, {1.0})), 2, other),
               rtde::RtdeError);
  EXPECT_THROW(rtde::data_package(2, recipe, {std::int32_t{1}}), rtde::RtdeError);  // wrong type
  EXPECT_THROW(rtde::setup_outputs(2, 501, {"timestamp"}), rtde::RtdeError);
  EXPECT_THROW(rtde::setup_outputs(2, 125, {"timestamp", ""}), rtde::RtdeError);
}
