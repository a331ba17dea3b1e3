// Orthogonal slices of the volume for the console, in voxel-index planes (the browser applies
// window level/width to the raw intensities):
//   axial    k fixed: u = i, v = j
//   coronal  j fixed: u = i, v = k
//   sagittal i fixed: u = j, v = k
// For the usual LPS-aligned CT (identity direction) these are the anatomical planes; for an
// oblique or permuted direction they are the scanner's planes and are labelled so.
#pragma once

#include <cstdint>
#include <vector>

#include "lamina/core/errors.hpp"
#include "lamina/console/messages.hpp"
#include "lamina/imaging/volume.hpp"

namespace lamina::console {

struct Slice {
  SliceAxis axis = SliceAxis::kAxial;
  std::uint32_t index = 0;
  std::uint32_t width = 0;   // along u
  std::uint32_t height = 0;  // along v
  double spacing_u_mm = 1.0;
  double spacing_v_mm = 1.0;
  std::vector<std::int16_t> voxels;  // u fastest
};

// Number of slices along an axis.
std::uint32_t slice_count(const imaging::Volume& volume, SliceAxis axis);
// core::InvalidArgument naming the index and the range when index is outside the volume.
Slice extract_slice(const imaging::Volume& volume, SliceAxis axis, long long index);
// The binary frame of a slice (kind "slice", array "voxels" int16).
std::string encode_slice(const Slice& slice, const std::string& volume_id);

}  // namespace lamina::console
