#include "dicom_lengths.hpp"

#include "lamina/volume/volume_io_types.hpp"

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <map>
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
  static const char* const kLong[] = {"OB", "OD", "OF", "OL", "OV", "OW", "SQ",
                                      "SV", "UC", "UN", "UR", "UT", "UV"};
  for (const char* v : kLong) {
    if (v[0] == a && v[1] == b) return true;
  }
  return false;
}

// "a\\b\\c" (DS, PS3.5 6.2) into N finite numbers, or nothing.
template <std::size_t N>
std::optional<std::array<double, N>> decimal_strings(const std::string& text) {
  std::array<double, N> out{};
  std::size_t start = 0;
  for (std::size_t i = 0; i < N; ++i) {
    const std::size_t end = i + 1 < N ? text.find('\\', start) : text.size();
    if (end == std::string::npos) return std::nullopt;
    const std::string part = text.substr(start, end - start);
    char* stop = nullptr;
    const double v = std::strtod(part.c_str(), &stop);
    if (stop == part.c_str() || !std::isfinite(v)) return std::nullopt;
    out[i] = v;
    start = end + 1;
  }
  return out;
}

// Unit, orthogonal row and column directions (GDCM's test before it uses an orientation).
bool valid_direction_cosines(const std::array<double, 6>& c) {
  const double row = c[0] * c[0] + c[1] * c[1] + c[2] * c[2];
  const double col = c[3] * c[3] + c[4] * c[4] + c[5] * c[5];
  const double dot = c[0] * c[3] + c[1] * c[4] + c[2] * c[5];
  return std::abs(row - 1) < 1e-3 && std::abs(col - 1) < 1e-3 && std::abs(dot) < 1e-3;
}

bool plausible_vr(char a, char b) { return a >= 'A' && a <= 'Z' && b >= 'A' && b <= 'Z'; }

// The value representations of PS3.5 6.2. GDCM asserts (aborts) on others in the meta group.
bool known_vr(char a, char b) {
  static const char* const kVrs[] = {"AE", "AS", "AT", "CS", "DA", "DS", "DT", "FD", "FL",
                                     "IS", "LO", "LT", "OB", "OD", "OF", "OL", "OV", "OW",
                                     "PN", "SH", "SL", "SQ", "SS", "ST", "SV", "TM", "UC",
                                     "UI", "UL", "UN", "UR", "US", "UT", "UV"};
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
    return static_cast<bool>(
        in_.read(reinterpret_cast<char*>(out), static_cast<std::streamsize>(n)));
  }
  // A text value of `n` bytes at `pos` without its padding (trailing NUL or space, PS3.5 6.2),
  // or nothing past the end.
  std::optional<std::string> text(std::uint64_t pos, std::size_t n) {
    std::string t(n, '\0');
    if (n > 0 && !bytes(pos, reinterpret_cast<unsigned char*>(&t[0]), n)) return std::nullopt;
    while (!t.empty() && (t.back() == '\0' || t.back() == ' ')) t.pop_back();
    return t;
  }

 private:
  std::ifstream in_;
  std::uint64_t size_ = 0;
};

std::uint16_t u16(const unsigned char* p, bool little) {
  return little ? p[0] | (p[1] << 8) : (p[0] << 8) | p[1];
}
std::uint32_t u32(const unsigned char* p, bool little) {
  return little ? p[0] | (p[1] << 8) | (p[2] << 16) | (std::uint32_t{p[3]} << 24)
                : (std::uint32_t{p[0]} << 24) | (p[1] << 16) | (p[2] << 8) | p[3];
}
// A 2-byte unsigned (US) value of `length` bytes at `pos`, or nothing past the end.
std::optional<std::uint16_t> us_at(Reader& r, std::uint64_t pos, std::uint32_t length,
                                   bool little) {
  unsigned char v[2];
  if (length < 2 || !r.bytes(pos, v, 2)) return std::nullopt;
  return u16(v, little);
}

// The top-level Image Pixel module (PS3.3 C.7.6.3) and the Modality LUT's rescale (C.11.1).
struct PixelDescription {
  bool has_pixel_data = false;
  std::optional<std::uint16_t> bits_allocated, bits_stored, representation;
  std::optional<std::string> slope_text, intercept_text;  // DS
};

// GDCM's stored scalar types in their order (gdcm::PixelFormat::ScalarType): ITK compares them.
enum class Scalar { u8, i8, u12, i12, u16, i16, u32, i32, wider };

Scalar stored_scalar(std::uint16_t bits_allocated, std::uint16_t representation) {
  const Scalar u = bits_allocated == 8    ? Scalar::u8
                   : bits_allocated == 12 ? Scalar::u12
                   : bits_allocated == 16 ? Scalar::u16
                                          : Scalar::u32;
  return representation == 1 ? static_cast<Scalar>(static_cast<int>(u) + 1) : u;
}

// The narrowest type GDCM's Rescaler picks for the rescaled range [lo, hi] (integral slope and
// intercept); `wider` for 64-bit floats.
Scalar best_fit(double lo, double hi) {
  if (lo >= 0)
    return hi <= 255            ? Scalar::u8
           : hi <= 65535        ? Scalar::u16
           : hi <= 4294967295.0 ? Scalar::u32
                                : Scalar::wider;
  if (lo >= -128 && hi <= 127) return Scalar::i8;
  if (lo >= -32768 && hi <= 32767) return Scalar::i16;
  if (lo >= -2147483648.0 && hi <= 2147483647.0) return Scalar::i32;
  return Scalar::wider;
}

// How the slice's pixels are stored, checked where ITK's GDCMImageIO would otherwise assert
// (abort): the stored range rescaled by an integral slope and intercept must not fit a type
// narrower than the stored one (found by fuzz_volume_dicom: 7 bits stored in 16, intercept 1).
void check_pixel_description(const std::string& file, const PixelDescription& p) {
  const auto bad = [&file](const std::string& what) {
    throw VolumeError("'" + file + "': unsupported DICOM pixel description: " + what);
  };
  if (!p.bits_allocated || !p.bits_stored || !p.representation) {
    bad(std::string("the image has pixel data but no ") +
        (!p.bits_allocated ? "(0028,0100) Bits Allocated"
         : !p.bits_stored  ? "(0028,0101) Bits Stored"
                           : "(0028,0103) Pixel Representation") +
        " (a required element of the Image Pixel module)");
  }
  if (*p.bits_stored == 0 || *p.bits_stored > *p.bits_allocated) {
    bad("(0028,0101) Bits Stored " + std::to_string(*p.bits_stored) + " with Bits Allocated " +
        std::to_string(*p.bits_allocated) + " (must be 1 to Bits Allocated)");
  }
  double rescale[2] = {1, 0};  // slope, intercept
  const std::optional<std::string>* texts[2] = {&p.slope_text, &p.intercept_text};
  const char* names[2] = {"(0028,1053) Rescale Slope", "(0028,1052) Rescale Intercept"};
  for (int i = 0; i < 2; ++i) {
    if (!*texts[i]) continue;
    const std::string& t = **texts[i];
    const auto v = decimal_strings<1>(t.substr(0, t.find('\\')));
    // A CT rescale is slope 1 and intercept about -1024 (Hounsfield units); far beyond that
    // GDCM's integer casts overflow.
    if (!v || std::abs((*v)[0]) > (i == 0 ? 1e6 : 1e9) || (i == 0 && (*v)[0] == 0)) {
      bad(std::string(names[i]) + " '" + t + "' (must be a number" +
          (i == 0 ? ", not 0, of magnitude up to 1e6)" : " of magnitude up to 1e9)"));
    }
    rescale[i] = (*v)[0];
  }
  const double slope = rescale[0], intercept = rescale[1];
  if ((slope == 1 && intercept == 0) || slope != std::trunc(slope) ||
      intercept != std::trunc(intercept))
    return;  // no rescale, or to floats
  const int bits = *p.bits_stored;
  const double stored_lo = *p.representation == 1 ? -std::ldexp(1.0, bits - 1) : 0;
  const double stored_hi =
      *p.representation == 1 ? std::ldexp(1.0, bits - 1) - 1 : std::ldexp(1.0, bits) - 1;
  const double a = slope * stored_lo + intercept, b = slope * stored_hi + intercept;
  const Scalar stored = stored_scalar(*p.bits_allocated, *p.representation);
  if (best_fit(std::min(a, b), std::max(a, b)) < stored) {
    char what[160];
    std::snprintf(what, sizeof what,
                  "Rescale Slope %g and Intercept %g map the %d stored bits onto [%.0f, %.0f]",
                  slope, intercept, bits, std::min(a, b), std::max(a, b));
    bad(std::string(what) + ", a narrower type than the " + std::to_string(*p.bits_allocated) +
        "-bit pixels stored (ITK's DICOM reader aborts on that)");
  }
}
}  // namespace

DicomSliceFacts check_dicom_element_lengths(const std::string& file) {
  DicomSliceFacts facts;
  facts.file = file;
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
    // Without the preamble GDCM still reads a leading group 0002 as file meta information
    // (explicit VR little endian, PS3.10 7.1), and asserts (aborts) when it is not (found by
    // fuzz_volume_dicom): walk it as such.
    if (r.bytes(0, h, 2) && u16(h, true) == 0x0002) {
      in_meta = true;
    } else {
      explicit_vr =
          r.bytes(0, h, 6) && plausible_vr(static_cast<char>(h[4]), static_cast<char>(h[5]));
    }
  }
  bool in_encapsulated_pixels = false;
  PixelDescription pixels;
  std::optional<std::uint32_t> last_top_level_tag;
  // Open sequences and items: where each ends (kOpenEnded: at its delimiter), so that the facts
  // come from the top-level data set only (a referenced-series item also has a series UID).
  constexpr std::uint64_t kOpenEnded = ~std::uint64_t{0};
  std::vector<std::uint64_t> open_ends;
  unsigned char h[12];
  while (pos + 8 <= size) {
    while (!open_ends.empty() && open_ends.back() != kOpenEnded && pos >= open_ends.back())
      open_ends.pop_back();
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
    if (open_ends.empty() && !in_encapsulated_pixels && group != 0xfffe) {
      // PS3.5 7.1: ascending tags, each at most once. GDCM keeps the first of two equal tags,
      // this walk the last, so a duplicate position made the two disagree on the slice order
      // and GDCM fell back to instance numbers, where it crashed (found by fuzz_volume_dicom).
      const std::uint32_t tag = (std::uint32_t{group} << 16) | element;
      if (last_top_level_tag && tag <= *last_top_level_tag) {
        throw VolumeError("'" + file + "': corrupt DICOM data set: element " +
                          tag_text(group, element) + " at byte " + std::to_string(at) +
                          " follows " +
                          tag_text(static_cast<std::uint16_t>(*last_top_level_tag >> 16),
                                   static_cast<std::uint16_t>(*last_top_level_tag)) +
                          " (elements must be in ascending tag order, each at most once)");
      }
      last_top_level_tag = tag;
    }
    std::uint32_t length = 0;
    if (in_encapsulated_pixels && group != 0xfffe) {
      // PS3.5 A.4: encapsulated pixel data is a sequence of items closed by a delimiter; GDCM
      // asserts (aborts) on anything else there (found by fuzz_volume_dicom).
      throw VolumeError("'" + file + "': corrupt DICOM pixel data: tag " +
                        tag_text(group, element) + " at byte " + std::to_string(at) +
                        " inside encapsulated (undefined-length) pixel data, where only items and "
                        "their delimiter belong");
    }
    if (group == 0xfffe) {  // item and delimiters: tag + 32-bit length, never a VR
      length = u32(h + 4, le);
      pos += 8;
      // Only items and their two delimiters exist in group FFFE, and delimiters are empty
      // (PS3.5 7.5); GDCM read a garbage length after anything else (found by fuzz_volume_dicom).
      if (element != 0xe000 && element != 0xe00d && element != 0xe0dd) {
        throw VolumeError("'" + file + "': corrupt DICOM data: tag " + tag_text(group, element) +
                          " at byte " + std::to_string(at) + " is no item or delimiter");
      }
      if (element != 0xe000 && length != 0) {
        throw VolumeError("'" + file + "': corrupt DICOM data: delimiter " +
                          tag_text(group, element) + " at byte " + std::to_string(at) +
                          " has length " + std::to_string(length) + " (must be 0)");
      }
      if (element == 0xe0dd && in_encapsulated_pixels) {  // the end of the pixel data's fragments
        in_encapsulated_pixels = false;
        continue;
      }
      if (element != 0xe000) {  // a delimiter closes the innermost open-ended item or sequence
        if (!open_ends.empty() && open_ends.back() == kOpenEnded) open_ends.pop_back();
        continue;
      }
      if (length == kUndefinedLength) {
        if (!in_encapsulated_pixels) open_ends.push_back(kOpenEnded);
        continue;
      }
      if (length > size - pos) {
        throw VolumeError("'" + file + "': corrupt DICOM item at byte " + std::to_string(at) +
                          ": declares " + std::to_string(length) + " bytes, only " +
                          std::to_string(size - pos) + " are left");
      }
      if (in_encapsulated_pixels) {
        pos += length;  // a compressed fragment: bytes, not elements
      } else {
        open_ends.push_back(pos + length);  // walk into the item's elements
      }
      continue;
    }
    if (meta_here || explicit_vr) {
      const char a = static_cast<char>(h[4]), b = static_cast<char>(h[5]);
      if (!known_vr(a, b)) {
        char vr[8];
        std::snprintf(vr, sizeof vr, "%02x %02x", static_cast<unsigned char>(a),
                      static_cast<unsigned char>(b));
        throw VolumeError("'" + file + "': corrupt DICOM element " + tag_text(group, element) +
                          " at byte " + std::to_string(at) + ": bytes " + vr +
                          " are not a value representation (explicit VR encoding)");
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
    if (!meta_here && pixel_data && open_ends.empty()) pixels.has_pixel_data = true;
    if (length == kUndefinedLength) {  // a sequence or encapsulated pixel data: walk inside
      if (pixel_data) {
        in_encapsulated_pixels = true;
      } else {
        open_ends.push_back(kOpenEnded);
      }
      continue;
    }
    if (length > size - pos) {
      throw VolumeError(
          "'" + file + "': corrupt or truncated DICOM element " + tag_text(group, element) +
          " at byte " + std::to_string(at) + ": declares " + std::to_string(length) +
          " bytes, only " + std::to_string(size - pos) +
          " are left in the file (a series folder must hold only intact DICOM files)");
    }
    if (meta_here && element == 0x0000 && length == 4) {  // the meta group's length
      unsigned char v[4];
      if (!r.bytes(pos, v, 4)) break;
      const std::uint32_t meta_length = u32(v, true);
      // GDCM reads the meta group to the length it declares and asserts (aborts) when the file
      // ends first (found by fuzz_volume_dicom).
      if (meta_length > size - (pos + 4)) {
        throw VolumeError(
            "'" + file +
            "': corrupt or truncated DICOM file meta information: group 0002 declares " +
            std::to_string(meta_length) + " bytes at byte " + std::to_string(at) + ", only " +
            std::to_string(size - (pos + 4)) + " are left in the file");
      }
    }
    if (!meta_here && group == 0x0028 && element == 0x0002 && length >= 2) {  // samples per pixel
      const auto read = us_at(r, pos, length, le);
      if (!read) break;
      const std::uint16_t spp = *read;
      // PS3.3 C.7.6.3: 1, 3 or 4; GDCM asserts (aborts) on anything else (found by
      // fuzz_volume_dicom).
      if (spp != 1 && spp != 3 && spp != 4) {
        throw VolumeError("'" + file +
                          "': corrupt DICOM element (0028,0002) Samples per Pixel at byte " +
                          std::to_string(at) + ": " + std::to_string(spp) +
                          " (must be 1, 3 or 4; a CT volume has 1)");
      }
    }
    if (!meta_here && group == 0x0028 && (element == 0x0100 || element == 0x0103) && length >= 2) {
      const auto read = us_at(r, pos, length, le);
      if (!read) break;
      const std::uint16_t value = *read;
      // GDCM asserts (aborts) in PixelFormat::GetScalarType on a signed 1-bit pixel and on its
      // private float codes 2-4 with another width (found by fuzz_volume_dicom). PS3.3 C.7.6.3:
      // Pixel Representation is 0 (unsigned) or 1 (two's complement). Of the integer widths
      // GDCM reads, 64 bits is left out: GDCM's pixel range throws a bare C string past
      // 32 stored bits. A CT volume has 16.
      if (element == 0x0100 && value != 8 && value != 12 && value != 16 && value != 32) {
        throw VolumeError("'" + file +
                          "': unsupported DICOM element (0028,0100) Bits Allocated at byte " +
                          std::to_string(at) + ": " + std::to_string(value) +
                          " (must be 8, 12, 16 or 32; a CT volume has 16)");
      }
      if (element == 0x0103 && value > 1) {
        throw VolumeError("'" + file +
                          "': corrupt DICOM element (0028,0103) Pixel Representation at byte " +
                          std::to_string(at) + ": " + std::to_string(value) +
                          " (must be 0, unsigned, or 1, two's complement)");
      }
    }
    if (!meta_here && open_ends.empty() && group == 0x0028 &&
        length <= 64) {  // the pixel description
      if (element == 0x0100 || element == 0x0101 || element == 0x0103) {
        if (const auto value = us_at(r, pos, length, le)) {
          (element == 0x0100   ? pixels.bits_allocated
           : element == 0x0101 ? pixels.bits_stored
                               : pixels.representation) = *value;
        }
      } else if (element == 0x1052 || element == 0x1053) {
        (element == 0x1052 ? pixels.intercept_text : pixels.slope_text) =
            r.text(pos, length).value_or("");
      }
    }
    if (!meta_here && group == 0x0008 &&
        element == 0x0010) {  // ACR-NEMA recognition code (retired)
      const auto read = r.text(pos, std::min<std::uint32_t>(length, 16));
      if (!read) break;
      const std::string& code = *read;
      // GDCM asserts (aborts) unless it names one of the formats it knows (found by
      // fuzz_volume_dicom).
      if (code.rfind("ACR-NEMA", 0) != 0 && code.rfind("ACRNEMA", 0) != 0 &&
          code.rfind("MIPS 2.0", 0) != 0) {
        throw VolumeError("'" + file +
                          "': corrupt DICOM element (0008,0010) Recognition Code at byte " +
                          std::to_string(at) + ": not ACR-NEMA");
      }
    }
    if (meta_here && element == 0x0010) {  // transfer syntax UID
      const std::string uid = r.text(pos, length).value_or("");
      if (uid == "1.2.840.10008.1.2.1.99") return facts;  // deflated: the data set is compressed
      after_meta_explicit = uid != "1.2.840.10008.1.2";
      after_meta_little = uid != "1.2.840.10008.1.2.2";
    }
    // No stop at the pixel data: GDCM reads the elements after it too (found: a trailing element
    // declaring 1.4 GB).
    // An explicit SQ with a defined length: walk its items too (their lengths can lie as well).
    if (!meta_here && open_ends.empty() && group == 0x0020 &&
        (element == 0x000e || element == 0x0032 || element == 0x0037) && length <= 1024) {
      const auto read = r.text(pos, length);
      if (!read) break;
      const std::string& text = *read;
      if (element == 0x000e) {
        facts.series_uid = text;
      } else if (element == 0x0032) {
        facts.position = decimal_strings<3>(text);
      } else {
        facts.orientation = decimal_strings<6>(text);
      }
    }
    const bool sequence = (meta_here || explicit_vr) && h[4] == 'S' && h[5] == 'Q';
    if (sequence) {
      open_ends.push_back(pos + length);
    } else {
      pos += length;
    }
  }
  // GDCM asserts (aborts) when the file ends inside the meta group or inside an element's
  // header (found by fuzz_volume_dicom).
  if (in_meta) {
    throw VolumeError("'" + file +
                      "': truncated DICOM file: it ends inside its file meta information (group "
                      "0002), before any data set");
  }
  if (pos == 0 && size < 8) {
    throw VolumeError("'" + file + "': not a DICOM file (" + std::to_string(size) +
                      " bytes: no preamble and no complete element)");
  }
  if (pos < size) {
    throw VolumeError("'" + file + "': truncated DICOM file: the last " +
                      std::to_string(size - pos) + " byte(s) at byte " + std::to_string(pos) +
                      " are no complete element");
  }
  if (in_encapsulated_pixels) {
    throw VolumeError("'" + file +
                      "': truncated DICOM file: the encapsulated pixel data has no sequence "
                      "delimiter before the end of the file");
  }
  if (pixels.has_pixel_data) check_pixel_description(file, pixels);
  return facts;
}

void check_dicom_slice_positions(const std::string& folder,
                                 const std::vector<DicomSliceFacts>& slices) {
  // By series UID: GDCM's groups (the UID refined by series details) lie within these, so a
  // group GDCM would find without distinct positions is found here too.
  std::map<std::string, std::vector<const DicomSliceFacts*>> series;
  for (const auto& s : slices) series[s.series_uid].push_back(&s);
  for (const auto& [key, files] : series) {
    if (files.size() < 2) continue;
    // The slice normal from the orientation, as GDCM computes it (its default for a missing or
    // invalid orientation: the axial one).
    std::array<double, 6> c = {1, 0, 0, 0, 1, 0};
    if (files.front()->orientation && valid_direction_cosines(*files.front()->orientation))
      c = *files.front()->orientation;
    const double normal[3] = {c[1] * c[5] - c[2] * c[4], c[2] * c[3] - c[0] * c[5],
                              c[0] * c[4] - c[1] * c[3]};
    std::map<double, const DicomSliceFacts*> by_distance;
    for (const DicomSliceFacts* f : files) {
      if (!f->position) {
        throw VolumeError("'" + folder + "': DICOM slice '" + f->file +
                          "' has no readable Image Position (Patient) (0020,0032); each slice of a "
                          "series of several files needs one");
      }
      double distance = 0;
      for (int i = 0; i < 3; ++i)
        distance += normal[i] * (*f->position)[static_cast<std::size_t>(i)];
      const auto [it, inserted] = by_distance.emplace(distance, f);
      if (!inserted) {
        throw VolumeError("'" + folder + "': DICOM slices '" + it->second->file + "' and '" +
                          f->file + "' lie at the same position along the slice normal (" +
                          std::to_string(distance) + " mm); a volume needs one slice per position");
      }
    }
  }
}

}  // namespace lamina::volume::detail
