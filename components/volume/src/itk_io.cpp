// The only translation unit that includes ITK (compile time): file and DICOM reading/writing.
// ITK is used through explicit ImageIO objects rather than the IO factory, so that exactly the
// formats we support are reachable and no factory registration (ITK_USE_FILE) is needed.
#include "itk_bridge.hpp"
#include "dicom_lengths.hpp"

#include <itkCommand.h>
#include <itkGDCMImageIO.h>
#include <itkGDCMSeriesFileNames.h>
#include <itkImage.h>
#include <itkImageFileWriter.h>
#include <itkImageSeriesReader.h>
#include <itkMetaDataObject.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <gdcmAttribute.h>
#include <gdcmReader.h>
#include <gdcmTrace.h>
#include <zlib.h>

#include <sys/resource.h>
#include <sys/wait.h>
#include <unistd.h>

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstring>
#include <filesystem>
#include <fstream>
#include <limits>
#include <mutex>
#include <random>
#include <sstream>

namespace lamina::volume::detail {
namespace fs = std::filesystem;

namespace {

using Image3s = itk::Image<std::int16_t, 3>;
using Image3f = itk::Image<float, 3>;

void quiet_itk() {
  // ITK's own warnings go to a global output window (stderr); we report what matters through
  // the caller's WarningFn instead and do not want stray console output in a CLI or a node.
  static std::once_flag once;
  std::call_once(once, [] {
    itk::Object::GlobalWarningDisplayOff();
    gdcm::Trace::WarningOff();
  });
}

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

// ITK exception texts span several lines with file/line noise; keep the description, one line.
std::string one_line(const std::string& text) {
  std::string out;
  out.reserve(text.size());
  bool space = false;
  for (char c : text) {
    if (c == '\n' || c == '\r' || c == '\t') c = ' ';
    if (c == ' ') {
      if (space) continue;
      space = true;
    } else {
      space = false;
    }
    out.push_back(c);
  }
  while (!out.empty() && out.back() == ' ') out.pop_back();
  return out;
}

std::string itk_reason(const itk::ExceptionObject& e) {
  const char* d = e.GetDescription();
  return one_line(d != nullptr && *d != '\0' ? d : e.what());
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw VolumeError("'" + path + "': " + what);
}

void report_progress(const ProgressFn& fn, double fraction, const std::string& stage) {
  if (fn) fn(std::clamp(fraction, 0.0, 1.0), stage);
}

// Forwards an ITK process object's progress into [offset, offset + scale] of ours.
class ProgressForwarder : public itk::Command {
 public:
  using Self = ProgressForwarder;
  using Pointer = itk::SmartPointer<Self>;
  itkNewMacro(Self)

      void setup(const ProgressFn* fn, double offset, double scale, std::string stage) {
    fn_ = fn;
    offset_ = offset;
    scale_ = scale;
    stage_ = std::move(stage);
  }
  void Execute(itk::Object* caller, const itk::EventObject& event) override {
    Execute(static_cast<const itk::Object*>(caller), event);
  }
  void Execute(const itk::Object* caller, const itk::EventObject& event) override {
    if (fn_ == nullptr || !*fn_ || !itk::ProgressEvent().CheckEvent(&event)) return;
    const auto* po = dynamic_cast<const itk::ProcessObject*>(caller);
    if (po != nullptr) report_progress(*fn_, offset_ + scale_ * po->GetProgress(), stage_);
  }

 private:
  ProgressForwarder() = default;
  const ProgressFn* fn_ = nullptr;
  double offset_ = 0.0;
  double scale_ = 1.0;
  std::string stage_;
};

// ---------------------------------------------------------------------------------------------
// Conversion to int16

struct ConversionStats {
  std::size_t rounded = 0;
  std::size_t clamped = 0;
  std::size_t non_finite = 0;
};

template <typename T>
void convert_to_int16(const T* src, std::size_t n, std::int16_t* dst, ConversionStats& stats) {
  constexpr double lo = std::numeric_limits<std::int16_t>::min();
  constexpr double hi = std::numeric_limits<std::int16_t>::max();
  if constexpr (std::is_same_v<T, std::int16_t>) {
    std::memcpy(dst, src, n * sizeof(T));
  } else if constexpr (std::is_integral_v<T>) {
    for (std::size_t i = 0; i < n; ++i) {
      const auto v = static_cast<long double>(src[i]);
      if (v < lo || v > hi) {
        ++stats.clamped;
        dst[i] = static_cast<std::int16_t>(v < lo ? lo : hi);
      } else {
        dst[i] = static_cast<std::int16_t>(src[i]);
      }
    }
  } else {
    for (std::size_t i = 0; i < n; ++i) {
      const double v = static_cast<double>(src[i]);
      if (!std::isfinite(v)) {
        ++stats.non_finite;
        dst[i] = static_cast<std::int16_t>(std::isnan(v) ? 0 : (v < 0 ? lo : hi));
        continue;
      }
      const double r = std::nearbyint(v);
      if (r != v) ++stats.rounded;
      if (r < lo || r > hi) {
        ++stats.clamped;
        dst[i] = static_cast<std::int16_t>(r < lo ? lo : hi);
      } else {
        dst[i] = static_cast<std::int16_t>(r);
      }
    }
  }
}

void warn_conversion(const std::string& path, const std::string& pixel_type,
                     const ConversionStats& s, const LoadOptions& options, LoadReport* report) {
  std::vector<std::string> msgs;
  if (s.rounded > 0) {
    msgs.push_back("'" + path + "': " + std::to_string(s.rounded) + " " + pixel_type +
                   " voxels rounded to the nearest int16");
  }
  if (s.clamped > 0) {
    msgs.push_back("'" + path + "': " + std::to_string(s.clamped) + " " + pixel_type +
                   " voxels clamped to the int16 range [-32768, 32767]");
  }
  if (s.non_finite > 0) {
    msgs.push_back("'" + path + "': " + std::to_string(s.non_finite) +
                   " voxels were NaN or infinite (NaN set to 0, infinities clamped)");
  }
  for (const auto& m : msgs) {
    if (options.warning) options.warning(m);
    if (report != nullptr) report->warnings.push_back(m);
  }
}

// Raw ImageIO buffer of any scalar component type -> int16.
void convert_buffer(itk::IOComponentEnum type, const void* buf, std::size_t n, std::int16_t* dst,
                    ConversionStats& stats, const std::string& path) {
  using C = itk::IOComponentEnum;
  switch (type) {
    case C::UCHAR:
      return convert_to_int16(static_cast<const unsigned char*>(buf), n, dst, stats);
    case C::CHAR:
      return convert_to_int16(static_cast<const signed char*>(buf), n, dst, stats);
    case C::USHORT:
      return convert_to_int16(static_cast<const unsigned short*>(buf), n, dst, stats);
    case C::SHORT:
      return convert_to_int16(static_cast<const short*>(buf), n, dst, stats);
    case C::UINT:
      return convert_to_int16(static_cast<const unsigned int*>(buf), n, dst, stats);
    case C::INT:
      return convert_to_int16(static_cast<const int*>(buf), n, dst, stats);
    case C::ULONG:
      return convert_to_int16(static_cast<const unsigned long*>(buf), n, dst, stats);
    case C::LONG:
      return convert_to_int16(static_cast<const long*>(buf), n, dst, stats);
    case C::ULONGLONG:
      return convert_to_int16(static_cast<const unsigned long long*>(buf), n, dst, stats);
    case C::LONGLONG:
      return convert_to_int16(static_cast<const long long*>(buf), n, dst, stats);
    case C::FLOAT:
      return convert_to_int16(static_cast<const float*>(buf), n, dst, stats);
    case C::DOUBLE:
      return convert_to_int16(static_cast<const double*>(buf), n, dst, stats);
    default:
      fail(path, "unsupported pixel component type '" +
                     itk::ImageIOBase::GetComponentTypeAsString(type) + "'");
  }
}

std::size_t component_size(itk::IOComponentEnum type) {
  using C = itk::IOComponentEnum;
  switch (type) {
    case C::UCHAR:
    case C::CHAR:
      return 1;
    case C::USHORT:
    case C::SHORT:
      return 2;
    case C::UINT:
    case C::INT:
    case C::FLOAT:
      return 4;
    case C::ULONG:
    case C::LONG:
      return sizeof(long);
    case C::ULONGLONG:
    case C::LONGLONG:
    case C::DOUBLE:
      return 8;
    default:
      return 0;
  }
}

// ---------------------------------------------------------------------------------------------
// Geometry checks shared by files and DICOM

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

// GDCM reads a DICOM file whose pixel data is cut short with only a console warning (ITK then
// returns zeros for the missing part), so check that each slice holds all its pixel bytes.
// Reading up to the pixel data while skipping its value leaves the stream at the start of the
// value, without reading the pixels (cheap).
void check_dicom_slice_complete(const std::string& file) {
  gdcm::Reader r;
  r.SetFileName(file.c_str());
  const gdcm::Tag pixel_tag(0x7fe0, 0x0010);
  if (!r.ReadUpToTag(pixel_tag, std::set<gdcm::Tag>{pixel_tag})) {
    fail(file, "not a readable DICOM file (corrupt or truncated header)");
  }
  const std::uint64_t value_start = r.GetStreamCurrentPosition();
  const gdcm::TransferSyntax ts = r.GetFile().GetHeader().GetDataSetTransferSyntax();
  const gdcm::DataSet& ds = r.GetFile().GetDataSet();
  if (ts.IsEncapsulated()) return;  // compressed: the decoder reports short data itself
  gdcm::Attribute<0x0028, 0x0010> rows{};
  gdcm::Attribute<0x0028, 0x0011> cols{};
  gdcm::Attribute<0x0028, 0x0100> bits{};
  if (!ds.FindDataElement(rows.GetTag()) || !ds.FindDataElement(cols.GetTag()) ||
      !ds.FindDataElement(bits.GetTag())) {
    fail(file, "DICOM slice lacks Rows/Columns/BitsAllocated");
  }
  rows.SetFromDataSet(ds);
  cols.SetFromDataSet(ds);
  bits.SetFromDataSet(ds);
  std::uint64_t spp = 1;
  gdcm::Attribute<0x0028, 0x0002> samples{};
  if (ds.FindDataElement(samples.GetTag())) {
    samples.SetFromDataSet(ds);
    spp = std::max<std::uint64_t>(1, samples.GetValue());
  }
  std::uint64_t frames = 1;
  gdcm::Attribute<0x0028, 0x0008> nframes{};
  if (ds.FindDataElement(nframes.GetTag())) {
    nframes.SetFromDataSet(ds);
    frames = static_cast<std::uint64_t>(std::max<std::int64_t>(1, nframes.GetValue()));
  }
  const std::uint64_t need = static_cast<std::uint64_t>(rows.GetValue()) * cols.GetValue() *
                             ((bits.GetValue() + 7u) / 8u) * spp * frames;
  std::error_code ec;
  const std::uint64_t file_bytes = fs::file_size(file, ec);
  if (!ec && file_bytes < value_start + need) {
    fail(file, "truncated DICOM slice: " + std::to_string(file_bytes) + " bytes, its " +
                   std::to_string(need) + " bytes of pixel data need " +
                   std::to_string(value_start + need));
  }
}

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
    const std::string ext = lower(fs::path(path).extension().string());
    if (ext == ".mha" || ext == ".nrrd") {
      std::ifstream in(path, std::ios::binary);
      std::string header(65536, '\0');
      in.read(&header[0], static_cast<std::streamsize>(header.size()));
      header.resize(static_cast<std::size_t>(in.gcount()));
      const std::string h = lower(header);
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

// ---------------------------------------------------------------------------------------------
// Files

itk::ImageIOBase::Pointer make_io(VolumeFormat format) {
  switch (format) {
    case VolumeFormat::kNrrd:
      return itk::NrrdImageIO::New().GetPointer();
    case VolumeFormat::kNifti:
    case VolumeFormat::kNiftiGz:
      return itk::NiftiImageIO::New().GetPointer();
    case VolumeFormat::kMetaImage: {
      auto io = itk::MetaImageIO::New();
      io->SetDoublePrecision(17);  // full double round trip of the geometry
      return io.GetPointer();
    }
    case VolumeFormat::kDicomSeries:
      break;
  }
  return nullptr;
}

std::string pixel_description(const itk::ImageIOBase& io) {
  return itk::ImageIOBase::GetPixelTypeAsString(io.GetPixelType()) + " of " +
         itk::ImageIOBase::GetComponentTypeAsString(io.GetComponentType());
}

void check_scalar_pixel(const std::string& path, const itk::ImageIOBase& io) {
  using P = itk::IOPixelEnum;
  if (io.GetPixelType() != P::SCALAR || io.GetNumberOfComponents() != 1) {
    fail(path, "unsupported pixel type '" + pixel_description(io) + "' with " +
                   std::to_string(io.GetNumberOfComponents()) +
                   " components (a scalar CT volume is needed)");
  }
  if (component_size(io.GetComponentType()) == 0) {
    fail(path, "unsupported pixel component type '" +
                   itk::ImageIOBase::GetComponentTypeAsString(io.GetComponentType()) + "'");
  }
}

// Dims of a 3-D volume from an IO that has read its header; 2-D images and genuinely 4-D data
// are refused (trailing dimensions of size 1 are accepted, e.g. NIfTI with t = 1).
std::array<std::uint32_t, 3> volume_dims(const std::string& path, const itk::ImageIOBase& io) {
  const unsigned nd = io.GetNumberOfDimensions();
  if (nd < 3) {
    fail(path, "is a " + std::to_string(nd) + "-D image; a 3-D volume is needed");
  }
  for (unsigned a = 3; a < nd; ++a) {
    if (io.GetDimensions(a) != 1) {
      fail(path, "is a " + std::to_string(nd) + "-D image (size " +
                     std::to_string(io.GetDimensions(a)) + " along axis " + std::to_string(a) +
                     "); a single 3-D volume is needed");
    }
  }
  std::array<std::uint32_t, 3> dims{};
  for (unsigned a = 0; a < 3; ++a) {
    const auto n = io.GetDimensions(a);
    if (n == 0) fail(path, "has zero size along axis " + std::to_string(a));
    if (n > std::numeric_limits<std::uint32_t>::max()) fail(path, "is too large");
    dims[a] = static_cast<std::uint32_t>(n);
  }
  if (dims[2] == 1) {
    fail(path, "is a single slice (2-D image, " + std::to_string(dims[0]) + " x " +
                   std::to_string(dims[1]) + " x 1); a 3-D volume is needed");
  }
  return dims;
}

// Refuses more voxels than options.max_voxels, with the product computed without overflow
// (three 32-bit sizes can exceed 64 bits).
void check_voxel_count(const std::string& path, const std::array<std::uint64_t, 3>& dims,
                       const LoadOptions& options) {
  const long double n = static_cast<long double>(dims[0]) * dims[1] * dims[2];
  if (n > static_cast<long double>(options.max_voxels)) {
    std::ostringstream s;
    s << "declares " << dims[0] << " x " << dims[1] << " x " << dims[2] << " = " << n
      << " voxels, more than the limit of " << options.max_voxels
      << " (a corrupt header, or a volume too large for this machine)";
    fail(path, s.str());
  }
}

RawVolume load_file(const std::string& path, VolumeFormat format, const LoadOptions& options,
                    LoadReport* report) {
  require_regular_file(path);
  itk::ImageIOBase::Pointer io = make_io(format);
  report_progress(options.progress, 0.0, "reading header");
  if (format == VolumeFormat::kMetaImage) check_metaimage_header_text(path);
  if (format == VolumeFormat::kNifti || format == VolumeFormat::kNiftiGz) {
    // Before ITK reads it: a NaN in the orientation aborts inside ITK (found by fuzzing).
    unsigned char hdr[540] = {};
    gzFile gz = gzopen(path.c_str(), "rb");  // reads a plain file as is too
    const int got = gz == nullptr ? -1 : gzread(gz, hdr, sizeof hdr);
    if (gz != nullptr) gzclose(gz);
    if (got >= 348) check_raw_nifti_header(path, hdr, static_cast<std::size_t>(got));
  }
  try {
    if (!io->CanReadFile(path.c_str())) {
      fail(path, "not a readable " + to_string(format) + " file (corrupt or wrong header)");
    }
    io->SetFileName(path);
    io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(path, "corrupt " + to_string(format) + " header: " + itk_reason(e));
  }
  check_scalar_pixel(path, *io);
  RawVolume out;
  RawGeometry& g = out.geometry;
  g.dims = volume_dims(path, *io);
  const auto& dims = g.dims;
  check_voxel_count(path, {dims[0], dims[1], dims[2]}, options);
  for (unsigned a = 0; a < 3; ++a) {
    g.spacing_mm[a] = io->GetSpacing(a);
    g.origin_mm[a] = io->GetOrigin(a);
    const std::vector<double> col = io->GetDirection(a);
    for (unsigned r = 0; r < 3; ++r)
      g.direction_row_major[3 * r + a] = r < col.size() ? col[r] : 0.0;
  }
  const auto ctype = io->GetComponentType();
  const std::size_t n = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  const std::size_t bytes = n * component_size(ctype);
  check_uncompressed_size(path, format, bytes);
  check_geometry(path, g);

  const std::string source_type = itk::ImageIOBase::GetComponentTypeAsString(ctype);
  imaging::VoxelBuffer& voxels = out.voxels;
  voxels.resize(n);
  report_progress(options.progress, 0.05, "reading voxels");
  try {
    itk::ImageIORegion region(io->GetNumberOfDimensions());
    for (unsigned a = 0; a < io->GetNumberOfDimensions(); ++a) {
      region.SetIndex(a, 0);
      region.SetSize(a, io->GetDimensions(a));
    }
    io->SetIORegion(region);
    if (ctype == itk::IOComponentEnum::SHORT) {
      io->Read(voxels.data());  // no intermediate copy for the common case
    } else {
      std::vector<unsigned char> raw(bytes);
      io->Read(raw.data());
      report_progress(options.progress, 0.8, "converting to int16");
      ConversionStats stats;
      convert_buffer(ctype, raw.data(), n, voxels.data(), stats, path);
      warn_conversion(path, source_type, stats, options, report);
    }
  } catch (const itk::ExceptionObject& e) {
    fail(path, "cannot read voxel data (truncated or corrupt file): " + itk_reason(e));
  }
  if (report != nullptr) {
    report->format = format;
    report->source_pixel_type = source_type;
    report->file_count = 1;
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// DICOM

std::vector<std::string> series_in(const std::string& folder,
                                   itk::GDCMSeriesFileNames::Pointer& names) {
  names = itk::GDCMSeriesFileNames::New();
  // Series details split a SeriesInstanceUID further by orientation, size etc., so that a
  // folder mixing geometries is detected instead of silently stacked.
  names->SetUseSeriesDetails(true);
  names->SetRecursive(false);
  names->SetDirectory(folder);
  return names->GetSeriesUIDs();
}

std::string join(const std::vector<std::string>& v, const std::string& sep) {
  std::string out;
  for (std::size_t i = 0; i < v.size(); ++i) out += (i ? sep : "") + v[i];
  return out;
}

// Every file's element headers (lengths, VRs, the malformations GDCM aborts on), then the
// slice positions of each series, before GDCM sees the folder (dicom_lengths.hpp).
void walk_dicom_folder(const std::string& folder) {
  std::error_code ec;
  std::vector<DicomSliceFacts> slices;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec))
      slices.push_back(check_dicom_element_lengths(entry.path().string()));
  }
  check_dicom_slice_positions(folder, slices);
}

// GDCM aborts the process (assert) on some malformed files instead of throwing (two such
// asserts found by fuzz_volume_header: an invalid VR in the meta group, in the data set). So
// the folder is first parsed by GDCM in a child process: every file of it read whole, then the
// series scan. If the child dies, the folder is refused naming the file it was reading; the
// parent never hands GDCM a file that brought it down. Costs one extra parse (page-cached).
void probe_dicom_folder_in_child(const std::string& folder) {
  int fds[2];
  if (::pipe(fds) != 0) return;  // cannot isolate: read as before
  const pid_t pid = ::fork();
  if (pid < 0) {
    ::close(fds[0]);
    ::close(fds[1]);
    return;
  }
  if (pid == 0) {
    ::close(fds[0]);
    for (int sig : {SIGABRT, SIGSEGV, SIGBUS, SIGFPE, SIGILL}) ::signal(sig, SIG_DFL);
#if !defined(__SANITIZE_ADDRESS__) && !(defined(__has_feature) && __has_feature(address_sanitizer))
    // A header that makes GDCM allocate gigabytes fails here, in the child, within 1 GiB more
    // than the process already maps (ASan builds reserve terabytes of shadow: not there).
    {
      std::ifstream status("/proc/self/status");
      std::string key;
      unsigned long long vm_kb = 0;
      while (status >> key) {
        if (key == "VmSize:") {
          status >> vm_kb;
          break;
        }
      }
      if (vm_kb > 0) {
        const rlim_t limit = static_cast<rlim_t>(vm_kb) * 1024 + (rlim_t{1} << 30);
        const struct rlimit rl = {limit, limit};
        ::setrlimit(RLIMIT_AS, &rl);
      }
    }
#endif
    std::error_code ec;
    for (const auto& entry : fs::directory_iterator(folder, ec)) {
      if (!entry.is_regular_file(ec)) continue;
      const std::string name = entry.path().string() + "\n";
      if (::write(fds[1], name.data(), name.size()) < 0) ::_exit(3);
      gdcm::Reader r;
      r.SetFileName(entry.path().c_str());
      (void)r.Read();
    }
    const char scan[] = "(the series scan and the ordering of its slices)\n";
    if (::write(fds[1], scan, sizeof scan - 1) < 0) ::_exit(3);
    try {
      itk::GDCMSeriesFileNames::Pointer names;
      // GetFileNames orders the slices (by position, else by instance number): GDCM's instance
      // number ordering crashed on slices sharing a position (found by fuzz_volume_dicom).
      // Then each slice's image information, as the parent reads it next: GDCM asserted in
      // PixelFormat::GetScalarType on a corrupt pixel format there (found by fuzz_volume_dicom).
      for (const auto& uid : series_in(folder, names)) {
        for (const auto& slice : names->GetFileNames(uid)) {
          const std::string line = slice + "\n";
          if (::write(fds[1], line.data(), line.size()) < 0) ::_exit(3);
          try {
            auto io = itk::GDCMImageIO::New();
            io->SetFileName(slice);
            io->ReadImageInformation();
          } catch (...) {}
        }
      }
    } catch (...) {}
    ::_exit(0);
  }
  ::close(fds[1]);
  std::string trail;
  char buf[4096];
  for (ssize_t n; (n = ::read(fds[0], buf, sizeof buf)) != 0;) {
    if (n < 0) {
      if (errno == EINTR) continue;
      break;
    }
    trail.append(buf, static_cast<std::size_t>(n));
    if (trail.size() > 65536) trail.erase(0, trail.size() - 4096);
  }
  ::close(fds[0]);
  int status = 0;
  while (::waitpid(pid, &status, 0) < 0 && errno == EINTR) {}
  if (WIFEXITED(status) && WEXITSTATUS(status) == 0) return;
  while (!trail.empty() && trail.back() == '\n') trail.pop_back();
  const std::string last =
      trail.substr(trail.rfind('\n') == std::string::npos ? 0 : trail.rfind('\n') + 1);
  const std::string how = WIFSIGNALED(status) ? "signal " + std::to_string(WTERMSIG(status))
                                              : "exit " + std::to_string(WEXITSTATUS(status));
  fail(folder, "corrupt DICOM: the DICOM library aborted (" + how + ") reading " +
                   (last.empty() ? std::string("the folder") : "'" + last + "'") +
                   "; remove or replace that file");
}

RawVolume load_dicom(const std::string& folder, const LoadOptions& options, LoadReport* report) {
  std::error_code ec;
  bool any_file = false;
  for (const auto& entry : fs::directory_iterator(folder, ec)) {
    if (entry.is_regular_file(ec)) {
      any_file = true;
      break;
    }
  }
  if (ec) fail(folder, "cannot list folder (" + ec.message() + ")");
  if (!any_file) fail(folder, "empty folder (no files, so no DICOM series)");

  // GDCM allocates each element at its declared length while scanning: walk the headers first.
  walk_dicom_folder(folder);
  if (options.dicom_parse_in_child) probe_dicom_folder_in_child(folder);
  report_progress(options.progress, 0.0, "scanning DICOM folder");
  itk::GDCMSeriesFileNames::Pointer names;
  std::vector<std::string> uids;
  try {
    uids = series_in(folder, names);
  } catch (const itk::ExceptionObject& e) {
    fail(folder, "cannot scan for DICOM files: " + itk_reason(e));
  }
  if (uids.empty()) fail(folder, "no DICOM series found in folder");

  std::string uid;
  if (options.dicom_series_uid.empty()) {
    if (uids.size() > 1) {
      fail(folder, "holds " + std::to_string(uids.size()) +
                       " DICOM series (or one series with mixed geometry); choose one of: " +
                       join(uids, ", "));
    }
    uid = uids.front();
  } else {
    std::vector<std::string> matches;
    for (const auto& u : uids) {
      if (u == options.dicom_series_uid) {
        matches = {u};
        break;
      }
      // A plain SeriesInstanceUID matches the detailed identifiers that start with it.
      if (u.rfind(options.dicom_series_uid, 0) == 0) matches.push_back(u);
    }
    if (matches.empty()) {
      fail(folder,
           "no DICOM series '" + options.dicom_series_uid + "'; found: " + join(uids, ", "));
    }
    if (matches.size() > 1) {
      fail(folder, "series '" + options.dicom_series_uid +
                       "' mixes geometries (orientation or size); parts: " + join(matches, ", "));
    }
    uid = matches.front();
  }
  const std::vector<std::string> files = names->GetFileNames(uid);
  if (files.empty()) fail(folder, "DICOM series '" + uid + "' has no readable files");

  auto dicom_io = itk::GDCMImageIO::New();
  try {
    dicom_io->SetFileName(files.front());
    dicom_io->ReadImageInformation();
  } catch (const itk::ExceptionObject& e) {
    fail(files.front(), "corrupt DICOM file: " + itk_reason(e));
  }
  check_scalar_pixel(files.front(), *dicom_io);
  const std::string source_type =
      itk::ImageIOBase::GetComponentTypeAsString(dicom_io->GetComponentType());
  check_voxel_count(folder,
                    {dicom_io->GetDimensions(0), dicom_io->GetDimensions(1),
                     files.size() > 1 ? files.size() : dicom_io->GetDimensions(2)},
                    options);
  if (files.size() == 1 && dicom_io->GetDimensions(2) <= 1) {
    fail(folder, "DICOM series '" + uid + "' is a single 2-D slice; a 3-D volume is needed");
  }

  for (const auto& f : files) check_dicom_slice_complete(f);

  using Reader = itk::ImageSeriesReader<Image3f>;
  auto reader = Reader::New();
  auto series_io = itk::GDCMImageIO::New();
  reader->SetImageIO(series_io);
  reader->SetFileNames(files);
  reader->MetaDataDictionaryArrayUpdateOn();
  auto forwarder = ProgressForwarder::New();
  forwarder->setup(&options.progress, 0.02, 0.83, "reading DICOM slices");
  reader->AddObserver(itk::ProgressEvent(), forwarder);
  try {
    reader->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(folder,
         "cannot read DICOM series '" + uid + "' (truncated or corrupt slice?): " + itk_reason(e));
  }
  Image3f* img = reader->GetOutput();
  const auto size = img->GetLargestPossibleRegion().GetSize();
  RawVolume out;
  RawGeometry& g = out.geometry;
  for (unsigned a = 0; a < 3; ++a) g.dims[a] = static_cast<std::uint32_t>(size[a]);
  if (g.dims[2] == 1) {
    fail(folder, "DICOM series '" + uid + "' is a single 2-D slice; a 3-D volume is needed");
  }
  for (unsigned a = 0; a < 3; ++a) {
    g.spacing_mm[a] = img->GetSpacing()[a];
    g.origin_mm[a] = img->GetOrigin()[a];
    for (unsigned r = 0; r < 3; ++r) g.direction_row_major[3 * r + a] = img->GetDirection()(r, a);
  }

  // Slice positions along the normal must be distinct and evenly spaced; ITK only warns (to a
  // console we silenced) about missing slices, which would stretch the anatomy.
  if (files.size() > 1) {
    const auto& dicts = *reader->GetMetaDataDictionaryArray();
    std::vector<double> along;
    const double normal[3] = {g.direction_row_major[2], g.direction_row_major[5],
                              g.direction_row_major[8]};
    for (const auto* d : dicts) {
      std::string ipp;
      if (d == nullptr || !itk::ExposeMetaData<std::string>(*d, "0020|0032", ipp)) continue;
      std::replace(ipp.begin(), ipp.end(), '\\', ' ');
      std::istringstream s(ipp);
      double p[3];
      if (s >> p[0] >> p[1] >> p[2]) {
        along.push_back(normal[0] * p[0] + normal[1] * p[1] + normal[2] * p[2]);
      }
    }
    if (along.size() == files.size()) {
      std::vector<double> gaps;
      for (std::size_t i = 1; i < along.size(); ++i) {
        gaps.push_back(std::abs(along[i] - along[i - 1]));
      }
      const auto mm = std::minmax_element(gaps.begin(), gaps.end());
      if (*mm.first < 1e-4) {
        fail(folder, "DICOM series '" + uid +
                         "' has two slices at the same position "
                         "(duplicate slices or mixed series)");
      }
      if (*mm.second - *mm.first > 0.01 * *mm.second + 1e-3) {
        std::ostringstream s;
        s << "DICOM series '" << uid << "' has non-uniform slice spacing (" << *mm.first << " to "
          << *mm.second << " mm; missing slices?)";
        fail(folder, s.str());
      }
      g.spacing_mm[2] =
          std::abs(along.back() - along.front()) / static_cast<double>(along.size() - 1);
    } else {
      fail(folder, "DICOM series '" + uid +
                       "': ImagePositionPatient missing in some slices, "
                       "cannot establish the slice geometry");
    }
  }
  check_geometry(folder, g);

  report_progress(options.progress, 0.86, "converting to int16");
  const std::size_t n = static_cast<std::size_t>(g.dims[0]) * g.dims[1] * g.dims[2];
  out.voxels.resize(n);
  ConversionStats stats;
  convert_to_int16(img->GetBufferPointer(), n, out.voxels.data(), stats);
  warn_conversion(folder, source_type + " (after DICOM rescale)", stats, options, report);
  if (report != nullptr) {
    report->format = VolumeFormat::kDicomSeries;
    report->source_pixel_type = source_type;
    report->dicom_series_uid = uid;
    report->file_count = files.size();
  }
  return out;
}

// ---------------------------------------------------------------------------------------------
// Writing

Image3s::Pointer to_itk(const RawGeometry& g, const std::int16_t* voxels, std::uint32_t k_begin,
                        std::uint32_t k_count) {
  auto img = Image3s::New();
  Image3s::SizeType size;
  size[0] = g.dims[0];
  size[1] = g.dims[1];
  size[2] = k_count;
  img->SetRegions(Image3s::RegionType(size));
  Image3s::SpacingType spacing;
  Image3s::PointType origin;
  Image3s::DirectionType direction;
  for (unsigned a = 0; a < 3; ++a) {
    spacing[a] = g.spacing_mm[a];
    // Origin of slice k_begin: origin + k * spacing_z * (third direction column).
    origin[a] = g.origin_mm[a] + g.direction_row_major[3 * a + 2] * g.spacing_mm[2] * k_begin;
    for (unsigned r = 0; r < 3; ++r) direction(r, a) = g.direction_row_major[3 * r + a];
  }
  img->SetSpacing(spacing);
  img->SetOrigin(origin);
  img->SetDirection(direction);
  img->Allocate();
  const std::size_t slice = static_cast<std::size_t>(g.dims[0]) * g.dims[1];
  std::memcpy(img->GetBufferPointer(), voxels + slice * k_begin,
              slice * k_count * sizeof(std::int16_t));
  return img;
}

std::string fresh_uid() {
  // "2.25." + a large integer is a valid UID without a registered root (PS3.5 B.2).
  static std::atomic<std::uint64_t> counter{0};
  std::random_device rd;
  const std::uint64_t a =
      (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^
      static_cast<std::uint64_t>(std::chrono::steady_clock::now().time_since_epoch().count());
  const std::uint64_t b = (static_cast<std::uint64_t>(rd()) << 32) ^ rd() ^ ++counter;
  return "2.25." + std::to_string(a) + std::to_string(b % 1000000000ULL);
}

std::string ds(double v) {
  // DICOM decimal strings are at most 16 characters.
  char buf[32];
  for (int prec = 10; prec > 0; --prec) {
    std::snprintf(buf, sizeof buf, "%.*g", prec, v);
    if (std::strlen(buf) <= 16) break;
  }
  return buf;
}

}  // namespace

RawVolume itk_load(const std::string& path, VolumeFormat format, const LoadOptions& options,
                   LoadReport* report) {
  quiet_itk();
  try {
    if (format == VolumeFormat::kDicomSeries) return load_dicom(path, options, report);
    return load_file(path, format, options, report);
  } catch (const VolumeError&) {
    throw;
  } catch (const itk::ExceptionObject& e) {
    fail(path, "ITK error: " + itk_reason(e));
  } catch (const std::bad_alloc&) {
    fail(path, "out of memory (does the header declare an absurdly large volume?)");
  } catch (const std::exception& e) {
    fail(path, one_line(e.what()));
  }
}

std::vector<std::string> itk_list_dicom_series(const std::string& folder) {
  quiet_itk();
  std::error_code ec;
  if (!fs::is_directory(folder, ec)) fail(folder, "not a folder");
  walk_dicom_folder(folder);
  probe_dicom_folder_in_child(folder);
  try {
    itk::GDCMSeriesFileNames::Pointer names;
    return series_in(folder, names);
  } catch (const itk::ExceptionObject& e) {
    fail(folder, "cannot scan for DICOM files: " + itk_reason(e));
  }
}

void itk_save(const RawGeometry& geometry, const std::int16_t* voxels, const std::string& path,
              VolumeFormat format) {
  quiet_itk();
  try {
    auto writer = itk::ImageFileWriter<Image3s>::New();
    writer->SetImageIO(make_io(format));
    writer->SetFileName(path);
    writer->SetInput(to_itk(geometry, voxels, 0, geometry.dims[2]));
    // NRRD and MetaImage stay uncompressed (they are the fast formats); .nii.gz is compressed
    // because of its name.
    writer->Update();
  } catch (const itk::ExceptionObject& e) {
    fail(path, "cannot write " + to_string(format) + ": " + itk_reason(e));
  }
}

void itk_save_dicom_series(const RawGeometry& geometry, const std::int16_t* voxels,
                           const std::string& folder, const DicomSeriesWriteOptions& options) {
  quiet_itk();
  std::error_code ec;
  fs::create_directories(folder, ec);
  if (ec) fail(folder, "cannot create folder (" + ec.message() + ")");
  const std::string series_uid =
      options.series_instance_uid.empty() ? fresh_uid() : options.series_instance_uid;
  const std::string study_uid =
      options.study_instance_uid.empty() ? fresh_uid() : options.study_instance_uid;
  const std::string frame_uid = series_uid + ".0";
  const std::uint32_t nz = geometry.dims[2];
  for (std::uint32_t k = 0; k < nz; ++k) {
    Image3s::Pointer slice = to_itk(geometry, voxels, k, 1);
    itk::MetaDataDictionary& d = slice->GetMetaDataDictionary();
    auto put = [&d](const char* tag, const std::string& value) {
      itk::EncapsulateMetaData<std::string>(d, tag, value);
    };
    put("0008|0016", "1.2.840.10008.5.1.4.1.1.2");  // CT Image Storage
    put("0008|0018", series_uid + "." + std::to_string(k + 1));
    put("0008|0060", options.modality);
    put("0008|103e", options.series_description);
    put("0010|0010", "LAMINA^PHANTOM");
    put("0010|0020", "lamina");
    put("0020|000d", study_uid);
    put("0020|000e", series_uid);
    put("0020|0052", frame_uid);
    put("0020|0011", std::to_string(options.series_number));
    put("0020|0013", std::to_string(k + 1));
    put("0018|0050", ds(geometry.spacing_mm[2]));
    put("0018|0088", ds(geometry.spacing_mm[2]));
    put("0028|1052", "0");  // rescale intercept: voxels are stored as HU
    put("0028|1053", "1");
    auto io = itk::GDCMImageIO::New();
    io->KeepOriginalUIDOn();  // keep the series/study UIDs above instead of new ones per file
    char name[64];
    std::snprintf(name, sizeof name, "_%05u.dcm", k + 1);
    const std::string file = (fs::path(folder) / (options.file_prefix + name)).string();
    try {
      auto writer = itk::ImageFileWriter<Image3s>::New();
      writer->SetImageIO(io);
      writer->SetFileName(file);
      writer->SetInput(slice);
      writer->Update();
    } catch (const itk::ExceptionObject& e) {
      fail(file, "cannot write DICOM slice: " + itk_reason(e));
    }
  }
}

}  // namespace lamina::volume::detail
