// The only translation unit that includes ITK (compile time): file and DICOM reading/writing.
// ITK is used through explicit ImageIO objects rather than the IO factory, so that exactly the
// formats we support are reachable and no factory registration (ITK_USE_FILE) is needed.
#include "itk_bridge.hpp"
#include "dicom_lengths.hpp"
#include "header_checks.hpp"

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
