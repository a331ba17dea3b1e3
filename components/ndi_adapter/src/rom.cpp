#include "lamina/ndi_adapter/rom.hpp"

#include <cstring>
#include <fstream>
#include <iterator>

#include "lamina/ndi_adapter/protocol.hpp"

namespace lamina::ndi {

namespace {
constexpr std::size_t kChecksumOffset = 4;
constexpr std::size_t kMainTypeOffset = 15;
constexpr std::size_t kMarkerCountOffset = 28;
constexpr std::size_t kMinMarkersOffset = 32;
constexpr std::size_t kMaxErrorOffset = 36;
constexpr std::size_t kMarkersOffset = 72;
constexpr std::size_t kNormalsOffset = 312;
constexpr std::size_t kManufacturerOffset = 580;
constexpr std::size_t kPartNumberOffset = 592;
constexpr std::size_t kMaxMarkers = 20;

void put_f32(std::vector<uint8_t>& b, std::size_t at, float f) { std::memcpy(&b[at], &f, 4); }
float get_f32(const std::vector<uint8_t>& b, std::size_t at) {
  float f;
  std::memcpy(&f, &b[at], 4);
  return f;
}
uint16_t checksum(const std::vector<uint8_t>& b) {
  uint32_t sum = 0;
  for (std::size_t i = 6; i < kRomSize; ++i) sum += b[i];
  return static_cast<uint16_t>(sum & 0xFFFF);
}
std::string get_text(const std::vector<uint8_t>& b, std::size_t at, std::size_t n) {
  std::string s;
  for (std::size_t i = 0; i < n && b[at + i] != 0; ++i) s.push_back(static_cast<char>(b[at + i]));
  while (!s.empty() && s.back() == ' ') s.pop_back();
  return s;
}
}  // namespace

std::vector<uint8_t> make_rom_image(const ToolDefinition& def) {
  if (def.markers_mm.size() < 3 || def.markers_mm.size() > kMaxMarkers) {
    throw NdiError("tool '" + def.part_number + "' needs 3 to 20 markers, has " +
                   std::to_string(def.markers_mm.size()));
  }
  if (def.part_number.size() > 20 || def.manufacturer.size() > 12)
    throw NdiError("tool part number or manufacturer too long");
  std::vector<uint8_t> b(kRomSize, 0);
  b[0] = 'N';
  b[1] = 'D';
  b[2] = 'I';
  b[kMainTypeOffset] = def.main_type;
  b[24] = 90;  // max marker angle (deg)
  b[kMarkerCountOffset] = static_cast<uint8_t>(def.markers_mm.size());
  b[kMinMarkersOffset] = def.min_markers;
  put_f32(b, kMaxErrorOffset, def.max_error_mm);
  for (std::size_t i = 0; i < def.markers_mm.size(); ++i) {
    for (std::size_t k = 0; k < 3; ++k)
      put_f32(b, kMarkersOffset + 12 * i + 4 * k, def.markers_mm[i][k]);
    put_f32(b, kNormalsOffset + 12 * i + 8, 1.0f);  // markers face +z of the tool
  }
  std::memcpy(&b[kManufacturerOffset], def.manufacturer.data(), def.manufacturer.size());
  std::memcpy(&b[kPartNumberOffset], def.part_number.data(), def.part_number.size());
  const uint16_t sum = checksum(b);
  b[kChecksumOffset] = static_cast<uint8_t>(sum & 0xFF);
  b[kChecksumOffset + 1] = static_cast<uint8_t>(sum >> 8);
  return b;
}

ToolDefinition parse_rom_image(const std::vector<uint8_t>& b) {
  if (b.size() < kRomSize)
    throw NdiError("tool definition has " + std::to_string(b.size()) + " bytes, expected 752");
  if (b[0] != 'N' || b[1] != 'D' || b[2] != 'I')
    throw NdiError("tool definition lacks the 'NDI' magic");
  const uint16_t stored = static_cast<uint16_t>(b[kChecksumOffset] | (b[kChecksumOffset + 1] << 8));
  if (stored != checksum(b)) {
    throw NdiError("tool definition checksum mismatch (stored " + hex4(stored) + ", computed " +
                   hex4(checksum(b)) + ")");
  }
  ToolDefinition d;
  d.main_type = b[kMainTypeOffset];
  const std::size_t n = b[kMarkerCountOffset];
  if (n < 3 || n > kMaxMarkers)
    throw NdiError("tool definition has " + std::to_string(n) + " markers");
  d.min_markers = b[kMinMarkersOffset];
  d.max_error_mm = get_f32(b, kMaxErrorOffset);
  for (std::size_t i = 0; i < n; ++i) {
    d.markers_mm.push_back({get_f32(b, kMarkersOffset + 12 * i),
                            get_f32(b, kMarkersOffset + 12 * i + 4),
                            get_f32(b, kMarkersOffset + 12 * i + 8)});
  }
  d.manufacturer = get_text(b, kManufacturerOffset, 12);
  d.part_number = get_text(b, kPartNumberOffset, 20);
  return d;
}

std::vector<uint8_t> read_rom_file(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  if (!in) throw NdiError("cannot open tool definition '" + path + "'");
  std::vector<uint8_t> bytes((std::istreambuf_iterator<char>(in)),
                             std::istreambuf_iterator<char>());
  if (bytes.empty() || bytes.size() > 1024) {
    throw NdiError("tool definition '" + path + "' has " + std::to_string(bytes.size()) +
                   " bytes (1..1024 allowed)");
  }
  return bytes;
}

bool has_builtin_tool(const std::string& name) {
  return name == "M_B" || name == "M_R" || name == "M_P" || name == "M_RB";
}

ToolDefinition builtin_tool(const std::string& name) {
  ToolDefinition d;
  d.part_number = name;
  d.min_markers = 3;
  // Asymmetric 4-marker geometries with distinct inter-marker distances (unique geometry).
  if (name == "M_B") {
    d.main_type = 1;
    d.markers_mm = {{{0, 0, 0}}, {{0, 28.59f, 41.02f}}, {{0, 0, 88.0f}}, {{0, -44.32f, 40.45f}}};
  } else if (name == "M_R") {
    d.main_type = 1;
    d.markers_mm = {{{0, 0, 0}}, {{0, 50.0f, 0}}, {{0, 0, 75.0f}}, {{0, -25.0f, 110.0f}}};
  } else if (name == "M_P") {
    d.main_type = 2;
    d.markers_mm = {{{0, 0, 0}}, {{0, 0, 50.0f}}, {{0, 25.0f, 100.0f}}, {{0, -25.0f, 135.0f}}};
  } else if (name == "M_RB") {  // on the robot's base (the robot registration's second way)
    d.main_type = 1;
    d.markers_mm = {{{0, 0, 0}}, {{0, 35.0f, 20.0f}}, {{0, -15.0f, 95.0f}}, {{0, 40.0f, 125.0f}}};
  } else {
    throw NdiError("no built-in tool definition '" + name + "' (known: M_B, M_R, M_P, M_RB)");
  }
  return d;
}

std::vector<uint8_t> load_rom(const std::string& spec) {
  const std::string prefix = "builtin:";
  if (spec.compare(0, prefix.size(), prefix) == 0)
    return make_rom_image(builtin_tool(spec.substr(prefix.size())));
  return read_rom_file(spec);
}

}  // namespace lamina::ndi
