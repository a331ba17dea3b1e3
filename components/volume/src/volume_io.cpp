// The public volume I/O API: path and format checks, and the conversion between
// imaging::Volume and the plain arrays that cross into the ITK translation unit.
#include "lamina/volume/volume_io.hpp"

#include "lamina/core/errors.hpp"
#include "itk_bridge.hpp"

#include <algorithm>
#include <cctype>
#include <filesystem>

namespace lamina::volume {
namespace fs = std::filesystem;
using imaging::Volume;

namespace {

std::string lower(std::string s) {
  std::transform(s.begin(), s.end(), s.begin(),
                 [](unsigned char c) { return static_cast<char>(std::tolower(c)); });
  return s;
}

bool ends_with(const std::string& s, const std::string& suffix) {
  return s.size() >= suffix.size() &&
         s.compare(s.size() - suffix.size(), suffix.size(), suffix) == 0;
}

[[noreturn]] void fail(const std::string& path, const std::string& what) {
  throw VolumeError("'" + path + "': " + what);
}

detail::RawGeometry raw_geometry(const Volume& v) {
  detail::RawGeometry g;
  g.dims = v.dims();
  for (int a = 0; a < 3; ++a) {
    g.spacing_mm[a] = v.spacing_mm()[a];
    g.origin_mm[a] = v.origin_mm()[a];
    for (int r = 0; r < 3; ++r) g.direction_row_major[3 * r + a] = v.direction()(r, a);
  }
  return g;
}

// Extension-only variant for writing (the target need not exist).
VolumeFormat file_format_for_writing(const std::string& path) {
  const std::string p = lower(path);
  if (ends_with(p, ".nii.gz")) return VolumeFormat::kNiftiGz;
  if (ends_with(p, ".nii")) return VolumeFormat::kNifti;
  if (ends_with(p, ".nrrd") || ends_with(p, ".nhdr")) return VolumeFormat::kNrrd;
  if (ends_with(p, ".mha") || ends_with(p, ".mhd")) return VolumeFormat::kMetaImage;
  fail(path, "cannot write: unknown extension '" + fs::path(path).extension().string() +
                 "' (expected .nrrd, .nhdr, .nii, .nii.gz, .mha or .mhd)");
}

}  // namespace

std::string to_string(VolumeFormat format) {
  switch (format) {
    case VolumeFormat::kNrrd:
      return "NRRD";
    case VolumeFormat::kNifti:
      return "NIfTI";
    case VolumeFormat::kNiftiGz:
      return "NIfTI (gzip)";
    case VolumeFormat::kMetaImage:
      return "MetaImage";
    case VolumeFormat::kDicomSeries:
      return "DICOM series";
  }
  return "unknown";
}

VolumeFormat format_from_path(const std::string& path) {
  std::error_code ec;
  if (fs::is_directory(path, ec)) return VolumeFormat::kDicomSeries;
  const std::string p = lower(path);
  if (ends_with(p, ".nii.gz")) return VolumeFormat::kNiftiGz;
  if (ends_with(p, ".nii")) return VolumeFormat::kNifti;
  if (ends_with(p, ".nrrd") || ends_with(p, ".nhdr")) return VolumeFormat::kNrrd;
  if (ends_with(p, ".mha") || ends_with(p, ".mhd")) return VolumeFormat::kMetaImage;
  if (ends_with(p, ".dcm")) {
    fail(path, "is a single DICOM file; pass the folder that holds the series");
  }
  fail(path, "unknown or unsupported extension '" + fs::path(path).extension().string() +
                 "' (expected .nrrd, .nhdr, .nii, .nii.gz, .mha, .mhd or a DICOM folder)");
}

Volume load_volume(const std::string& path, const ProgressFn& progress) {
  LoadOptions options;
  options.progress = progress;
  return load_volume(path, options, nullptr);
}

Volume load_volume(const std::string& path, const LoadOptions& options, LoadReport* report) {
  if (path.empty()) throw VolumeError("'': empty path");
  std::error_code ec;
  if (!fs::exists(path, ec)) fail(path, "no such file or folder");
  const VolumeFormat format = format_from_path(path);
  detail::RawVolume raw = detail::itk_load(path, format, options, report);
  const auto& g = raw.geometry;
  Eigen::Matrix3d direction;
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c < 3; ++c) direction(r, c) = g.direction_row_major[3 * r + c];
  try {
    Volume v(g.dims, Eigen::Vector3d(g.spacing_mm[0], g.spacing_mm[1], g.spacing_mm[2]),
             Eigen::Vector3d(g.origin_mm[0], g.origin_mm[1], g.origin_mm[2]), direction,
             std::move(raw.voxels));
    if (options.progress) options.progress(1.0, "done");
    return v;
  } catch (const core::InvalidArgument& e) {
    fail(path, std::string("invalid geometry: ") + e.what());
  }
}

std::vector<std::string> list_dicom_series(const std::string& folder) {
  return detail::itk_list_dicom_series(folder);
}

void save_volume(const Volume& volume, const std::string& path) {
  const VolumeFormat format = file_format_for_writing(path);
  detail::itk_save(raw_geometry(volume), volume.data(), path, format);
}

void save_dicom_series(const Volume& volume, const std::string& folder,
                       const DicomSeriesWriteOptions& options) {
  detail::itk_save_dicom_series(raw_geometry(volume), volume.data(), folder, options);
}

}  // namespace lamina::volume
