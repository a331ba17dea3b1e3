// The browser message mapping alone: every kind of bad input gets a reason, good input the
// values it carried; binary frames round trip and their arrays are aligned for typed arrays.
#include <gtest/gtest.h>

#include <cstring>

#include "lamina/core/errors.hpp"
#include "lamina/console/messages.hpp"

namespace lamina::console {
namespace {

const char* kGoodBox =
    R"({"type":"box","edit_id":7,"box_id":"L4-left","bounds_mm":[-10,10,-4,4,-6,6],
  "T_image_box":[1,0,0,12.5, 0,1,0,-3, 0,0,1,40, 0,0,0,1]})";

std::string error_of(const std::string& text) {
  auto r = parse_client_message(text);
  if (auto* e = std::get_if<ParseError>(&r)) return e->message;
  return "";
}

TEST(Messages, ParsesABoxEdit) {
  auto r = parse_client_message(kGoodBox);
  ASSERT_TRUE(std::holds_alternative<ClientMessage>(r)) << std::get<ParseError>(r).message;
  const auto& edit = std::get<BoxEdit>(std::get<ClientMessage>(r));
  EXPECT_EQ(edit.edit_id, 7u);
  EXPECT_EQ(edit.box.box_id, "L4-left");
  EXPECT_DOUBLE_EQ(edit.box.bounds_mm[1], 10.0);
  EXPECT_DOUBLE_EQ(edit.box.T_image_box(0, 3), 12.5);  // row-major in, row 0 col 3
  EXPECT_DOUBLE_EQ(edit.box.T_image_box(2, 3), 40.0);
  EXPECT_TRUE(edit.box.contains({12.5, -3, 40}));
}

TEST(Messages, ParsesTheOtherRequests) {
  auto slice = parse_client_message(R"({"type":"slice","axis":"coronal","index":12})");
  ASSERT_TRUE(std::holds_alternative<ClientMessage>(slice));
  EXPECT_EQ(std::get<SliceRequest>(std::get<ClientMessage>(slice)).axis, SliceAxis::kCoronal);
  EXPECT_EQ(std::get<SliceRequest>(std::get<ClientMessage>(slice)).index, 12);
  EXPECT_TRUE(std::holds_alternative<StopRequest>(
      std::get<ClientMessage>(parse_client_message(R"({"type":"stop"})"))));
  EXPECT_TRUE(std::holds_alternative<RearmRequest>(
      std::get<ClientMessage>(parse_client_message(R"({"type":"rearm"})"))));
  auto exec = parse_client_message(R"({"type":"execute","plan_hash":"abc"})");
  EXPECT_EQ(std::get<ExecuteRequest>(std::get<ClientMessage>(exec)).plan_hash, "abc");
  auto cal = parse_client_message(R"({"type":"calibrate","tool_id":"M_P","duration_s":8})");
  EXPECT_EQ(std::get<CalibrateRequest>(std::get<ClientMessage>(cal)).tool_id, "M_P");
  EXPECT_EQ(std::get<CalibrateRequest>(std::get<ClientMessage>(cal)).duration_s, 8.0);
  auto speed = parse_client_message(R"({"type":"speed_override","fraction":0.35})");
  EXPECT_EQ(std::get<SpeedOverrideRequest>(std::get<ClientMessage>(speed)).fraction, 0.35);
  EXPECT_TRUE(std::holds_alternative<CorrectOffsetRequest>(
      std::get<ClientMessage>(parse_client_message(R"({"type":"correct_offset"})"))));
  auto reg = parse_client_message(R"({"type":"register_robot","duration_s":90})");
  EXPECT_EQ(std::get<RegisterRobotRequest>(std::get<ClientMessage>(reg)).duration_s, 90.0);
  EXPECT_NE(error_of(R"({"type":"register_robot","duration_s":2})").find("[5, 600]"),
            std::string::npos);
}

TEST(Messages, MalformedMessagesAreErrorsWithAReason) {
  EXPECT_NE(error_of("").find("JSON object"), std::string::npos);
  EXPECT_NE(error_of("{not json").find("not JSON"), std::string::npos);
  EXPECT_NE(error_of("[1,2]").find("must be a JSON object"), std::string::npos);
  EXPECT_NE(error_of(R"({"kind":"box"})").find("'type'"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"launch"})").find("unknown message type 'launch'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"slice","axis":"oblique","index":1})").find("'axis'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"slice","axis":"axial","index":1.5})").find("'index'"),
            std::string::npos);
  EXPECT_NE(error_of(R"({"type":"execute"})").find("missing field 'plan_hash'"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"calibrate","tool_id":""})").find("'tool_id'"), std::string::npos);
  EXPECT_NE(error_of(R"({"type":"calibrate","tool_id":"M_P","duration_s":0.2})")
                .find("'duration_s' must be in [1, 600] s"),
            std::string::npos);
  EXPECT_NE(
      error_of(R"({"type":"speed_override","fraction":1.2})").find("'fraction' must be in [0, 1]"),
      std::string::npos);
  EXPECT_NE(error_of(R"({"type":"speed_override"})").find("missing field 'fraction'"),
            std::string::npos);
  std::string deep(100000, '[');
  EXPECT_FALSE(error_of(deep).empty());
}

TEST(Messages, BadBoxValuesAreErrorsNamingTheField) {
  auto with = [](const std::string& key, const std::string& value) {
    auto j = nlohmann::json::parse(kGoodBox);
    j[key] = nlohmann::json::parse(value);
    return error_of(j.dump());
  };
  EXPECT_NE(with("bounds_mm", "[10,-10,-4,4,-6,6]").find("box:"), std::string::npos);
  EXPECT_NE(with("bounds_mm", "[-10,10,-4,4,-6]").find("'bounds_mm' must be an array of 6"),
            std::string::npos);
  EXPECT_NE(with("bounds_mm", R"([-10,10,-4,4,-6,"6"])").find("'bounds_mm'[5]"), std::string::npos);
  EXPECT_NE(with("bounds_mm", "[-1000,1000,-4,4,-6,6]").find("more than 500"), std::string::npos);
  EXPECT_NE(with("T_image_box", "[0,0,0,0, 0,0,0,0, 0,0,0,0, 0,0,0,1]").find("box:"),
            std::string::npos);
  EXPECT_NE(with("T_image_box", "[1,0,0,0, 0,1,0,0, 0,0,1,0, 1,0,0,1]").find("box:"),
            std::string::npos);
  EXPECT_NE(with("T_image_box", "[1,0,0,0]").find("16"), std::string::npos);
  EXPECT_NE(with("box_id", "\"\"").find("box:"), std::string::npos);
  EXPECT_NE(with("box_id", '"' + std::string(80, 'x') + '"').find("longer than 63"),
            std::string::npos);
  EXPECT_NE(with("edit_id", "-1").find("'edit_id'"), std::string::npos);
  // NaN cannot be written in JSON; a number too large for a double is an error, not a throw.
  std::string huge = kGoodBox;
  huge.replace(huge.find("[-10,10"), 7, "[-10,1e999");
  EXPECT_NE(error_of(huge).find("not JSON"), std::string::npos) << error_of(huge);
}

TEST(Messages, BoxJsonIsRowMajor) {
  imaging::BoundingBox b;
  b.box_id = "b";
  b.bounds_mm = {-1, 1, -2, 2, -3, 3};
  b.T_image_box(0, 3) = 5;
  const auto j = box_json(b, 4, "vol", "operator");
  EXPECT_EQ(j["type"], "box");
  EXPECT_EQ(j["revision"], 4);
  EXPECT_EQ(j["T_image_box"][3], 5.0);
  EXPECT_EQ(j["T_image_box"][12], 0.0);
}

TEST(Messages, FramesRoundTripWithAlignedArrays) {
  const std::vector<float> v = {1.5f, -2.f, 3.25f, 4.f, 5.f, 6.f, 7.f};
  const std::vector<std::uint32_t> t = {0, 1, 2};
  const std::vector<std::int16_t> s = {-1000, 0, 1400};
  const std::string f = encode_frame({{"kind", "mesh"}, {"revision", 3}},
                                     {{"vertices", DType::kFloat32, v.data(), v.size()},
                                      {"triangles", DType::kUint32, t.data(), t.size()},
                                      {"voxels", DType::kInt16, s.data(), s.size()},
                                      {"empty", DType::kFloat32, nullptr, 0}});
  ASSERT_EQ(f.substr(0, 4), "LMN1");
  const auto d = decode_frame(f);
  EXPECT_EQ(d.header["kind"], "mesh");
  EXPECT_EQ(d.header["revision"], 3);
  ASSERT_EQ(d.arrays.size(), 4u);
  for (const auto& a : d.header["arrays"]) EXPECT_EQ(a["offset"].get<std::size_t>() % 8, 0u);
  std::vector<float> v2(v.size());
  std::memcpy(v2.data(), d.arrays[0].bytes.data(), d.arrays[0].bytes.size());
  EXPECT_EQ(v2, v);
  std::vector<std::uint32_t> t2(t.size());
  std::memcpy(t2.data(), d.arrays[1].bytes.data(), d.arrays[1].bytes.size());
  EXPECT_EQ(t2, t);
  std::vector<std::int16_t> s2(s.size());
  std::memcpy(s2.data(), d.arrays[2].bytes.data(), d.arrays[2].bytes.size());
  EXPECT_EQ(s2, s);
  EXPECT_EQ(d.arrays[3].count, 0u);
}

TEST(Messages, DamagedFramesAreErrors) {
  const std::vector<float> v = {1, 2, 3};
  const std::string f =
      encode_frame({{"kind", "points"}}, {{"p", DType::kFloat32, v.data(), v.size()}});
  EXPECT_THROW(decode_frame("LMN"), lamina::core::InvalidArgument);
  EXPECT_THROW(decode_frame("XXXX" + f.substr(4)), lamina::core::InvalidArgument);
  EXPECT_THROW(decode_frame(f.substr(0, f.size() - 8)),
               lamina::core::InvalidArgument);  // array cut
  std::string bad_header = f;
  bad_header[8] = '#';
  EXPECT_THROW(decode_frame(bad_header), lamina::core::InvalidArgument);
}

}  // namespace
}  // namespace lamina::console
