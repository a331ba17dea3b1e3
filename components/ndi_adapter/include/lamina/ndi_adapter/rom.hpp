// Tool definition (.rom) images: the 752-byte SROM layout that real NDI tool files share,
// as far as the reference reconstructs it (ndi-protocol.md §9, 0-based offsets):
//   0   "NDI" magic            4  uint16 LE checksum = sum of bytes 6..751 mod 65536
//   15  tool main type (01 reference, 02 pointer)    28 number of markers   32 minimum markers
//   36  float32 max 3D error (mm)                    72 + 12 i  marker i position, 3 float32 (mm)
//   312 + 12 i marker i normal  580 manufacturer (12 chars)  592 part number (20 chars)
// Real ROM files parse with this; built-in definitions for the laminectomy tools (METHOD §4:
// base marker M_B, registration block marker M_R, probe M_P) are written in the same layout,
// with the tool id as part number, so a simulator can tell which tool a loaded ROM describes.
#pragma once

#include <array>
#include <cstdint>
#include <string>
#include <vector>

namespace lamina::ndi {

struct ToolDefinition {
  std::string part_number;  // e.g. "8700339", or the tool id for built-in definitions
  std::string manufacturer = "NDI";
  uint8_t main_type = 1;  // 01 reference, 02 pointer
  uint8_t min_markers = 3;
  float max_error_mm = 0.75f;
  std::vector<std::array<float, 3>> markers_mm;  // marker positions in the tool frame
};

constexpr std::size_t kRomSize = 752;

// Serialises to the 752-byte layout with a valid checksum.
std::vector<uint8_t> make_rom_image(const ToolDefinition& def);
// Parses a ROM image; throws NdiError on a bad magic, size, checksum or marker count.
ToolDefinition parse_rom_image(const std::vector<uint8_t>& image);
std::vector<uint8_t> read_rom_file(const std::string& path);  // throws NdiError

// Built-in definitions: "M_B", "M_R", "M_P" (4 markers each, distinct geometries).
bool has_builtin_tool(const std::string& name);
ToolDefinition builtin_tool(const std::string& name);  // throws NdiError
// "builtin:M_P" -> the built-in image; anything else is read as a file.
std::vector<uint8_t> load_rom(const std::string& spec);

}  // namespace lamina::ndi
