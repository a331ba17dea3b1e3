// NDI Combined API (Polaris Vicra / Spectra / Vega): CRC-16/ARC, command framing, reply
// framing with resynchronisation, ERROR/WARNING decoding, and the TX (text) and BX (binary)
// tracking replies. Pure C++, no DDS, no I/O: the same code serves the adapter and tests.
// Byte layouts follow ../shared/docs/reference/ndi-protocol.md (sections 2, 6, 7).
#pragma once

#include <array>
#include <cstdint>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <vector>

#include "lamina/core/errors.hpp"

namespace lamina::ndi {

// A protocol or device error with a readable message (never a bare code).
// (a run-time failure, exit 1; its subclasses LinkError and TimeoutError too).
class NdiError : public core::RuntimeFailure {
 public:
  using core::RuntimeFailure::RuntimeFailure;
};

// CRC-16/ARC: reflected polynomial 0xA001, init 0, no final XOR ("123456789" -> 0xBB3D).
uint16_t crc16(std::string_view bytes);
uint16_t crc16(const uint8_t* data, std::size_t size, uint16_t crc = 0);
// Four upper-case hex digits.
std::string hex4(uint16_t value);

// "NAME:params" + CRC + CR, the CRC'd command form (CRC over "NAME:params").
std::string frame_command(std::string_view name, std::string_view params = {});

// Readable text of an ERRORxx / WARNINGxx code (reference §2.4).
std::string error_message(int code);
std::string warning_message(int code);

// One reply frame from the device, CRC already verified.
struct ReplyFrame {
  enum class Kind { Okay, Reset, Error, Warning, Data, Binary };
  Kind kind = Kind::Data;
  int code = 0;                   // ERRORxx / WARNINGxx code
  std::string text;               // ASCII: the reply without CRC and CR
  std::vector<uint8_t> binary;    // Binary: the whole reply, header to trailing CRC
  int64_t last_byte_mono_ns = 0;  // CLOCK_MONOTONIC when the frame's last byte was taken in
};
const char* to_string(ReplyFrame::Kind kind);

// Splits a byte stream into verified reply frames. Garbage before a reply and frames with a
// bad CRC are discarded and counted; the next good frame is found again (resynchronisation).
class ReplyExtractor {
 public:
  void append(const uint8_t* data, std::size_t size, int64_t mono_ns = 0);
  void append(std::string_view bytes, int64_t mono_ns = 0) {
    append(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size(), mono_ns);
  }
  // The next complete, CRC-valid frame, or nullopt when more bytes are needed.
  std::optional<ReplyFrame> next();
  void clear() { buffer_.clear(); }
  std::size_t buffered() const { return buffer_.size(); }

  uint64_t crc_errors() const { return crc_errors_; }
  uint64_t discarded_bytes() const { return discarded_bytes_; }

  // Replies longer than this without a CR are garbage.
  static constexpr std::size_t kMaxAsciiReply = 4096;

 private:
  void discard(std::size_t n);
  std::vector<uint8_t> buffer_;
  int64_t last_mono_ns_ = 0;
  uint64_t crc_errors_ = 0;
  uint64_t discarded_bytes_ = 0;
};

// Port status bits (reference §6.4).
namespace port_status {
constexpr uint32_t kOccupied = 0x0001;
constexpr uint32_t kInitialized = 0x0010;
constexpr uint32_t kEnabled = 0x0020;
constexpr uint32_t kOutOfVolume = 0x0040;
constexpr uint32_t kPartiallyOutOfVolume = 0x0080;
constexpr uint32_t kAlgorithmLimitation = 0x0100;
constexpr uint32_t kIrInterference = 0x0200;
}  // namespace port_status

// Reply option bits of TX/BX (reference §6.3).
namespace reply_option {
constexpr uint16_t kTransform = 0x0001;
constexpr uint16_t kOutOfVolumeToo = 0x0800;
}  // namespace reply_option

// One handle of a TX/BX reply.
struct HandleRecord {
  enum class State { Valid, Missing, Disabled };
  uint8_t handle = 0;
  State state = State::Missing;
  std::array<double, 4> q_tracker_tool = {1, 0, 0, 0};  // q0 qx qy qz (scalar first), valid only
  std::array<double, 3> p_tool_in_tracker_mm = {0, 0, 0};
  double rms_error_mm = 0;
  uint32_t port_status = 0;   // valid and missing only
  uint32_t frame_number = 0;  // valid and missing only

  bool out_of_volume() const { return (port_status & port_status::kOutOfVolume) != 0; }
  bool partially_out_of_volume() const {
    return (port_status & port_status::kPartiallyOutOfVolume) != 0;
  }
};
const char* to_string(HandleRecord::State state);

struct TrackingReply {
  std::vector<HandleRecord> handles;
  uint16_t system_status = 0;
  // The largest frame number of the handles that carry one (0 if none).
  uint32_t frame_number() const;
};

// TX reply text (CRC already stripped), option 0001 layout. Throws NdiError naming the field.
TrackingReply parse_tx(std::string_view text);
// BX reply bytes (header to trailing CRC, CRCs are checked again). Throws NdiError.
TrackingReply parse_bx(const std::vector<uint8_t>& reply);

// PHSR reply: handles with their 3-hex status.
struct PortHandleInfo {
  uint8_t handle = 0;
  uint16_t status = 0;
};
std::vector<PortHandleInfo> parse_phsr(std::string_view text);

// Two hex digits -> value; throws NdiError.
uint8_t parse_hex_byte(std::string_view text);

// COMM baud code (reference §3.2) for a baud rate; throws NdiError for an unsupported rate.
char comm_baud_code(int baud);
int comm_baud_from_code(char code);  // 0 when unknown

}  // namespace lamina::ndi
