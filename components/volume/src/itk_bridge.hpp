// Private seam between the one ITK translation unit (itk_io.cpp) and the rest of the library.
// Plain arrays only: ITK bundles its own Eigen 3.3, which must never meet the system Eigen 3.4
// (used by imaging::Volume) in one translation unit.
#pragma once

#include "lamina/volume/volume_io_types.hpp"

#include <array>
#include <cstdint>
#include <string>
#include <vector>

#include "lamina/imaging/voxel_buffer.hpp"

namespace lamina::volume::detail {

struct RawGeometry {
  std::array<std::uint32_t, 3> dims{};
  std::array<double, 3> spacing_mm{};
  std::array<double, 3> origin_mm{};
  std::array<double, 9> direction_row_major{};  // columns are the voxel axes
};

struct RawVolume {
  RawGeometry geometry;
  imaging::VoxelBuffer voxels;
};

// All throw VolumeError with one line naming the path.
RawVolume itk_load(const std::string& path, VolumeFormat format, const LoadOptions& options,
                   LoadReport* report);
void itk_save(const RawGeometry& geometry, const std::int16_t* voxels, const std::string& path,
              VolumeFormat format);
void itk_save_dicom_series(const RawGeometry& geometry, const std::int16_t* voxels,
                           const std::string& folder, const DicomSeriesWriteOptions& options);
std::vector<std::string> itk_list_dicom_series(const std::string& folder);

}  // namespace lamina::volume::detail
