// Interactive extraction of the region of interest and its surface (METHOD.md §2, Algorithm 1),
// with no DDS: the roi component's glue and the `lamina roi` command both call extract_roi.
//
//   1. crop: only the voxels the box can touch are processed: the voxel-index hull of the
//      voxel centres inside the box, plus the one-voxel margin the 3x3x3 median reads, clamped
//      to the volume;
//   2. fill: voxels outside the (rotated, unequally scaled) box get the fill value, a value at or
//      below every in-box value, so the surface closes where the box cuts the bone;
//   3. 3x3x3 median (median.hpp), equal to itk::MedianImageFilter radius 1 on the same crop;
//   4. isosurface (isosurface.hpp) at the isoline of a window, in physical image coordinates.
// Because of the margin, the filtered ROI equals what filling and filtering the WHOLE volume
// would give on those voxels (the volume's own border is ITK's replicate-edge condition).
//
// Errors (core::InvalidArgument, one line naming the values): a box that fails
// BoundingBox::validate (NaN, zero or negative size, singular T_image_box), a box entirely
// outside the volume, a box that contains no voxel centre, bad options.
#pragma once

#include <array>
#include <cstddef>
#include <cstdint>

#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/volume.hpp"
#include "lamina/imaging/window.hpp"
#include "lamina/roi/median.hpp"
#include "lamina/roi/mesh.hpp"

namespace lamina::roi {

enum class FillMode {
  kInBoxMinimum,  // METHOD §2 default: the minimum of the in-box voxels
  kValue,         // RoiOptions::fill_value, e.g. -1000 (air)
};

struct RoiOptions {
  imaging::Window window = imaging::window_presets::kReconstruction;          // 690 / 900
  double isoline_gray = imaging::window_presets::kReconstructionIsolineGray;  // 170/255, in (0, 1)
  FillMode fill_mode = FillMode::kInBoxMinimum;
  std::int16_t fill_value = -1000;  // used when fill_mode == kValue
  MedianOptions median;

  // Throws core::InvalidArgument: invalid window, isoline_gray not strictly inside (0, 1) (its
  // ends map to the whole clamped range, not to one intensity).
  void validate() const;
  // The isovalue in intensity units: window.intensity_at_gray(isoline_gray) (840 HU by default).
  double isovalue() const;
};

// Stage 1 and 2 alone, for tests and for callers that filter differently.
struct CroppedRoi {
  imaging::Volume volume;                        // the crop; geometry places it in frame I
  std::array<std::uint32_t, 3> offset_voxels{};  // source index of the crop's voxel (0, 0, 0)
  std::size_t in_box_voxels = 0;                 // voxels kept (all others hold fill_value)
  std::int16_t fill_value = 0;
};
CroppedRoi crop_and_fill(const imaging::Volume& volume, const imaging::BoundingBox& box,
                         const RoiOptions& options = {});

struct RoiTimings {
  double crop_fill_ms = 0;
  double median_ms = 0;
  double isosurface_ms = 0;  // flying edges plus the map to physical coordinates
  double total_ms = 0;
};

struct RoiResult {
  Mesh mesh;                                     // frame I, LPS mm
  imaging::Volume filtered;                      // median of the filled crop, crop geometry
  std::array<std::uint32_t, 3> offset_voxels{};  // source index of filtered's voxel (0, 0, 0)
  std::size_t in_box_voxels = 0;
  std::int16_t fill_value = 0;
  double isovalue = 0;
  MedianIsa median_isa = MedianIsa::kScalar;  // the path that ran
  RoiTimings timings;
};

RoiResult extract_roi(const imaging::Volume& volume, const imaging::BoundingBox& box,
                      const RoiOptions& options = {});

}  // namespace lamina::roi
