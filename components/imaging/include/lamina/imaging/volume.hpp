// The in-memory CT volume shared by every imaging component: int16 voxels plus the geometry that
// places them in physical image space (frame I, LPS, millimetres, ITK convention).
//
// Voxel (i, j, k) sits at  p_image_mm = origin_mm + direction * diag(spacing_mm) * (i, j, k).
// Voxels are stored x fastest (i), then j, then k, matching VolumeInfo/VolumeChunk in volume.idl.
// The class holds no ITK and no DDS type so that every component can use it.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/voxel_buffer.hpp"

namespace lamina::imaging {

using Dims = std::array<std::uint32_t, 3>;

struct IntensityRange {
  std::int16_t min = 0;
  std::int16_t max = 0;
};

// Axis-aligned box in physical image coordinates (mm).
struct PhysicalBounds {
  Eigen::Vector3d min_mm = Eigen::Vector3d::Zero();
  Eigen::Vector3d max_mm = Eigen::Vector3d::Zero();
};

class Volume {
 public:
  using Dims = lamina::imaging::Dims;

  // Throws core::InvalidArgument (with the offending values) for zero dims, non-finite or
  // non-positive spacing, non-finite origin, a direction whose columns are not orthonormal
  // (tolerance kDirectionTolerance, loose enough for NIfTI's float32 matrices), or a voxel
  // vector whose size does not match dims.
  Volume(const Dims& dims, const Eigen::Vector3d& spacing_mm, const Eigen::Vector3d& origin_mm,
         const Eigen::Matrix3d& direction, VoxelBuffer voxels);
  // Same, with every voxel set to fill_value.
  Volume(const Dims& dims, const Eigen::Vector3d& spacing_mm, const Eigen::Vector3d& origin_mm,
         const Eigen::Matrix3d& direction, std::int16_t fill_value = 0);

  static constexpr double kDirectionTolerance = 1e-4;

  const Dims& dims() const { return dims_; }
  std::size_t voxel_count() const { return voxels_.size(); }
  const Eigen::Vector3d& spacing_mm() const { return spacing_mm_; }
  const Eigen::Vector3d& origin_mm() const { return origin_mm_; }
  const Eigen::Matrix3d& direction() const { return direction_; }

  // 4x4 homogeneous map from continuous voxel index to physical mm (T_image_voxel).
  Eigen::Matrix4d T_image_voxel() const;

  // Continuous index (voxel units, voxel centres at integers) <-> physical mm.
  Eigen::Vector3d index_to_physical(const Eigen::Vector3d& continuous_index) const;
  Eigen::Vector3d physical_to_index(const Eigen::Vector3d& p_image_mm) const;

  bool contains_index(std::int64_t i, std::int64_t j, std::int64_t k) const;
  std::size_t linear_index(std::uint32_t i, std::uint32_t j, std::uint32_t k) const {
    return (static_cast<std::size_t>(k) * dims_[1] + j) * dims_[0] + i;
  }
  // Unchecked access (hot loops).
  std::int16_t operator()(std::uint32_t i, std::uint32_t j, std::uint32_t k) const {
    return voxels_[linear_index(i, j, k)];
  }
  std::int16_t& operator()(std::uint32_t i, std::uint32_t j, std::uint32_t k) {
    return voxels_[linear_index(i, j, k)];
  }
  // Checked access: throws std::out_of_range naming the index and the dims.
  std::int16_t at(std::uint32_t i, std::uint32_t j, std::uint32_t k) const;
  std::int16_t& at(std::uint32_t i, std::uint32_t j, std::uint32_t k);

  const VoxelBuffer& voxels() const { return voxels_; }
  // Mutable access to the voxel values; the size is fixed by dims, so no vector is exposed.
  std::int16_t* data() { return voxels_.data(); }
  const std::int16_t* data() const { return voxels_.data(); }

  // Trilinear interpolation of the continuous field through the voxel centres, at a physical
  // point. Points whose continuous index lies outside [0, n-1] on any axis get outside_value:
  // the field is only defined between voxel centres, and callers (ray casting) need to know
  // when they have left the data rather than see an extrapolated value.
  double sample_trilinear(const Eigen::Vector3d& p_image_mm, double outside_value) const;

  IntensityRange intensity_range() const;

  // Axis-aligned hull of the 8 corner voxel CENTRES (the region where sample_trilinear is
  // defined). physical_bounds_of_voxel_edges() uses the outer voxel faces (index -0.5, n-0.5).
  PhysicalBounds physical_bounds() const;
  PhysicalBounds physical_bounds_of_voxel_edges() const;

  // XXH3-64 (libxxhash) over the voxel bytes in little-endian order, as "xxh3_64:<16 hex
  // digits>": ~10 GB/s, so every receiver of a 128 MiB volume can afford to verify it.
  // Stable across runs and platforms; the same string travels in VolumeInfo.checksum.
  std::string checksum() const;

 private:
  PhysicalBounds hull_of_index_box(double lo, double hi_offset) const;

  Dims dims_;
  Eigen::Vector3d spacing_mm_;
  Eigen::Vector3d origin_mm_;
  Eigen::Matrix3d direction_;
  Eigen::Matrix3d index_to_physical_;  // direction * diag(spacing)
  Eigen::Matrix3d physical_to_index_;  // its inverse
  VoxelBuffer voxels_;
};

// XXH3-64 over raw bytes, and its text form as Volume::checksum() writes it.
std::uint64_t xxh3_64(const void* data, std::size_t size_bytes);
std::string format_checksum(std::uint64_t xxh3_64_value);

}  // namespace lamina::imaging
