#include "dicom_lengths.hpp"

#include "lamina/volume/volume_io_types.hpp"

#include <cstdint>
#include <cstdio>
#include <fstream>
#include <string>

namespace lamina::volume::detail {

namespace {
constexpr std::uint32_t kUndefinedLength = 0xffffffffu;

std::string tag_text(std::uint16_t group, std::uint16_t element) {
  char b[16];
  std::snprintf(b, sizeof b, "(%04x,%04x)", group, element);
  return b;
}

// VRs whose explicit encoding has 2 reserved bytes and a 32-bit length (PS3.5 7.1.2).
bool long_vr(char a, char b) {
  static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ", "SV", "UC", "UN", "UR", "UT", "UV"};
  for (const char* v : kLong) {
    if (v[0] == a && v[1] == b) return true;
  }
  return false;
}

bool plausible_vr(char a, char b) { return a >= 'A' && a <= 'Z' && b >= 'A' && b <= 'Z'; }

// The value representations of PS3.5 6.2. GDCM asserts (aborts) on others in the meta group.
bool known_vr(char a, char b) {
  static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL", "IS", "LO", "LT",
                                     "OB", "OD", "OF", "OL", "OV", "OW", "PN", "SH", "SL", "SQ", "SS", "ST",
                                     "SV", "TM", "UC", "UI", "UL", "UN", "UR", "US", "UT", "UV"};
  for (const char* v : kVrs) {
    if (v[0] == a && v[1] == b) return true;
  }
  return false;
}

class Reader {
 public:
  explicit Reader(const std::string& file) : in_(file, std::ios::binary) {
    in_.seekg(0, std::ios::end);
    size_ = in_.good() ? static_cast<std::uint64_t>(in_.tellg()) : 0;
  }
  std::uint64_t size() const { return size_; }
  // `n` bytes at `pos`, or false past the end.
  bool bytes(std::uint64_t pos, unsigned char* out, std::size_t n) {
    if (pos + n > size_) return false;
    in_.seekg(static_cast<std::streamoff>(pos));
    return static_cast<bool>(in_.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)));
  }

 private:
  std::ifstream in_;
  std::uint64_t size_ = 0;
};

std::uint16_t u16(const unsigned char* p, bool little) { return little ? p[0] | (p[1] << 8) : (p[0] << 8) | p[1]; }
std::uint32_t u32(const unsigned char* p, bool little) {
  return little ? p[0] | (p[1] << 8) | (p[2] << 16) | (std::uint32_t{p[3]} << 24)
                : (std::uint32_t{p[0]} << 24) | (p[1] << 16) | (p[2] << 8) | p[3];
}
}  // namespace

void check_dicom_element_lengths(const std::string& file) {
  Reader r(file);
  const std::uint64_t size = r.size();
  unsigned char magic[4];
  std::uint64_t pos = 0;
  bool in_meta = false;
  if (r.bytes(128, magic, 4) && std::string(reinterpret_cast<char*>(magic), 4) == "DICM") {
    pos = 132;
    in_meta = true;
  }
  // After the meta group: from its transfer syntax; without a preamble, as GDCM guesses.
  bool explicit_vr = true, little = true;
  bool after_meta_explicit = true, after_meta_little = true;
  if (!in_meta) {
    unsigned char h[6];
    explicit_vr = r.bytes(0, h, 6) && plausible_vr(static_cast<char>(h[4]), static_cast<char>(h[5]));
  }
  bool in_encapsulated_pixels = false;
  unsigned char h[12];
  while (pos + 8 <= size) {
    if (!r.bytes(pos, h, 8)) break;
    const bool meta_here = in_meta && u16(h, true) == 0x0002;
    if (in_meta && !meta_here) {  // the meta group (always explicit little endian) ended
      in_meta = false;
      explicit_vr = after_meta_explicit;
      little = after_meta_little;
    }
    const bool le = meta_here ? true : little;
    const std::uint16_t group = u16(h, le), element = u16(h + 2, le);
    const std::uint64_t at = pos;
    std::uint32_t length = 0;
    if (group == 0xfffe) {  // item and delimiters: tag + 32-bit length, never a VR
      length = u32(h + 4, le);
      pos += 8;
      // Only items and their two delimiters exist in group FFFE, and delimiters are empty
      // (PS3.5 7.5); GDCM read a garbage length after anything else (found by fuzz_volume_dicom).
      if (element != 0xe000 && element != 0xe00d && element != 0xe0dd) {
        throw VolumeError("'" + file + "': corrupt DICOM data: tag " + tag_text(group, element) + " at byte " + std::to_string(at) +
                          " is no item or delimiter");
      }
      if (element != 0xe000 && length != 0) {
        throw VolumeError("'" + file + "': corrupt DICOM data: delimiter " + tag_text(group, element) + " at byte " + std::to_string(at) +
                          " has length " + std::to_string(length) + " (must be 0)");
      }
      if (element == 0xe0dd) in_encapsulated_pixels = false;
      if (element != 0xe000 || length == kUndefinedLength) continue;
      if (length > size - pos) {
        throw VolumeError("'" + file + "': corrupt DICOM item at byte " + std::to_string(at) + ": declares " +
                          std::to_string(length) + " bytes, only " + std::to_string(size - pos) + " are left");
      }
      if (in_encapsulated_pixels) pos += length;  // a compressed fragment: bytes, not elements
      continue;                                   // otherwise walk into the item's elements
    }
    if (meta_here || explicit_vr) {
      const char a = static_cast<char>(h[4]), b = static_cast<char>(h[5]);
      if (!known_vr(a, b)) {
        char vr[8];
        std::snprintf(vr, sizeof vr, "%02x %02x", static_cast<unsigned char>(a), static_cast<unsigned char>(b));
        throw VolumeError("'" + file + "': corrupt DICOM element " + tag_text(group, element) + " at byte " + std::to_string(at) +
                          ": bytes " + vr + " are not a value representation (explicit VR encoding)");
      }
      if (long_vr(a, b)) {
        if (!r.bytes(pos, h, 12)) break;
        length = u32(h + 8, le);
        pos += 12;
      } else {
        length = u16(h + 6, le);
        pos += 8;
      }
    } else {
      length = u32(h + 4, le);
      pos += 8;
    }
    const bool pixel_data = group == 0x7fe0 && element == 0x0010;
    if (length == kUndefinedLength) {  // a sequence or encapsulated pixel data: walk inside
      if (pixel_data) in_encapsulated_pixels = true;
      continue;
    }
    if (length > size - pos) {
      throw VolumeError("'" + file + "': corrupt or truncated DICOM element " + tag_text(group, element) + " at byte " +
                        std::to_string(at) + ": declares " + std::to_string(length) + " bytes, only " +
                        std::to_string(size - pos) + " are left in the file (a series folder must hold only intact DICOM files)");
    }
    if (meta_here && element == 0x0010) {  // transfer syntax UID
      std::string uid(length, '\0');
      r.bytes(pos, reinterpret_cast<unsigned char*>(&uid[0]), length);
      while (!uid.empty() && (uid.back() == '\0' || uid.back() == ' ')) uid.pop_back();
      if (uid == "1.2.840.10008.1.2.1.99") return;  // deflated: the data set is compressed
      after_meta_explicit = uid != "1.2.840.10008.1.2";
      after_meta_little = uid != "1.2.840.10008.1.2.2";
    }
    // No stop at the pixel data: GDCM reads the elements after it too (found: a trailing element
    // declaring 1.4 GB).
    // An explicit SQ with a defined length: walk its items too (their lengths can lie as well).
    const bool sequence = (meta_here || explicit_vr) && h[4] == 'S' && h[5] == 'Q';
    if (!sequence) pos += length;
  }
}

}  // namespace lamina::volume::detail
