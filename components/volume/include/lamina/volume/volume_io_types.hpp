// Plain types of the volume I/O API (no Eigen, no ITK): errors, progress and warning callbacks,
// formats, load options and the load report. Split from volume_io.hpp so that the one ITK
// translation unit can use them without pulling in the system Eigen next to ITK's own copy.
#pragma once

#include <cstddef>
#include <cstdint>
#include <functional>
#include <stdexcept>
#include <string>
#include <vector>

#include "lamina/core/errors.hpp"

namespace lamina::volume {

// A volume that cannot be read or is not usable (bad input, exit 2).
class VolumeError : public core::Error {
 public:
  using core::Error::Error;
};

// fraction in [0, 1], non-decreasing within one load; stage is a short human label.
using ProgressFn = std::function<void(double fraction, const std::string& stage)>;
// Non-fatal conversions the caller should know about (e.g. float voxels rounded to int16).
using WarningFn = std::function<void(const std::string& message)>;

enum class VolumeFormat { kNrrd, kNifti, kNiftiGz, kMetaImage, kDicomSeries };

std::string to_string(VolumeFormat format);

struct LoadOptions {
  // For a DICOM folder holding several series: which one to load (SeriesInstanceUID, or the
  // identifier listed in the error message). Empty means "the only series there is".
  std::string dicom_series_uid;
  ProgressFn progress;
  WarningFn warning;
  // A header may declare any size; more voxels than this is refused before anything is
  // allocated (a clear error instead of a memory blow-up). 2^30 voxels is a 1024^3 volume,
  // 2 GiB as int16; a 512 x 512 x 2000 CT has 0.5 x 2^30.
  std::uint64_t max_voxels = std::uint64_t{1} << 30;
  // GDCM's first parse of a DICOM folder runs in a child process, so that an abort inside GDCM
  // on a corrupt file is a clear error instead of the end of the program. Off only where the
  // in-process parse is what is under test (fuzz_volume_dicom: a GDCM abort there is a finding,
  // and the child's coverage would be invisible to the fuzzer).
  bool dicom_parse_in_child = true;
};

// What load_volume found out about the source, beyond the voxels.
struct LoadReport {
  VolumeFormat format = VolumeFormat::kNrrd;
  std::string source_pixel_type;  // as stored on disk, e.g. "short", "float", "unsigned char"
  std::string dicom_series_uid;   // DICOM only
  std::size_t file_count = 1;     // DICOM: number of slices read
  std::vector<std::string> warnings;
};

struct DicomSeriesWriteOptions {
  std::string series_instance_uid;  // empty: a fresh "2.25.<n>" UID
  std::string study_instance_uid;   // empty: a fresh "2.25.<n>" UID
  std::string file_prefix = "slice";
  int series_number = 1;
  std::string modality = "CT";
  std::string series_description = "lamina";
};

}  // namespace lamina::volume
