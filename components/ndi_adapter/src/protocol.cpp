#include "lamina/ndi_adapter/protocol.hpp"

#include <algorithm>
#include <cstring>
#include <map>

namespace lamina::ndi {

namespace {

constexpr uint8_t kBinaryStart0 = 0xC4;  // 0xA5C4 little-endian
constexpr uint8_t kBinaryStart1 = 0xA5;

bool is_hex(char c) {
  return (c >= '0' && c <= '9') || (c >= 'A' && c <= 'F') || (c >= 'a' && c <= 'f');
}

int hex_value(char c) {
  if (c >= '0' && c <= '9') return c - '0';
  if (c >= 'A' && c <= 'F') return c - 'A' + 10;
  if (c >= 'a' && c <= 'f') return c - 'a' + 10;
  return -1;
}

uint32_t parse_hex(std::string_view text, const char* field) {
  if (text.empty() || text.size() > 8) throw NdiError(std::string("bad hex field ") + field);
  uint32_t v = 0;
  for (char c : text) {
    const int d = hex_value(c);
    if (d < 0)
      throw NdiError(std::string("bad hex digit in ") + field + ": '" + std::string(text) + "'");
    v = (v << 4) | static_cast<uint32_t>(d);
  }
  return v;
}

// "+12345" style fixed-width signed decimal.
double parse_signed(std::string_view text, double scale, const char* field) {
  if (text.size() < 2 || (text[0] != '+' && text[0] != '-')) {
    throw NdiError(std::string("bad signed field ") + field + ": '" + std::string(text) + "'");
  }
  long v = 0;
  for (std::size_t i = 1; i < text.size(); ++i) {
    if (text[i] < '0' || text[i] > '9') {
      throw NdiError(std::string("bad digit in ") + field + ": '" + std::string(text) + "'");
    }
    v = v * 10 + (text[i] - '0');
  }
  return (text[0] == '-' ? -v : v) * scale;
}

uint16_t get_u16(const uint8_t* p) { return static_cast<uint16_t>(p[0] | (p[1] << 8)); }
uint32_t get_u32(const uint8_t* p) {
  return static_cast<uint32_t>(p[0]) | (static_cast<uint32_t>(p[1]) << 8) |
         (static_cast<uint32_t>(p[2]) << 16) | (static_cast<uint32_t>(p[3]) << 24);
}
float get_f32(const uint8_t* p) {
  const uint32_t u = get_u32(p);
  float f;
  std::memcpy(&f, &u, sizeof f);
  return f;
}

}  // namespace

uint16_t crc16(const uint8_t* data, std::size_t size, uint16_t crc) {
  for (std::size_t i = 0; i < size; ++i) {
    crc ^= data[i];
    for (int b = 0; b < 8; ++b)
      crc =
          (crc & 1) ? static_cast<uint16_t>((crc >> 1) ^ 0xA001) : static_cast<uint16_t>(crc >> 1);
  }
  return crc;
}

uint16_t crc16(std::string_view bytes) {
  return crc16(reinterpret_cast<const uint8_t*>(bytes.data()), bytes.size());
}

std::string hex4(uint16_t value) {
  static const char* digits = "0123456789ABCDEF";
  std::string s(4, '0');
  for (int i = 3; i >= 0; --i) {
    s[static_cast<std::size_t>(i)] = digits[value & 0xF];
    value >>= 4;
  }
  return s;
}

std::string frame_command(std::string_view name, std::string_view params) {
  std::string body;
  body.reserve(name.size() + params.size() + 6);
  body.append(name).append(":").append(params);
  return body + hex4(crc16(body)) + "\r";
}

std::string error_message(int code) {
  static const std::map<int, const char*> messages = {
      {0x01, "invalid command"},
      {0x02, "command too long"},
      {0x03, "command too short"},
      {0x04, "bad CRC in command"},
      {0x05, "timeout on command execution"},
      {0x06, "new COMM parameters failed"},
      {0x07, "incorrect number of parameters"},
      {0x08, "invalid port handle"},
      {0x09, "invalid tracking priority mode (must be S, D or B)"},
      {0x0A, "invalid LED"},
      {0x0B, "invalid LED state"},
      {0x0C, "command invalid in current mode"},
      {0x0D, "no tool on the selected port handle"},
      {0x0E, "port handle not initialized"},
      {0x0F, "port handle not enabled"},
      {0x10, "system not initialized"},
      {0x11, "unable to stop tracking"},
      {0x12, "unable to start tracking"},
      {0x13, "unable to initialize tool-in-port (PINIT failed)"},
      {0x14, "invalid characterization parameters"},
      {0x15, "unable to initialize the system"},
      {0x23, "parameter out of range"},
      {0x28, "too many tools enabled"},
      {0x2B, "port handle not allocated"},
      {0x2C, "port handle has become unoccupied"},
      {0x2D, "all port handles allocated"},
      {0x30, "port already has a handle"},
      {0x34, "user parameter does not exist"},
      {0x39, "permission denied (monitor connection)"},
      {0x41, "tool definition file error (CRC or format)"},
  };
  const auto it = messages.find(code);
  const std::string hex = hex4(static_cast<uint16_t>(code)).substr(2);
  return "ERROR" + hex + ": " + (it != messages.end() ? it->second : "unknown error code");
}

std::string warning_message(int code) {
  static const std::map<int, const char*> messages = {
      {0x01, "possible hardware fault"},
      {0x02, "tool violates unique-geometry constraints"},
      {0x03, "tool incompatible with other loaded tools"},
      {0x04, "tool incompatible with other loaded tools and violates design constraints"},
      {0x05, "tool specifies no marker wavelength"},
  };
  const auto it = messages.find(code);
  const std::string hex = hex4(static_cast<uint16_t>(code)).substr(2);
  return "WARNING" + hex + ": " + (it != messages.end() ? it->second : "unknown warning");
}

const char* to_string(ReplyFrame::Kind kind) {
  switch (kind) {
    case ReplyFrame::Kind::Okay:
      return "OKAY";
    case ReplyFrame::Kind::Reset:
      return "RESET";
    case ReplyFrame::Kind::Error:
      return "ERROR";
    case ReplyFrame::Kind::Warning:
      return "WARNING";
    case ReplyFrame::Kind::Data:
      return "data";
    case ReplyFrame::Kind::Binary:
      return "binary";
  }
  return "?";
}

const char* to_string(HandleRecord::State state) {
  switch (state) {
    case HandleRecord::State::Valid:
      return "valid";
    case HandleRecord::State::Missing:
      return "missing";
    case HandleRecord::State::Disabled:
      return "disabled";
  }
  return "?";
}

// ---------------------------------------------------------------------------------------------
// Reply framing

void ReplyExtractor::append(const uint8_t* data, std::size_t size, int64_t mono_ns) {
  buffer_.insert(buffer_.end(), data, data + size);
  if (size > 0) last_mono_ns_ = mono_ns;
}

void ReplyExtractor::discard(std::size_t n) {
  n = std::min(n, buffer_.size());
  buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(n));
}

std::optional<ReplyFrame> ReplyExtractor::next() {
  for (;;) {
    if (buffer_.empty()) return std::nullopt;
    const std::size_t size = buffer_.size();
    // Earliest CR (end of an ASCII reply) and earliest plausible binary header before it.
    const auto cr_it = std::find(buffer_.begin(), buffer_.end(), static_cast<uint8_t>('\r'));
    const std::size_t cr =
        cr_it == buffer_.end() ? size : static_cast<std::size_t>(cr_it - buffer_.begin());
    std::size_t bin = size;
    bool bin_incomplete_header = false;
    for (std::size_t i = 0; i + 1 < size && i < cr; ++i) {
      if (buffer_[i] != kBinaryStart0 || buffer_[i + 1] != kBinaryStart1) continue;
      if (i + 6 > size) {
        bin_incomplete_header = true;
        bin = i;
        break;
      }
      if (crc16(&buffer_[i], 4) == get_u16(&buffer_[i + 4])) {
        bin = i;
        break;
      }
    }
    if (bin < size) {
      if (bin_incomplete_header) {
        if (cr < size) {
          // A CR arrived after a lone C4 A5 that cannot be a header yet: treat as ASCII below.
        } else {
          return std::nullopt;
        }
      } else {
        const std::size_t body = get_u16(&buffer_[bin + 2]);
        const std::size_t total = body + 8;
        if (bin + total > size) return std::nullopt;  // wait for the rest
        const uint16_t want = get_u16(&buffer_[bin + 6 + body]);
        if (crc16(&buffer_[bin + 6], body) != want) {
          ++crc_errors_;
          discarded_bytes_ += bin + total;
          discard(bin + total);
          continue;
        }
        discarded_bytes_ += bin;
        ReplyFrame f;
        f.kind = ReplyFrame::Kind::Binary;
        f.binary.assign(buffer_.begin() + static_cast<std::ptrdiff_t>(bin),
                        buffer_.begin() + static_cast<std::ptrdiff_t>(bin + total));
        f.last_byte_mono_ns = last_mono_ns_;
        discard(bin + total);
        return f;
      }
    }
    if (cr == size) {
      if (size > kMaxAsciiReply) {
        discarded_bytes_ += size;
        buffer_.clear();
      }
      return std::nullopt;
    }
    // ASCII line [0, cr): find the earliest start s whose text matches the 4 hex CRC digits
    // before the CR, so that garbage in front of a good reply is skipped.
    std::optional<std::size_t> start;
    if (cr >= 4 && is_hex(static_cast<char>(buffer_[cr - 4])) &&
        is_hex(static_cast<char>(buffer_[cr - 3])) && is_hex(static_cast<char>(buffer_[cr - 2])) &&
        is_hex(static_cast<char>(buffer_[cr - 1]))) {
      const std::string crc_text(buffer_.begin() + static_cast<std::ptrdiff_t>(cr - 4),
                                 buffer_.begin() + static_cast<std::ptrdiff_t>(cr));
      const uint16_t want = static_cast<uint16_t>(parse_hex(crc_text, "reply CRC"));
      // Running CRC from each start: O(n^2) on a line of at most a few hundred bytes.
      for (std::size_t s = 0; s + 4 < cr; ++s) {  // a reply has at least one character
        if (crc16(&buffer_[s], cr - 4 - s) == want) {
          start = s;
          break;
        }
      }
    }
    if (!start) {
      ++crc_errors_;
      discarded_bytes_ += cr + 1;
      discard(cr + 1);
      continue;
    }
    discarded_bytes_ += *start;
    ReplyFrame f;
    f.text.assign(buffer_.begin() + static_cast<std::ptrdiff_t>(*start),
                  buffer_.begin() + static_cast<std::ptrdiff_t>(cr - 4));
    f.last_byte_mono_ns = last_mono_ns_;
    discard(cr + 1);
    if (f.text == "OKAY") {
      f.kind = ReplyFrame::Kind::Okay;
    } else if (f.text == "RESET") {
      f.kind = ReplyFrame::Kind::Reset;
    } else if (f.text.size() == 7 && f.text.compare(0, 5, "ERROR") == 0 && is_hex(f.text[5]) &&
               is_hex(f.text[6])) {
      f.kind = ReplyFrame::Kind::Error;
      f.code = static_cast<int>(parse_hex(std::string_view(f.text).substr(5), "error code"));
    } else if (f.text.compare(0, 7, "WARNING") == 0) {
      f.kind = ReplyFrame::Kind::Warning;
      f.code = f.text.size() == 9
                   ? static_cast<int>(parse_hex(std::string_view(f.text).substr(7), "warning code"))
                   : 0;
    } else {
      f.kind = ReplyFrame::Kind::Data;
    }
    return f;
  }
}

// ---------------------------------------------------------------------------------------------
// Tracking replies

uint32_t TrackingReply::frame_number() const {
  uint32_t f = 0;
  for (const auto& h : handles) {
    if (h.state != HandleRecord::State::Disabled) f = std::max(f, h.frame_number);
  }
  return f;
}

uint8_t parse_hex_byte(std::string_view text) {
  if (text.size() != 2) throw NdiError("expected two hex digits, got '" + std::string(text) + "'");
  return static_cast<uint8_t>(parse_hex(text, "handle"));
}

TrackingReply parse_tx(std::string_view text) {
  TrackingReply reply;
  if (text.size() < 2 + 4)
    throw NdiError("TX reply too short (" + std::to_string(text.size()) + " characters)");
  const uint32_t count = parse_hex(text.substr(0, 2), "TX handle count");
  std::size_t pos = 2;
  for (uint32_t i = 0; i < count; ++i) {
    const std::size_t lf = text.find('\n', pos);
    if (lf == std::string_view::npos) {
      throw NdiError("TX reply: record " + std::to_string(i + 1) + " of " + std::to_string(count) +
                     " has no LF");
    }
    const std::string_view rec = text.substr(pos, lf - pos);
    pos = lf + 1;
    if (rec.size() < 2) throw NdiError("TX reply: empty handle record");
    HandleRecord h;
    h.handle = parse_hex_byte(rec.substr(0, 2));
    const std::string_view rest = rec.substr(2);
    if (rest.compare(0, 7, "MISSING") == 0) {
      if (rest.size() != 7 + 16)
        throw NdiError("TX reply: MISSING record of handle " + std::string(rec.substr(0, 2)) +
                       " has wrong length");
      h.state = HandleRecord::State::Missing;
      h.port_status = parse_hex(rest.substr(7, 8), "port status");
      h.frame_number = parse_hex(rest.substr(15, 8), "frame number");
    } else if (rest.compare(0, 8, "DISABLED") == 0) {
      // Disputed layout (reference §6.2): port status and frame may follow; consume to LF.
      h.state = HandleRecord::State::Disabled;
      if (rest.size() == 8 + 16) {
        h.port_status = parse_hex(rest.substr(8, 8), "port status");
        h.frame_number = parse_hex(rest.substr(16, 8), "frame number");
      }
    } else if (rest.compare(0, 10, "UNOCCUPIED") == 0) {
      h.state = HandleRecord::State::Disabled;
    } else {
      if (rest.size() != 51 + 16) {
        throw NdiError("TX reply: transform record of handle " + std::string(rec.substr(0, 2)) +
                       " has " + std::to_string(rest.size()) + " characters, expected 67");
      }
      h.state = HandleRecord::State::Valid;
      for (int k = 0; k < 4; ++k)
        h.q_tracker_tool[k] = parse_signed(rest.substr(6 * k, 6), 1e-4, "quaternion");
      for (int k = 0; k < 3; ++k)
        h.p_tool_in_tracker_mm[k] = parse_signed(rest.substr(24 + 7 * k, 7), 1e-2, "position");
      h.rms_error_mm = parse_signed(rest.substr(45, 6), 1e-4, "RMS error");
      h.port_status = parse_hex(rest.substr(51, 8), "port status");
      h.frame_number = parse_hex(rest.substr(59, 8), "frame number");
    }
    reply.handles.push_back(h);
  }
  if (text.size() - pos != 4) {
    throw NdiError("TX reply: expected 4 hex digits of system status after the records, got " +
                   std::to_string(text.size() - pos) + " characters");
  }
  reply.system_status = static_cast<uint16_t>(parse_hex(text.substr(pos, 4), "system status"));
  return reply;
}

TrackingReply parse_bx(const std::vector<uint8_t>& b) {
  if (b.size() < 8 || b[0] != kBinaryStart0 || b[1] != kBinaryStart1)
    throw NdiError("BX reply: no C4 A5 start sequence");
  if (crc16(b.data(), 4) != get_u16(&b[4])) throw NdiError("BX reply: header CRC mismatch");
  const std::size_t body = get_u16(&b[2]);
  if (b.size() != body + 8) {
    throw NdiError("BX reply: length field says " + std::to_string(body) +
                   " body bytes, reply has " +
                   std::to_string(b.size() - std::min<std::size_t>(b.size(), 8)));
  }
  if (crc16(&b[6], body) != get_u16(&b[6 + body])) throw NdiError("BX reply: body CRC mismatch");
  const uint8_t* p = &b[6];
  const uint8_t* end = p + body;
  auto need = [&](std::size_t n, const char* what) {
    if (static_cast<std::size_t>(end - p) < n)
      throw NdiError(std::string("BX reply truncated in ") + what);
  };
  TrackingReply reply;
  need(1, "handle count");
  const uint8_t count = *p++;
  for (uint8_t i = 0; i < count; ++i) {
    need(2, "handle header");
    HandleRecord h;
    h.handle = p[0];
    const uint8_t status = p[1];
    p += 2;
    if (status == 0x01) {
      need(32 + 8, "transform");
      h.state = HandleRecord::State::Valid;
      for (int k = 0; k < 4; ++k) h.q_tracker_tool[k] = get_f32(p + 4 * k);
      for (int k = 0; k < 3; ++k) h.p_tool_in_tracker_mm[k] = get_f32(p + 16 + 4 * k);
      h.rms_error_mm = get_f32(p + 28);
      p += 32;
    } else if (status == 0x02) {
      h.state = HandleRecord::State::Missing;
      need(8, "missing handle status");
    } else if (status == 0x04) {
      h.state = HandleRecord::State::Disabled;
      reply.handles.push_back(h);
      continue;
    } else {
      throw NdiError("BX reply: unknown handle status 0x" + hex4(status).substr(2) +
                     " for handle " + std::to_string(h.handle));
    }
    h.port_status = get_u32(p);
    h.frame_number = get_u32(p + 4);
    p += 8;
    reply.handles.push_back(h);
  }
  need(2, "system status");
  reply.system_status = get_u16(p);
  p += 2;
  if (p != end)
    throw NdiError("BX reply: " + std::to_string(end - p) +
                   " unexpected bytes after system status");
  return reply;
}

std::vector<PortHandleInfo> parse_phsr(std::string_view text) {
  if (text.size() < 2) throw NdiError("PHSR reply too short");
  const uint32_t n = parse_hex(text.substr(0, 2), "PHSR count");
  if (text.size() != 2 + 5 * n) {
    throw NdiError("PHSR reply: " + std::to_string(n) + " handles need " +
                   std::to_string(2 + 5 * n) + " characters, got " + std::to_string(text.size()));
  }
  std::vector<PortHandleInfo> out;
  for (uint32_t i = 0; i < n; ++i) {
    PortHandleInfo info;
    info.handle = parse_hex_byte(text.substr(2 + 5 * i, 2));
    info.status = static_cast<uint16_t>(parse_hex(text.substr(4 + 5 * i, 3), "PHSR status"));
    out.push_back(info);
  }
  return out;
}

char comm_baud_code(int baud) {
  switch (baud) {
    case 9600:
      return '0';
    case 14400:
      return '1';
    case 19200:
      return '2';
    case 38400:
      return '3';
    case 57600:
      return '4';
    case 115200:
      return '5';
    case 921600:
      return '6';
    case 1228739:
      return '7';
    case 230400:
      return 'A';
    default:
      throw NdiError("baud " + std::to_string(baud) +
                     " is not a COMM rate (9600, 14400, 19200, 38400, 57600, 115200, 230400, "
                     "921600, 1228739)");
  }
}

int comm_baud_from_code(char code) {
  switch (code) {
    case '0':
      return 9600;
    case '1':
      return 14400;
    case '2':
      return 19200;
    case '3':
      return 38400;
    case '4':
      return 57600;
    case '5':
      return 115200;
    case '6':
      return 921600;
    case '7':
      return 1228739;
    case 'A':
    case 'a':
      return 230400;
    default:
      return 0;
  }
}

}  // namespace lamina::ndi
