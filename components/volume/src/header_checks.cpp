// The ITK-free checks of volume headers (header_checks.hpp); zlib for .nii.gz.
#include "header_checks.hpp"

#include <zlib.h>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <sstream>

namespace lamina::volume::detail {
namespace fs = std::filesystem;

namespace {
[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw VolumeError("'" + path + "': " + what);
}
}  // namespace

std::string ascii_lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// Fails early (before reading hundreds of MB) on geometry imaging::Volume would refuse.
void check_geometry(const std::string& path, const RawGeometry& g) {
  const auto& sp = g.spacing_mm;
  for (int a = 0; a < 3; ++a) {
    if (!(sp[a] > 0.0) || !std::isfinite(sp[a])) {
      std::ostringstream s;
      s << "zero, negative or invalid voxel spacing (" << sp[0] << ", " << sp[1] << ", " << sp[2]
        << ") mm";
      fail(path, s.str());
    }
    if (!std::isfinite(g.origin_mm[a])) fail(path, "origin is not finite");
  }
  const auto& d = g.direction_row_major;
  double err = 0.0;
  for (int c1 = 0; c1 < 3; ++c1) {
    for (int c2 = 0; c2 < 3; ++c2) {
      double dot = 0.0;
      for (int r = 0; r < 3; ++r) dot += d[3 * r + c1] * d[3 * r + c2];
      err = std::max(err, std::abs(dot - (c1 == c2 ? 1.0 : 0.0)));
    }
  }
  if (!(err <= 1e-4)) {
    fail(path, "direction cosines are not orthonormal (sheared or degenerate axes, max error " +
                   std::to_string(err) + ")");
  }
}

void require_regular_file(const std::string& path) {
  std::error_code ec;
  const auto st = fs::status(path, ec);
  if (ec || !fs::exists(st)) fail(path, "no such file or folder");
  if (!fs::is_regular_file(st)) fail(path, "not a regular file");
  const auto size = fs::file_size(path, ec);
  if (ec) fail(path, "cannot determine file size (" + ec.message() + ")");
  if (size == 0) fail(path, "file is empty");
}

// MetaIO copies each header key into a fixed 255-byte buffer with strcpy (glibc's fortify check
// then aborts the process; found by fuzz_volume_header). A MetaImage header is short ASCII
// "Key = value" lines up to ElementDataFile: check that before ITK reads it.
void check_metaimage_header_text(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::string line;
  for (int number = 1; std::getline(in, line); ++number) {
    if (!line.empty() && line.back() == '\r') line.pop_back();
    if (line.size() > 4096)
      fail(path, "MetaImage header line " + std::to_string(number) + " is " +
                     std::to_string(line.size()) + " bytes long");
    for (char c : line) {
      const auto u = static_cast<unsigned char>(c);
      if ((u < 0x20 && u != '\t') || u > 0x7e) {
        fail(path, "MetaImage header line " + std::to_string(number) +
                       " holds a non-text byte (corrupt header)");
      }
    }
    const auto eq = line.find('=');
    if (eq == std::string::npos) {
      if (line.find_first_not_of(" \t") == std::string::npos) continue;
      fail(path, "MetaImage header line " + std::to_string(number) + " is not 'Key = value'");
    }
    const auto key_end = line.find_last_not_of(" \t", eq == 0 ? 0 : eq - 1);
    const auto key_start = line.find_first_not_of(" \t");
    const std::size_t key_len =
        (key_end == std::string::npos || eq == 0 || key_start >= eq) ? 0 : key_end - key_start + 1;
    if (key_len == 0 || key_len > 64) {
      fail(path, "MetaImage header line " + std::to_string(number) + ": a key of " +
                     std::to_string(key_len) + " characters");
    }
    if (line.compare(key_start, key_len, "NDims") == 0 && key_len == 5) {
      // MetaIO reads as many numbers per DimSize / ElementSpacing line as NDims says: a huge
      // NDims kept it reading for minutes (found by fuzz_volume_header).
      std::istringstream value(line.substr(eq + 1));
      long long ndims = 0;
      std::string rest;
      if (!(value >> ndims) || (value >> rest) || ndims < 1 || ndims > 10) {
        fail(path, "MetaImage header line " + std::to_string(number) +
                       ": NDims must be one whole number from 1 to 10, not '" +
                       line.substr(eq + 1, 40) + "'");
      }
    }
    if (line.compare(key_start, 15, "ElementDataFile") == 0) {
      // "name%03d.raw first last step" is MetaIO's file-pattern form; it divides by the step,
      // and a step of 0 killed the process (SIGFPE; found by fuzz_volume_header). One data file
      // (or LOCAL, or LIST) is what a CT volume needs.
      if (line.find('%', eq) != std::string::npos) {
        fail(path, "MetaImage header line " + std::to_string(number) +
                       ": ElementDataFile file patterns ('%') are not supported");
      }
      return;  // the voxels follow
    }
    if (number > 1000) break;
  }
  if (in.eof()) return;  // a detached header (.mhd) ends with the file; MetaIO judges the rest
  fail(path, "MetaImage header without an ElementDataFile line in its first 1000 lines");
}

namespace {

// The geometry fields of either NIfTI version, widened to double.
struct NiftiGeometry {
  int ndim = 0;              // dim[0], 1..7
  std::int64_t dim[7] = {};  // dim[1..ndim]
  double qfac = 1;           // pixdim[0]
  double pixdim[3] = {1, 1, 1};
  int qform_code = 0, sform_code = 0;
  double qform[6] = {};  // quatern_b, c, d, qoffset_x, y, z
  double srow[12] = {};  // srow_x, srow_y, srow_z
};

// ITK turns these into a direction matrix in float and vnl aborts the process (assert_finite)
// when that overflows or divides by zero: a quaternion far from unit length (b*b overflows), a
// sform whose 3x3 is singular (its columns are normalised), sizes beyond float's square root
// (found by fuzz_volume_header). A CT has none of these: spacings and sform entries are within
// 10^6 mm (a kilometre).
void check_nifti_geometry(const std::string& path, const NiftiGeometry& g) {
  for (int a = 1; a <= g.ndim; ++a) {
    if (g.dim[a - 1] < 1) {
      fail(path, "NIfTI dim[" + std::to_string(a) + "] = " + std::to_string(g.dim[a - 1]) +
                     " (every size must be at least 1)");
    }
  }
  // vnl aborts the process (assert_finite) on a NaN in the orientation ITK builds from these.
  for (double v : g.qform) {
    if (g.qform_code > 0 && !std::isfinite(v))
      fail(path, "NIfTI qform (quaternion or offset) is not finite");
  }
  for (double v : g.srow) {
    if (g.sform_code > 0 && !std::isfinite(v)) fail(path, "NIfTI sform (srow_x/y/z) is not finite");
  }
  if (!std::isfinite(g.qfac)) fail(path, "NIfTI pixdim[0] (qfac) is not finite");
  const double* quatern_bcd = g.qform;
  constexpr double kMaxMm = 1e6;
  // A value below float's smallest normal number (ITK works in float here): vnl's SVD did not
  // converge on an sform holding such denormals (a hang; found by fuzz_volume_header).
  auto denormal = [](double v) {
    return v != 0.0 && std::abs(v) < static_cast<double>(std::numeric_limits<float>::min());
  };
  for (double v : g.pixdim) {
    if (denormal(v)) fail(path, "NIfTI pixdim holds a denormal number (corrupt header)");
  }
  for (int i = 0; i < 3; ++i) {
    if (g.qform_code > 0 && denormal(quatern_bcd[i]))
      fail(path, "NIfTI qform quaternion holds a denormal number (corrupt header)");
  }
  for (double v : g.srow) {
    if (g.sform_code > 0 && denormal(v))
      fail(path, "NIfTI sform holds a denormal number (corrupt header)");
  }
  for (int a = 1; a <= std::min(g.ndim, 3); ++a) {
    const double sp = g.pixdim[a - 1];
    if (!std::isfinite(sp) || sp == 0.0 || std::abs(sp) > kMaxMm) {
      std::ostringstream m;
      m << "zero, negative or invalid voxel spacing: NIfTI pixdim[" << a << "] = " << sp;
      fail(path, m.str());
    }
  }
  if (g.qform_code > 0) {
    const double bcd = quatern_bcd[0] * quatern_bcd[0] + quatern_bcd[1] * quatern_bcd[1] +
                       quatern_bcd[2] * quatern_bcd[2];
    if (!(bcd <= 1.0 + 1e-4)) {
      std::ostringstream m;
      m << "NIfTI qform quaternion (b, c, d) = (" << quatern_bcd[0] << ", " << quatern_bcd[1]
        << ", " << quatern_bcd[2] << ") is not a rotation (b^2 + c^2 + d^2 = " << bcd << " > 1)";
      fail(path, m.str());
    }
  }
  if (g.sform_code > 0) {
    const double* r = g.srow;
    for (int i = 0; i < 12; ++i) {
      if (i % 4 != 3 && !(std::abs(r[i]) <= kMaxMm))
        fail(path, "NIfTI sform entry beyond 10^6 mm: srow[" + std::to_string(i) + "]");
    }
    const double det = r[0] * (r[5] * r[10] - r[6] * r[9]) - r[1] * (r[4] * r[10] - r[6] * r[8]) +
                       r[2] * (r[4] * r[9] - r[5] * r[8]);
    double column_min = kMaxMm;
    for (int c = 0; c < 3; ++c)
      column_min =
          std::min(column_min, std::sqrt(r[c] * r[c] + r[4 + c] * r[4 + c] + r[8 + c] * r[8 + c]));
    if (!(std::abs(det) > 1e-12) || !(column_min > 1e-6))
      fail(path, "NIfTI sform is singular (its 3x3 maps a direction to nothing)");
  }
}

// The NIfTI-2 header (540 bytes): its fields at their offsets, in double.
void check_raw_nifti2_header(const std::string& path, const unsigned char* hdr, bool swap) {
  auto i64 = [&](std::size_t off) {
    std::uint64_t u;
    std::memcpy(&u, hdr + off, 8);
    if (swap) u = __builtin_bswap64(u);
    return static_cast<std::int64_t>(u);
  };
  auto i32 = [&](std::size_t off) {
    std::uint32_t u;
    std::memcpy(&u, hdr + off, 4);
    if (swap) u = __builtin_bswap32(u);
    return static_cast<std::int32_t>(u);
  };
  auto f64 = [&](std::size_t off) {
    const auto u = static_cast<std::uint64_t>(i64(off));
    double d;
    std::memcpy(&d, &u, 8);
    return d;
  };
  const std::int64_t ndim = i64(16);
  if (ndim < 1 || ndim > 7) return;  // ITK refuses this header itself
  NiftiGeometry g;
  g.ndim = static_cast<int>(ndim);
  for (std::size_t a = 0; a < 7; ++a) g.dim[a] = i64(24 + 8 * a);
  g.qfac = f64(104);
  for (std::size_t a = 0; a < 3; ++a) g.pixdim[a] = f64(112 + 8 * a);
  g.qform_code = i32(344);
  g.sform_code = i32(348);
  for (std::size_t i = 0; i < 6; ++i) g.qform[i] = f64(352 + 8 * i);
  for (std::size_t i = 0; i < 12; ++i) g.srow[i] = f64(400 + 8 * i);
  check_nifti_geometry(path, g);
}

}  // namespace

// ITK's NIfTI reader replaces a zero or NaN pixdim and a negative dim without a word (the volume
// then loads with made-up geometry), so check the raw header's dim and pixdim first.
void check_raw_nifti_header(const std::string& path, const unsigned char* hdr,
                            std::size_t hdr_bytes) {
  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, hdr, 4);
  const auto swapped =
      static_cast<std::int32_t>(__builtin_bswap32(static_cast<std::uint32_t>(sizeof_hdr)));
  // The NIfTI library guessed at a header whose size field was neither NIfTI-1's 348 nor
  // NIfTI-2's 540 and went on to an orientation vnl aborted on (found by fuzz_volume_header).
  if (sizeof_hdr != 348 && swapped != 348 && sizeof_hdr != 540 && swapped != 540) {
    fail(path, "not a NIfTI header: sizeof_hdr is " + std::to_string(sizeof_hdr) +
                   " (NIfTI-1 has 348, NIfTI-2 540)");
  }
  if (sizeof_hdr == 540 || swapped == 540) {
    if (hdr_bytes < 540)
      fail(path, "truncated NIfTI-2 header (" + std::to_string(hdr_bytes) + " of 540 bytes)");
    check_raw_nifti2_header(path, hdr, swapped == 540);
    return;
  }
  // The byte order as the NIfTI library decides it: by dim[0] (1..7 as is, or byte-swapped),
  // and by sizeof_hdr only when dim[0] is 0 (a header that said 348 in little endian but had a
  // byte-swapped dim[0] was read swapped; found by fuzz_volume_header).
  std::int16_t dim0;
  std::memcpy(&dim0, hdr + 40, 2);
  const auto dim0_swapped = static_cast<std::int16_t>((static_cast<std::uint16_t>(dim0) >> 8) |
                                                      (static_cast<std::uint16_t>(dim0) << 8));
  bool swap = false;
  if (dim0 != 0) {
    if (dim0 >= 1 && dim0 <= 7) {
      swap = false;
    } else if (dim0_swapped >= 1 && dim0_swapped <= 7) {
      swap = true;
    } else {
      return;  // the library refuses the header itself
    }
  } else {
    swap = sizeof_hdr != 348;
  }
  auto i16 = [&](std::size_t off) {
    std::uint16_t u;
    std::memcpy(&u, hdr + off, 2);
    if (swap) u = static_cast<std::uint16_t>((u >> 8) | (u << 8));
    return static_cast<std::int16_t>(u);
  };
  auto f32 = [&](std::size_t off) {
    std::uint32_t u;
    std::memcpy(&u, hdr + off, 4);
    if (swap) u = __builtin_bswap32(u);
    float f;
    std::memcpy(&f, &u, 4);
    return f;
  };
  const int ndim = i16(40);
  if (ndim < 1 || ndim > 7) return;  // ITK refuses this header itself
  NiftiGeometry g;
  g.ndim = ndim;
  for (std::size_t a = 0; a < 7; ++a) g.dim[a] = i16(42 + 2 * a);
  g.qfac = f32(76);
  for (std::size_t a = 0; a < 3; ++a) g.pixdim[a] = f32(80 + 4 * a);
  g.qform_code = i16(252);
  g.sform_code = i16(254);
  for (std::size_t i = 0; i < 6; ++i) g.qform[i] = f32(256 + 4 * i);
  for (std::size_t i = 0; i < 12; ++i) g.srow[i] = f32(280 + 4 * i);
  check_nifti_geometry(path, g);
}

namespace {

// ITK's NIfTI reader accepts a truncated .nii.gz silently (the missing voxels come back as
// zeros), so check the decompressed size ourselves: the gzip trailer's ISIZE answers in O(1)
// for a well-formed single-member file; anything else is decompressed and counted.
void check_gzip_nifti_size(const std::string& path, std::uint64_t data_bytes) {
  gzFile gz = gzopen(path.c_str(), "rb");
  if (gz == nullptr) fail(path, "cannot open gzip stream");
  struct Closer {
    gzFile f;
    ~Closer() { gzclose(f); }
  } closer{gz};
  unsigned char hdr[352];
  const int got = gzread(gz, hdr, sizeof hdr);
  if (got < 348) fail(path, "truncated or corrupt gzip stream (NIfTI header incomplete)");
  std::int32_t sizeof_hdr;
  std::memcpy(&sizeof_hdr, hdr, 4);
  float vox_offset;
  std::memcpy(&vox_offset, hdr + 108, 4);
  if (sizeof_hdr != 348) {
    std::uint32_t u;
    std::memcpy(&u, &vox_offset, 4);
    u = __builtin_bswap32(u);
    std::memcpy(&vox_offset, &u, 4);
  }
  if (!(vox_offset >= 0.f && vox_offset < 1e9f)) return;  // ITK will judge the header
  const std::uint64_t need = static_cast<std::uint64_t>(vox_offset) + data_bytes;
  {
    std::ifstream raw(path, std::ios::binary | std::ios::ate);
    const auto size = static_cast<std::uint64_t>(raw.tellg());
    if (size >= 18) {
      raw.seekg(static_cast<std::streamoff>(size - 4));
      unsigned char t[4];
      if (raw.read(reinterpret_cast<char*>(t), 4)) {
        const std::uint32_t isize =
            t[0] | (t[1] << 8) | (t[2] << 16) | (static_cast<std::uint32_t>(t[3]) << 24);
        if (isize == static_cast<std::uint32_t>(need & 0xffffffffu)) return;
      }
    }
  }
  std::uint64_t total = static_cast<std::uint64_t>(got);
  std::vector<unsigned char> buf(1 << 20);
  for (;;) {
    const int n = gzread(gz, buf.data(), static_cast<unsigned>(buf.size()));
    if (n < 0) {
      int err = 0;
      const char* msg = gzerror(gz, &err);
      fail(path, std::string("corrupt gzip data (") + (msg ? msg : "unknown error") + ")");
    }
    if (n == 0) break;
    total += static_cast<std::uint64_t>(n);
    if (total >= need) return;
  }
  fail(path, "truncated file: " + std::to_string(total) +
                 " bytes after decompression, header needs " + std::to_string(need));
}

}  // namespace

// Before ITK reads the voxels, compare the data size the header promises with what is on disk
// for the uncompressed single-file formats; ITK's readers do not all notice a short file.
void check_uncompressed_size(const std::string& path, VolumeFormat format,
                             std::uint64_t data_bytes) {
  std::error_code ec;
  const std::uint64_t file_bytes = fs::file_size(path, ec);
  if (ec) return;
  if (format == VolumeFormat::kNiftiGz) {
    check_gzip_nifti_size(path, data_bytes);
    return;
  }
  if (format == VolumeFormat::kNifti) {
    std::ifstream in(path, std::ios::binary);
    char hdr[112];
    if (!in.read(hdr, sizeof hdr)) fail(path, "truncated NIfTI header");
    std::int32_t sizeof_hdr;
    std::memcpy(&sizeof_hdr, hdr, 4);
    float vox_offset = 0.f;
    std::memcpy(&vox_offset, hdr + 108, 4);
    if (sizeof_hdr != 348) {  // byte-swapped file: swap vox_offset too
      std::uint32_t u;
      std::memcpy(&u, &vox_offset, 4);
      u = __builtin_bswap32(u);
      std::memcpy(&vox_offset, &u, 4);
    }
    if (vox_offset >= 0.f && vox_offset < 1e9f) {
      const auto need = static_cast<std::uint64_t>(vox_offset) + data_bytes;
      if (file_bytes < need) {
        fail(path, "truncated file: " + std::to_string(file_bytes) + " bytes, header needs " +
                       std::to_string(need));
      }
    }
  } else if (format == VolumeFormat::kMetaImage || format == VolumeFormat::kNrrd) {
    // Attached raw data follows the header; if the whole file is smaller than the voxel data
    // it is certainly truncated (compressed or detached data is checked by ITK itself).
    const std::string ext = ascii_lower(fs::path(path).extension().string());
    if (ext == ".mha" || ext == ".nrrd") {
      std::ifstream in(path, std::ios::binary);
      std::string header(65536, '\0');
      in.read(&header[0], static_cast<std::streamsize>(header.size()));
      header.resize(static_cast<std::size_t>(in.gcount()));
      const std::string h = ascii_lower(header);
      const bool compressed = h.find("compresseddata = true") != std::string::npos ||
                              h.find("encoding: gz") != std::string::npos ||
                              h.find("encoding: gzip") != std::string::npos ||
                              h.find("encoding: bz") != std::string::npos ||
                              h.find("encoding: txt") != std::string::npos ||
                              h.find("encoding: text") != std::string::npos ||
                              h.find("encoding: ascii") != std::string::npos ||
                              h.find("data file:") != std::string::npos ||
                              h.find("datafile:") != std::string::npos ||
                              (h.find("elementdatafile") != std::string::npos &&
                               h.find("elementdatafile = local") == std::string::npos);
      // Where the attached voxels start: after the blank line (NRRD) or the ElementDataFile line
      // (MetaImage); ITK's MetaImage reader only warns when fewer bytes follow.
      std::size_t header_end = std::string::npos;
      if (ext == ".nrrd") {
        const auto blank = header.find("\n\n");
        if (blank != std::string::npos) header_end = blank + 2;
      } else {
        const auto key = h.find("elementdatafile");
        const auto eol = key == std::string::npos ? key : header.find('\n', key);
        if (eol != std::string::npos) header_end = eol + 1;
      }
      const std::uint64_t attached =
          header_end == std::string::npos
              ? file_bytes
              : file_bytes - std::min<std::uint64_t>(file_bytes, header_end);
      if (!compressed && attached < data_bytes) {
        fail(path, "truncated file: " + std::to_string(attached) +
                       " bytes of voxel data after the header, the header declares " +
                       std::to_string(data_bytes));
      }
    }
  }
}

}  // namespace lamina::volume::detail
