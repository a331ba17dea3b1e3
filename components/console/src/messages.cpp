// The console's browser messages: parsing with a reason for every rejection, and the binary
// frame layout (messages.hpp).
#include "lamina/console/messages.hpp"

#include <cmath>
#include <cstring>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::console {

namespace {

using nlohmann::json;

constexpr char kMagic[4] = {'L', 'M', 'N', '1'};
constexpr std::size_t kBoxIdMax = 63;  // string<64> in the IDL

// Field accessors that say which field was wrong.
const json& field(const json& j, const char* name) {
  const auto it = j.find(name);
  if (it == j.end()) throw core::InvalidArgument(std::string("missing field '") + name + "'");
  return *it;
}

double number(const json& j, const std::string& what) {
  if (!j.is_number()) throw core::InvalidArgument(what + " must be a number, got " + j.dump());
  const double v = j.get<double>();
  if (!std::isfinite(v)) throw core::InvalidArgument(what + " must be finite");
  return v;
}

template <std::size_t N>
std::array<double, N> numbers(const json& j, const char* name) {
  const json& a = field(j, name);
  if (!a.is_array() || a.size() != N) {
    throw core::InvalidArgument(std::string("'") + name + "' must be an array of " +
                                std::to_string(N) + " numbers");
  }
  std::array<double, N> out{};
  for (std::size_t i = 0; i < N; ++i)
    out[i] = number(a[i], std::string("'") + name + "'[" + std::to_string(i) + "]");
  return out;
}

std::string text_field(const json& j, const char* name, std::size_t max_chars) {
  const json& v = field(j, name);
  if (!v.is_string()) throw core::InvalidArgument(std::string("'") + name + "' must be a string");
  auto s = v.get<std::string>();
  if (s.size() > max_chars) {
    throw core::InvalidArgument(std::string("'") + name + "' is longer than " +
                                std::to_string(max_chars) + " characters");
  }
  return s;
}

BoxEdit parse_box(const json& j) {
  BoxEdit e;
  const json& id = field(j, "edit_id");
  if (!id.is_number_unsigned() && !(id.is_number_integer() && id.get<long long>() >= 0)) {
    throw core::InvalidArgument("'edit_id' must be a non-negative integer");
  }
  e.edit_id = id.get<std::uint64_t>();
  e.box.box_id = text_field(j, "box_id", kBoxIdMax);
  e.box.bounds_mm = numbers<6>(j, "bounds_mm");
  const auto m = numbers<16>(j, "T_image_box");
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) e.box.T_image_box(r, c) = m[static_cast<std::size_t>(4 * r + c)];
  e.box.validate();  // names the bad bound or the singular transform
  // validate() accepts any positive size; the side lengths in mm are the columns' norms.
  for (int axis = 0; axis < 3; ++axis) {
    const double side = (e.box.bounds_mm[2 * axis + 1] - e.box.bounds_mm[2 * axis]) *
                        e.box.T_image_box.block<3, 1>(0, axis).norm();
    if (side > kMaxBoxSideMm) {
      throw core::InvalidArgument("box side " + std::string(1, "xyz"[axis]) + " is " +
                                  std::to_string(side) + " mm, more than " +
                                  std::to_string(kMaxBoxSideMm) + " mm");
    }
  }
  return e;
}

SliceRequest parse_slice(const json& j) {
  SliceRequest r;
  const json& a = field(j, "axis");
  const std::string axis = a.is_string() ? a.get<std::string>() : "";
  if (axis == "axial")
    r.axis = SliceAxis::kAxial;
  else if (axis == "coronal")
    r.axis = SliceAxis::kCoronal;
  else if (axis == "sagittal")
    r.axis = SliceAxis::kSagittal;
  else
    throw core::InvalidArgument("'axis' must be \"axial\", \"coronal\" or \"sagittal\", got " +
                                a.dump());
  const json& i = field(j, "index");
  if (!i.is_number_integer())
    throw core::InvalidArgument("'index' must be an integer, got " + i.dump());
  r.index = i.get<long long>();
  return r;
}

CalibrateRequest parse_calibrate(const json& j) {
  CalibrateRequest r;
  r.tool_id = text_field(j, "tool_id", 63);
  if (r.tool_id.empty()) throw core::InvalidArgument("'tool_id' must not be empty");
  if (j.contains("duration_s")) r.duration_s = number(j["duration_s"], "'duration_s'");
  if (r.duration_s < 1.0 || r.duration_s > 600.0)
    throw core::InvalidArgument("'duration_s' must be in [1, 600] s");
  return r;
}

RegisterRobotRequest parse_register_robot(const json& j) {
  RegisterRobotRequest r;
  if (j.contains("duration_s")) r.duration_s = number(j["duration_s"], "'duration_s'");
  if (r.duration_s < 5.0 || r.duration_s > 600.0)
    throw core::InvalidArgument("'duration_s' must be in [5, 600] s");
  return r;
}

SpeedOverrideRequest parse_speed_override(const json& j) {
  SpeedOverrideRequest r;
  r.fraction = number(field(j, "fraction"), "'fraction'");
  if (!(r.fraction >= 0.0 && r.fraction <= 1.0))
    throw core::InvalidArgument("'fraction' must be in [0, 1] (0-100 % of the planned speeds)");
  return r;
}

}  // namespace

const char* slice_axis_name(SliceAxis axis) {
  switch (axis) {
    case SliceAxis::kAxial:
      return "axial";
    case SliceAxis::kCoronal:
      return "coronal";
    case SliceAxis::kSagittal:
      return "sagittal";
  }
  return "?";
}

std::variant<ClientMessage, ParseError> parse_client_message(const std::string& text) {
  if (text.empty())
    return ParseError{
        "empty or binary message: the console expects one JSON object per text message"};
  json j;
  try {
    j = json::parse(text);
  } catch (const json::exception& e) {  // parse_error, and out_of_range for a number like 1e999
    return ParseError{std::string("not JSON: ") + e.what()};
  }
  if (!j.is_object())
    return ParseError{"a message must be a JSON object, got " + std::string(j.type_name())};
  const auto t = j.find("type");
  if (t == j.end() || !t->is_string()) return ParseError{"a message needs a string field 'type'"};
  const std::string type = t->get<std::string>();
  try {
    if (type == "box") return ClientMessage{parse_box(j)};
    if (type == "slice") return ClientMessage{parse_slice(j)};
    if (type == "stop") return ClientMessage{StopRequest{}};
    if (type == "rearm") return ClientMessage{RearmRequest{}};
    if (type == "execute") return ClientMessage{ExecuteRequest{text_field(j, "plan_hash", 79)}};
    if (type == "calibrate") return ClientMessage{parse_calibrate(j)};
    if (type == "register_robot") return ClientMessage{parse_register_robot(j)};
    if (type == "correct_offset") return ClientMessage{CorrectOffsetRequest{}};
    if (type == "speed_override") return ClientMessage{parse_speed_override(j)};
  } catch (const std::exception& e) {
    return ParseError{type + ": " + e.what()};
  }
  return ParseError{"unknown message type '" + type + "'"};
}

std::string error_message(const std::string& message, const std::string& request_type) {
  json j = {{"type", "error"}, {"message", message}};
  if (!request_type.empty()) j["request"] = request_type;
  return j.dump();
}

json box_json(const imaging::BoundingBox& box, std::uint32_t revision, const std::string& volume_id,
              const std::string& source) {
  json T = json::array();
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T.push_back(box.T_image_box(r, c));
  return {{"type", "box"},        {"box_id", box.box_id},
          {"revision", revision}, {"bounds_mm", box.bounds_mm},
          {"T_image_box", T},     {"volume_id", volume_id},
          {"source", source}};
}

const char* dtype_name(DType t) {
  switch (t) {
    case DType::kFloat32:
      return "float32";
    case DType::kUint32:
      return "uint32";
    case DType::kInt16:
      return "int16";
    case DType::kUint8:
      return "uint8";
  }
  return "?";
}

std::size_t dtype_size(DType t) {
  switch (t) {
    case DType::kFloat32:
      return 4;
    case DType::kUint32:
      return 4;
    case DType::kInt16:
      return 2;
    case DType::kUint8:
      return 1;
  }
  return 1;
}

namespace {
std::size_t align8(std::size_t n) { return (n + 7) & ~std::size_t{7}; }
}  // namespace

std::string encode_frame(json header, const std::vector<ArrayView>& arrays) {
  // The offsets depend on the header's length and the header holds the offsets: lay the
  // arrays out after a header padded to a fixed width that is then checked.
  json descriptors = json::array();
  for (const auto& a : arrays) {
    descriptors.push_back(
        {{"name", a.name}, {"dtype", dtype_name(a.dtype)}, {"count", a.count}, {"offset", 0}});
  }
  header["arrays"] = descriptors;
  std::size_t header_room = align8(header.dump().size() + 8 + 24 * arrays.size() + 16);
  for (;;) {
    std::size_t offset = align8(8 + header_room);
    for (std::size_t i = 0; i < arrays.size(); ++i) {
      header["arrays"][i]["offset"] = offset;
      offset = align8(offset + arrays[i].count * dtype_size(arrays[i].dtype));
    }
    const std::string text = header.dump();
    if (text.size() > header_room) {
      header_room = align8(text.size());
      continue;
    }
    std::string out(offset, '\0');
    std::memcpy(out.data(), kMagic, 4);
    const auto h = static_cast<std::uint32_t>(header_room);
    for (int b = 0; b < 4; ++b)
      out[4 + static_cast<std::size_t>(b)] = static_cast<char>((h >> (8 * b)) & 0xff);
    std::memcpy(out.data() + 8, text.data(), text.size());
    std::memset(out.data() + 8 + text.size(), ' ',
                header_room - text.size());  // JSON allows trailing blanks
    for (std::size_t i = 0; i < arrays.size(); ++i) {
      const std::size_t bytes = arrays[i].count * dtype_size(arrays[i].dtype);
      if (bytes)
        std::memcpy(out.data() + header["arrays"][i]["offset"].get<std::size_t>(), arrays[i].data,
                    bytes);
    }
    return out;
  }
}

DecodedFrame decode_frame(const std::string& frame) {
  if (frame.size() < 8 || std::memcmp(frame.data(), kMagic, 4) != 0)
    throw core::InvalidArgument("frame: bad magic or too short");
  std::uint32_t h = 0;
  for (int b = 0; b < 4; ++b)
    h |= static_cast<std::uint32_t>(
             static_cast<unsigned char>(frame[4 + static_cast<std::size_t>(b)]))
         << (8 * b);
  if (8 + static_cast<std::size_t>(h) > frame.size())
    throw core::InvalidArgument("frame: header longer than the frame");
  DecodedFrame out;
  try {
    out.header = json::parse(frame.substr(8, h));
  } catch (const json::parse_error& e) {
    throw core::InvalidArgument(std::string("frame: bad header: ") + e.what());
  }
  if (!out.header.contains("arrays") || !out.header["arrays"].is_array())
    throw core::InvalidArgument("frame: no arrays in header");
  for (const auto& d : out.header["arrays"]) {
    DecodedArray a;
    a.name = d.at("name").get<std::string>();
    const auto t = d.at("dtype").get<std::string>();
    if (t == "float32")
      a.dtype = DType::kFloat32;
    else if (t == "uint32")
      a.dtype = DType::kUint32;
    else if (t == "int16")
      a.dtype = DType::kInt16;
    else if (t == "uint8")
      a.dtype = DType::kUint8;
    else
      throw core::InvalidArgument("frame: unknown dtype " + t);
    a.count = d.at("count").get<std::size_t>();
    const auto offset = d.at("offset").get<std::size_t>();
    const std::size_t bytes = a.count * dtype_size(a.dtype);
    if (offset % 8 != 0 || offset < 8 + h || offset + bytes > frame.size()) {
      throw core::InvalidArgument("frame: array '" + a.name + "' outside the frame or misaligned");
    }
    a.bytes = frame.substr(offset, bytes);
    out.arrays.push_back(std::move(a));
  }
  return out;
}

}  // namespace lamina::console
