#include "lamina/ur5/rtde/rtde.hpp"

#include <cstdio>
#include <cstring>
#include <map>
#include <type_traits>

namespace lamina::ur5::rtde {

namespace {

void put_u8(std::vector<std::uint8_t>& out, std::uint8_t v) { out.push_back(v); }
void put_u16(std::vector<std::uint8_t>& out, std::uint16_t v) {
  out.push_back(static_cast<std::uint8_t>(v >> 8));
  out.push_back(static_cast<std::uint8_t>(v));
}
void put_u32(std::vector<std::uint8_t>& out, std::uint32_t v) {
  for (int s = 24; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}
void put_u64(std::vector<std::uint8_t>& out, std::uint64_t v) {
  for (int s = 56; s >= 0; s -= 8) out.push_back(static_cast<std::uint8_t>(v >> s));
}
void put_double(std::vector<std::uint8_t>& out, double d) {
  std::uint64_t v = 0;
  std::memcpy(&v, &d, sizeof v);
  put_u64(out, v);
}
void put_text(std::vector<std::uint8_t>& out, const std::string& s) {
  out.insert(out.end(), s.begin(), s.end());
}

// Reads big-endian values from a payload, refusing to read past its end.
class Cursor {
 public:
  Cursor(const std::vector<std::uint8_t>& b, const char* what) : b_(b), what_(what) {}
  std::uint64_t take(std::size_t n) {
    if (pos_ + n > b_.size())
      throw RtdeError(std::string("RTDE ") + what_ + ": payload of " + std::to_string(b_.size()) +
                      " bytes ends inside a field at byte " + std::to_string(pos_));
    std::uint64_t v = 0;
    for (std::size_t i = 0; i < n; ++i) v = (v << 8) | b_[pos_++];
    return v;
  }
  double take_double() {
    const std::uint64_t v = take(8);
    double d = 0;
    std::memcpy(&d, &v, sizeof d);
    return d;
  }
  std::string rest() {
    std::string s(b_.begin() + static_cast<std::ptrdiff_t>(pos_), b_.end());
    pos_ = b_.size();
    return s;
  }
  std::string take_text(std::size_t n) {
    if (pos_ + n > b_.size())
      throw RtdeError(std::string("RTDE ") + what_ + ": text of " + std::to_string(n) +
                      " bytes runs past the payload");
    std::string s(b_.begin() + static_cast<std::ptrdiff_t>(pos_),
                  b_.begin() + static_cast<std::ptrdiff_t>(pos_ + n));
    pos_ += n;
    return s;
  }
  bool done() const { return pos_ == b_.size(); }
  std::size_t position() const { return pos_; }

 private:
  const std::vector<std::uint8_t>& b_;
  const char* what_;
  std::size_t pos_ = 0;
};

bool known_type(std::uint8_t t) {
  switch (static_cast<PackageType>(t)) {
    case PackageType::kRequestProtocolVersion:
    case PackageType::kGetUrcontrolVersion:
    case PackageType::kTextMessage:
    case PackageType::kDataPackage:
    case PackageType::kSetupOutputs:
    case PackageType::kSetupInputs:
    case PackageType::kStart:
    case PackageType::kPause:
      return true;
  }
  return false;
}

void expect_type(const Package& p, PackageType t, const char* what) {
  if (p.type != t)
    throw RtdeError(std::string("RTDE: expected a ") + what + " package ('" + static_cast<char>(t) +
                    "'), got '" + static_cast<char>(p.type) + "'");
}

std::vector<std::string> split_names(const std::string& text) {
  std::vector<std::string> out;
  std::string cur;
  for (char c : text) {
    if (c == ',') {
      out.push_back(cur);
      cur.clear();
    } else {
      cur += c;
    }
  }
  if (!cur.empty() || !out.empty()) out.push_back(cur);
  return out;
}

std::string join_names(const std::vector<std::string>& names) {
  std::string s;
  for (const auto& n : names) {
    if (n.empty() || n.find(',') != std::string::npos)
      throw RtdeError("RTDE: field name '" + n + "' is empty or contains a comma");
    s += (s.empty() ? "" : ",") + n;
  }
  // The controller takes at most 2048 bytes of names (UR's RTDE manual).
  if (s.size() > 2048)
    throw RtdeError("RTDE: " + std::to_string(s.size()) + " bytes of field names (limit 2048)");
  return s;
}

const std::map<std::string, FieldType>& outputs_table() {
  static const std::map<std::string, FieldType> t = [] {
    std::map<std::string, FieldType> m = {
        {"timestamp", FieldType::kDouble},
        {"actual_q", FieldType::kVector6d},
        {"actual_qd", FieldType::kVector6d},
        {"target_q", FieldType::kVector6d},
        {"actual_TCP_pose", FieldType::kVector6d},
        {"actual_TCP_speed", FieldType::kVector6d},
        {"actual_TCP_force", FieldType::kVector6d},
        {"target_TCP_pose", FieldType::kVector6d},
        {"target_TCP_speed", FieldType::kVector6d},
        {"robot_mode", FieldType::kInt32},
        {"joint_mode", FieldType::kVector6Int32},
        {"safety_mode", FieldType::kInt32},
        {"safety_status", FieldType::kInt32},
        {"runtime_state", FieldType::kUint32},
        {"speed_scaling", FieldType::kDouble},
        {"target_speed_fraction", FieldType::kDouble},
        {"actual_digital_input_bits", FieldType::kUint64},
        {"actual_digital_output_bits", FieldType::kUint64},
        {"robot_status_bits", FieldType::kUint32},
        {"safety_status_bits", FieldType::kUint32},
        {"output_bit_registers0_to_31", FieldType::kUint32},
        {"output_bit_registers32_to_63", FieldType::kUint32},
    };
    for (int i = 0; i < 48; ++i) {
      m["output_int_register_" + std::to_string(i)] = FieldType::kInt32;
      m["output_double_register_" + std::to_string(i)] = FieldType::kDouble;
    }
    return m;
  }();
  return t;
}

const std::map<std::string, FieldType>& inputs_table() {
  static const std::map<std::string, FieldType> t = [] {
    std::map<std::string, FieldType> m = {
        {"speed_slider_mask", FieldType::kUint32},
        {"speed_slider_fraction", FieldType::kDouble},
        {"standard_digital_output_mask", FieldType::kUint8},
        {"standard_digital_output", FieldType::kUint8},
        {"input_bit_registers0_to_31", FieldType::kUint32},
        {"input_bit_registers32_to_63", FieldType::kUint32},
    };
    for (int i = 0; i < 48; ++i) {
      m["input_int_register_" + std::to_string(i)] = FieldType::kInt32;
      m["input_double_register_" + std::to_string(i)] = FieldType::kDouble;
    }
    return m;
  }();
  return t;
}

bool value_has_type(const Value& v, FieldType t) {
  switch (t) {
    case FieldType::kBool:
      return std::holds_alternative<bool>(v);
    case FieldType::kUint8:
      return std::holds_alternative<std::uint8_t>(v);
    case FieldType::kUint32:
      return std::holds_alternative<std::uint32_t>(v);
    case FieldType::kUint64:
      return std::holds_alternative<std::uint64_t>(v);
    case FieldType::kInt32:
      return std::holds_alternative<std::int32_t>(v);
    case FieldType::kDouble:
      return std::holds_alternative<double>(v);
    case FieldType::kVector3d:
      return std::holds_alternative<std::array<double, 3>>(v);
    case FieldType::kVector6d:
      return std::holds_alternative<std::array<double, 6>>(v);
    case FieldType::kVector6Int32:
      return std::holds_alternative<std::array<std::int32_t, 6>>(v);
    case FieldType::kVector6Uint32:
      return std::holds_alternative<std::array<std::uint32_t, 6>>(v);
  }
  return false;
}

void put_value(std::vector<std::uint8_t>& out, const Value& v) {
  std::visit(
      [&out](const auto& x) {
        using T = std::decay_t<decltype(x)>;
        if constexpr (std::is_same_v<T, bool>) {
          put_u8(out, x ? 1 : 0);
        } else if constexpr (std::is_same_v<T, std::uint8_t>) {
          put_u8(out, x);
        } else if constexpr (std::is_same_v<T, std::uint32_t>) {
          put_u32(out, x);
        } else if constexpr (std::is_same_v<T, std::uint64_t>) {
          put_u64(out, x);
        } else if constexpr (std::is_same_v<T, std::int32_t>) {
          put_u32(out, static_cast<std::uint32_t>(x));
        } else if constexpr (std::is_same_v<T, double>) {
          put_double(out, x);
        } else if constexpr (std::is_same_v<T, std::array<double, 3>> ||
                             std::is_same_v<T, std::array<double, 6>>) {
          for (double d : x) put_double(out, d);
        } else {
          for (auto i : x) put_u32(out, static_cast<std::uint32_t>(i));
        }
      },
      v);
}

Value take_value(Cursor& c, FieldType t) {
  switch (t) {
    case FieldType::kBool:
      return c.take(1) != 0;
    case FieldType::kUint8:
      return static_cast<std::uint8_t>(c.take(1));
    case FieldType::kUint32:
      return static_cast<std::uint32_t>(c.take(4));
    case FieldType::kUint64:
      return static_cast<std::uint64_t>(c.take(8));
    case FieldType::kInt32:
      return static_cast<std::int32_t>(static_cast<std::uint32_t>(c.take(4)));
    case FieldType::kDouble:
      return c.take_double();
    case FieldType::kVector3d: {
      std::array<double, 3> a{};
      for (auto& d : a) d = c.take_double();
      return a;
    }
    case FieldType::kVector6d: {
      std::array<double, 6> a{};
      for (auto& d : a) d = c.take_double();
      return a;
    }
    case FieldType::kVector6Int32: {
      std::array<std::int32_t, 6> a{};
      for (auto& i : a) i = static_cast<std::int32_t>(static_cast<std::uint32_t>(c.take(4)));
      return a;
    }
    case FieldType::kVector6Uint32: {
      std::array<std::uint32_t, 6> a{};
      for (auto& i : a) i = static_cast<std::uint32_t>(c.take(4));
      return a;
    }
  }
  throw RtdeError("RTDE: unknown field type");
}

}  // namespace

std::vector<std::uint8_t> encode(PackageType type, const std::vector<std::uint8_t>& payload) {
  const std::size_t size = payload.size() + 3;
  if (size > 0xffff)
    throw RtdeError("RTDE: a package of " + std::to_string(size) + " bytes (limit 65535)");
  std::vector<std::uint8_t> out;
  out.reserve(size);
  put_u16(out, static_cast<std::uint16_t>(size));
  put_u8(out, static_cast<std::uint8_t>(type));
  out.insert(out.end(), payload.begin(), payload.end());
  return out;
}

void PackageReader::feed(const std::uint8_t* data, std::size_t size) {
  buffer_.insert(buffer_.end(), data, data + size);
}

std::optional<Package> PackageReader::next() {
  if (buffer_.size() < 3) return std::nullopt;
  const std::size_t size = (std::size_t{buffer_[0]} << 8) | buffer_[1];
  if (size < 3)
    throw RtdeError("RTDE: package size " + std::to_string(size) + " is smaller than its header");
  if (!known_type(buffer_[2])) {
    char hex[8];
    std::snprintf(hex, sizeof hex, "0x%02x", buffer_[2]);
    throw RtdeError(std::string("RTDE: unknown package type ") + hex);
  }
  if (buffer_.size() < size) return std::nullopt;
  Package p;
  p.type = static_cast<PackageType>(buffer_[2]);
  p.payload.assign(buffer_.begin() + 3, buffer_.begin() + static_cast<std::ptrdiff_t>(size));
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(size));
  return p;
}

const char* type_name(FieldType t) {
  switch (t) {
    case FieldType::kBool:
      return "BOOL";
    case FieldType::kUint8:
      return "UINT8";
    case FieldType::kUint32:
      return "UINT32";
    case FieldType::kUint64:
      return "UINT64";
    case FieldType::kInt32:
      return "INT32";
    case FieldType::kDouble:
      return "DOUBLE";
    case FieldType::kVector3d:
      return "VECTOR3D";
    case FieldType::kVector6d:
      return "VECTOR6D";
    case FieldType::kVector6Int32:
      return "VECTOR6INT32";
    case FieldType::kVector6Uint32:
      return "VECTOR6UINT32";
  }
  return "?";
}

std::optional<FieldType> parse_type_name(const std::string& name) {
  for (const FieldType t :
       {FieldType::kBool, FieldType::kUint8, FieldType::kUint32, FieldType::kUint64,
        FieldType::kInt32, FieldType::kDouble, FieldType::kVector3d, FieldType::kVector6d,
        FieldType::kVector6Int32, FieldType::kVector6Uint32}) {
    if (name == type_name(t)) return t;
  }
  return std::nullopt;
}

std::size_t type_size(FieldType t) {
  switch (t) {
    case FieldType::kBool:
    case FieldType::kUint8:
      return 1;
    case FieldType::kUint32:
    case FieldType::kInt32:
      return 4;
    case FieldType::kUint64:
    case FieldType::kDouble:
      return 8;
    case FieldType::kVector3d:
    case FieldType::kVector6Int32:
    case FieldType::kVector6Uint32:
      return 24;
    case FieldType::kVector6d:
      return 48;
  }
  return 0;
}

std::optional<FieldType> output_field_type(const std::string& name) {
  const auto it = outputs_table().find(name);
  return it == outputs_table().end() ? std::nullopt : std::optional<FieldType>(it->second);
}

std::optional<FieldType> input_field_type(const std::string& name) {
  const auto it = inputs_table().find(name);
  return it == inputs_table().end() ? std::nullopt : std::optional<FieldType>(it->second);
}

std::vector<std::uint8_t> request_protocol_version(std::uint16_t version) {
  std::vector<std::uint8_t> p;
  put_u16(p, version);
  return encode(PackageType::kRequestProtocolVersion, p);
}

std::vector<std::uint8_t> get_urcontrol_version() {
  return encode(PackageType::kGetUrcontrolVersion, {});
}

std::vector<std::uint8_t> setup_outputs(std::uint16_t protocol, double frequency_hz,
                                        const std::vector<std::string>& names) {
  if (!(frequency_hz >= 0 && frequency_hz <= 500))
    throw RtdeError("RTDE: output frequency " + std::to_string(frequency_hz) +
                    " Hz outside [0, 500]");
  std::vector<std::uint8_t> p;
  if (protocol >= 2) put_double(p, frequency_hz);
  put_text(p, join_names(names));
  return encode(PackageType::kSetupOutputs, p);
}

std::vector<std::uint8_t> setup_inputs(const std::vector<std::string>& names) {
  std::vector<std::uint8_t> p;
  put_text(p, join_names(names));
  return encode(PackageType::kSetupInputs, p);
}

std::vector<std::uint8_t> start() { return encode(PackageType::kStart, {}); }
std::vector<std::uint8_t> pause() { return encode(PackageType::kPause, {}); }

std::vector<std::uint8_t> data_package(std::uint16_t protocol, const Recipe& recipe,
                                       const std::vector<Value>& values) {
  std::vector<std::uint8_t> out;
  data_package_into(protocol, recipe, values, out);
  return out;
}

void data_package_into(std::uint16_t protocol, const Recipe& recipe,
                       const std::vector<Value>& values, std::vector<std::uint8_t>& out) {
  if (values.size() != recipe.types.size())
    throw RtdeError("RTDE: " + std::to_string(values.size()) + " values for a recipe of " +
                    std::to_string(recipe.types.size()) + " fields");
  out.clear();
  put_u16(out, 0);  // the size, written once the payload is known
  put_u8(out, static_cast<std::uint8_t>(PackageType::kDataPackage));
  if (protocol >= 2) put_u8(out, recipe.id);
  for (std::size_t i = 0; i < values.size(); ++i) {
    if (!value_has_type(values[i], recipe.types[i]))
      throw RtdeError("RTDE: the value for '" +
                      (i < recipe.names.size() ? recipe.names[i] : std::to_string(i)) +
                      "' is not a " + type_name(recipe.types[i]));
    put_value(out, values[i]);
  }
  if (out.size() > 0xffff)
    throw RtdeError("RTDE: a package of " + std::to_string(out.size()) + " bytes (limit 65535)");
  out[0] = static_cast<std::uint8_t>(out.size() >> 8);
  out[1] = static_cast<std::uint8_t>(out.size());
}

std::uint8_t data_package_recipe_id(const Package& p) {
  expect_type(p, PackageType::kDataPackage, "data");
  if (p.payload.empty()) throw RtdeError("RTDE data package: no recipe id (empty payload)");
  return p.payload[0];
}

bool parse_accepted(const Package& p, PackageType expected) {
  expect_type(p, expected, "reply");
  Cursor c(p.payload, "reply");
  const bool ok = c.take(1) != 0;
  if (!c.done()) throw RtdeError("RTDE reply: trailing bytes after the accepted flag");
  return ok;
}

UrcontrolVersion parse_urcontrol_version(const Package& p) {
  expect_type(p, PackageType::kGetUrcontrolVersion, "URControl version");
  Cursor c(p.payload, "URControl version");
  UrcontrolVersion v;
  v.major = static_cast<std::uint32_t>(c.take(4));
  v.minor = static_cast<std::uint32_t>(c.take(4));
  v.bugfix = static_cast<std::uint32_t>(c.take(4));
  v.build = static_cast<std::uint32_t>(c.take(4));
  if (!c.done()) throw RtdeError("RTDE URControl version: trailing bytes");
  return v;
}

Recipe parse_setup_reply(const Package& p, std::uint16_t protocol,
                         const std::vector<std::string>& names_asked) {
  if (p.type != PackageType::kSetupOutputs && p.type != PackageType::kSetupInputs)
    throw RtdeError("RTDE: expected a setup reply ('O' or 'I')");
  Cursor c(p.payload, "setup reply");
  Recipe r;
  if (protocol >= 2) r.id = static_cast<std::uint8_t>(c.take(1));
  const auto types = split_names(c.rest());
  if (types.size() != names_asked.size())
    throw RtdeError("RTDE setup reply: " + std::to_string(types.size()) + " types for " +
                    std::to_string(names_asked.size()) + " fields asked");
  std::string refused;
  for (std::size_t i = 0; i < types.size(); ++i) {
    if (types[i] == "NOT_FOUND" || types[i] == "IN_USE") {
      refused += (refused.empty() ? "" : ", ") + names_asked[i] + " (" + types[i] + ")";
      continue;
    }
    const auto t = parse_type_name(types[i]);
    if (!t) throw RtdeError("RTDE setup reply: unknown type '" + types[i] + "'");
    r.types.push_back(*t);
  }
  if (!refused.empty()) throw RtdeError("RTDE: the controller refused the recipe: " + refused);
  if (protocol >= 2 && r.id == 0) throw RtdeError("RTDE: the controller refused the recipe (id 0)");
  r.names = names_asked;
  return r;
}

std::vector<Value> parse_data_package(const Package& p, std::uint16_t protocol,
                                      const Recipe& recipe) {
  expect_type(p, PackageType::kDataPackage, "data");
  Cursor c(p.payload, "data package");
  if (protocol >= 2) {
    const auto id = static_cast<std::uint8_t>(c.take(1));
    if (id != recipe.id)
      throw RtdeError("RTDE data package for recipe " + std::to_string(id) + ", expected " +
                      std::to_string(recipe.id));
  }
  std::vector<Value> values;
  values.reserve(recipe.types.size());
  for (const auto t : recipe.types) values.push_back(take_value(c, t));
  if (!c.done())
    throw RtdeError("RTDE data package: " + std::to_string(p.payload.size() - c.position()) +
                    " bytes beyond the recipe's fields");
  return values;
}

TextMessage parse_text_message(const Package& p) {
  expect_type(p, PackageType::kTextMessage, "text message");
  Cursor c(p.payload, "text message");
  TextMessage m;
  m.message = c.take_text(static_cast<std::size_t>(c.take(1)));
  m.source = c.take_text(static_cast<std::size_t>(c.take(1)));
  m.level = static_cast<std::uint8_t>(c.take(1));
  if (!c.done()) throw RtdeError("RTDE text message: trailing bytes");
  return m;
}

std::vector<std::uint8_t> text_message(const TextMessage& m) {
  if (m.message.size() > 255 || m.source.size() > 255)
    throw RtdeError("RTDE text message: message and source are at most 255 bytes each");
  std::vector<std::uint8_t> p;
  put_u8(p, static_cast<std::uint8_t>(m.message.size()));
  put_text(p, m.message);
  put_u8(p, static_cast<std::uint8_t>(m.source.size()));
  put_text(p, m.source);
  put_u8(p, m.level);
  return encode(PackageType::kTextMessage, p);
}

std::uint16_t parse_protocol_request(const Package& p) {
  expect_type(p, PackageType::kRequestProtocolVersion, "protocol version request");
  Cursor c(p.payload, "protocol version request");
  const auto v = static_cast<std::uint16_t>(c.take(2));
  if (!c.done()) throw RtdeError("RTDE protocol version request: trailing bytes");
  return v;
}

OutputsRequest parse_setup_outputs_request(const Package& p, std::uint16_t protocol) {
  expect_type(p, PackageType::kSetupOutputs, "setup outputs");
  Cursor c(p.payload, "setup outputs");
  OutputsRequest r;
  if (protocol >= 2) r.frequency_hz = c.take_double();
  r.names = split_names(c.rest());
  if (r.names.empty()) throw RtdeError("RTDE setup outputs: no field names");
  return r;
}

std::vector<std::string> parse_setup_inputs_request(const Package& p) {
  expect_type(p, PackageType::kSetupInputs, "setup inputs");
  Cursor c(p.payload, "setup inputs");
  auto names = split_names(c.rest());
  if (names.empty()) throw RtdeError("RTDE setup inputs: no field names");
  return names;
}

std::vector<std::uint8_t> reply_accepted(PackageType type, bool accepted) {
  return encode(type, {static_cast<std::uint8_t>(accepted ? 1 : 0)});
}

std::vector<std::uint8_t> reply_urcontrol_version(const UrcontrolVersion& v) {
  std::vector<std::uint8_t> p;
  put_u32(p, v.major);
  put_u32(p, v.minor);
  put_u32(p, v.bugfix);
  put_u32(p, v.build);
  return encode(PackageType::kGetUrcontrolVersion, p);
}

std::vector<std::uint8_t> reply_setup(PackageType type, std::uint16_t protocol,
                                      std::uint8_t recipe_id, const std::vector<std::string>& names,
                                      bool outputs) {
  std::vector<std::string> answers;
  answers.reserve(names.size());
  for (const auto& n : names) {
    const auto t = outputs ? output_field_type(n) : input_field_type(n);
    answers.emplace_back(t ? type_name(*t) : "NOT_FOUND");
  }
  return reply_setup_answers(type, protocol, recipe_id, answers);
}

std::vector<std::uint8_t> reply_setup_answers(PackageType type, std::uint16_t protocol,
                                              std::uint8_t recipe_id,
                                              const std::vector<std::string>& answers) {
  std::string types;
  bool all_found = true;
  for (const auto& a : answers) {
    all_found = all_found && parse_type_name(a).has_value();
    types += (types.empty() ? "" : ",") + a;
  }
  std::vector<std::uint8_t> p;
  if (protocol >= 2) put_u8(p, all_found ? recipe_id : 0);
  put_text(p, types);
  return encode(type, p);
}

}  // namespace lamina::ur5::rtde
