// RTDE (port 30004), the interface Universal Robots recommends for state and inputs: the
// package framing, the field types, recipes and data packages, both directions (the adapter
// is the client, the simulator the controller). Layout from ../shared/docs/reference/
// ur-protocol.md §5: every package is a big-endian `uint16 size` (the header's 3 bytes
// included), `uint8 type`, then its payload. No sockets and no DDS here.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <string>
#include <variant>
#include <vector>

#include "lamina/core/errors.hpp"

namespace lamina::ur5::rtde {

// Bytes that are not RTDE, or a request the other side cannot answer (bad input, exit 2).
class RtdeError : public core::Error {
 public:
  using core::Error::Error;
};

enum class PackageType : std::uint8_t {
  kRequestProtocolVersion = 'V',
  kGetUrcontrolVersion = 'v',
  kTextMessage = 'M',
  kDataPackage = 'U',
  kSetupOutputs = 'O',
  kSetupInputs = 'I',
  kStart = 'S',
  kPause = 'P',
};

struct Package {
  PackageType type = PackageType::kDataPackage;
  std::vector<std::uint8_t> payload;
};

// Header + payload. Throws RtdeError when the whole package would exceed 65535 bytes.
std::vector<std::uint8_t> encode(PackageType type, const std::vector<std::uint8_t>& payload);

// Splits a byte stream into packages. A size under 3 or an unknown type is an error (the stream
// cannot be re-synchronised: the connection is to be closed); bytes of a partial package wait
// for the rest.
class PackageReader {
 public:
  void feed(const std::uint8_t* data, std::size_t size);
  // The next complete package; throws RtdeError naming the bad header.
  std::optional<Package> next();

 private:
  std::vector<std::uint8_t> buffer_;
};

// ---- field types and the controller's field table
enum class FieldType {
  kBool,
  kUint8,
  kUint32,
  kUint64,
  kInt32,
  kDouble,
  kVector3d,
  kVector6d,
  kVector6Int32,
  kVector6Uint32,
};
const char* type_name(FieldType type);  // "DOUBLE", "VECTOR6D", ...
std::optional<FieldType> parse_type_name(const std::string& name);
std::size_t type_size(FieldType type);  // bytes in a data package

// The output fields a controller offers and the input fields it takes, with their types (the
// subset Lamina uses, with UR's names); nullopt: the controller answers NOT_FOUND.
std::optional<FieldType> output_field_type(const std::string& name);
std::optional<FieldType> input_field_type(const std::string& name);

using Value = std::variant<bool, std::uint8_t, std::uint32_t, std::uint64_t, std::int32_t, double,
                           std::array<double, 3>, std::array<double, 6>,
                           std::array<std::int32_t, 6>, std::array<std::uint32_t, 6>>;

// A negotiated recipe: the controller's id for it and the fields in order with their types.
struct Recipe {
  std::uint8_t id = 0;
  std::vector<std::string> names;
  std::vector<FieldType> types;
};

// ---- client -> controller
std::vector<std::uint8_t> request_protocol_version(std::uint16_t version);
std::vector<std::uint8_t> get_urcontrol_version();
// Protocol 2 carries the output frequency (Hz; 0 = the controller's maximum); protocol 1 not.
std::vector<std::uint8_t> setup_outputs(std::uint16_t protocol, double frequency_hz,
                                        const std::vector<std::string>& names);
std::vector<std::uint8_t> setup_inputs(const std::vector<std::string>& names);
std::vector<std::uint8_t> start();
std::vector<std::uint8_t> pause();
// A data package of `recipe` (protocol 2: with its id). Throws RtdeError when a value's type is
// not its field's.
std::vector<std::uint8_t> data_package(std::uint16_t protocol, const Recipe& recipe,
                                       const std::vector<Value>& values);
// The same into `out` (cleared first; its capacity is kept, so a caller that reuses `out` for a
// recipe allocates nothing after the first package: the simulator's tick).
void data_package_into(std::uint16_t protocol, const Recipe& recipe,
                       const std::vector<Value>& values, std::vector<std::uint8_t>& out);

// ---- controller replies, as the client reads them (each throws RtdeError for a package of
// another type or a payload of the wrong size)
bool parse_accepted(const Package& p, PackageType expected);  // V, S, P replies
struct UrcontrolVersion {
  std::uint32_t major = 0, minor = 0, bugfix = 0, build = 0;
};
UrcontrolVersion parse_urcontrol_version(const Package& p);
// The recipe a setup reply gives for the fields asked. Throws RtdeError naming every field the
// controller does not have (NOT_FOUND) or another client holds (IN_USE).
Recipe parse_setup_reply(const Package& p, std::uint16_t protocol,
                         const std::vector<std::string>& names_asked);
std::vector<Value> parse_data_package(const Package& p, std::uint16_t protocol,
                                      const Recipe& recipe);
struct TextMessage {
  std::string message, source;
  std::uint8_t level = 0;  // 0 exception, 1 error, 2 warning, 3 info
};
TextMessage parse_text_message(const Package& p);
std::vector<std::uint8_t> text_message(const TextMessage& m);

// ---- the controller's side (the simulator)
std::uint16_t parse_protocol_request(const Package& p);
struct OutputsRequest {
  double frequency_hz = 0;  // protocol 1: 0 (the controller's rate)
  std::vector<std::string> names;
};
OutputsRequest parse_setup_outputs_request(const Package& p, std::uint16_t protocol);
std::vector<std::string> parse_setup_inputs_request(const Package& p);
std::vector<std::uint8_t> reply_accepted(PackageType type, bool accepted);
std::vector<std::uint8_t> reply_urcontrol_version(const UrcontrolVersion& v);
// The controller's answer to a setup request: each name's type, NOT_FOUND where it has no such
// field (then the recipe id is 0: refused). `outputs` chooses the output or the input table.
std::vector<std::uint8_t> reply_setup(PackageType type, std::uint16_t protocol,
                                      std::uint8_t recipe_id, const std::vector<std::string>& names,
                                      bool outputs);
// A setup reply with the controller's answer per field as given: a type name, "NOT_FOUND" or
// "IN_USE" (an input another client holds). Any answer that is not a type refuses the recipe
// (id 0 in protocol 2).
std::vector<std::uint8_t> reply_setup_answers(PackageType type, std::uint16_t protocol,
                                              std::uint8_t recipe_id,
                                              const std::vector<std::string>& answers);
// The recipe id of a protocol-2 data package (its first payload byte). Throws RtdeError for an
// empty payload.
std::uint8_t data_package_recipe_id(const Package& p);

}  // namespace lamina::ur5::rtde
