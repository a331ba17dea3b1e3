// Algorithm 1 end to end, timed per stage (steady clock; the figures go into RoiResult so the
// component and the command can report them).
#include "lamina/roi/roi.hpp"

#include <chrono>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "lamina/core/errors.hpp"
#include "lamina/roi/isosurface.hpp"

namespace lamina::roi {
namespace {

using Clock = std::chrono::steady_clock;

double ms_between(Clock::time_point a, Clock::time_point b) {
  return std::chrono::duration<double, std::milli>(b - a).count();
}

}  // namespace

void RoiOptions::validate() const {
  window.validate();
  if (!(isoline_gray > 0.0 && isoline_gray < 1.0)) {
    std::ostringstream s;
    s << "roi: isoline must lie strictly inside the window's gray range (0, 1), got "
      << isoline_gray;
    throw core::InvalidArgument(s.str());
  }
}

double RoiOptions::isovalue() const {
  validate();
  return window.intensity_at_gray(isoline_gray);
}

RoiResult extract_roi(const imaging::Volume& volume, const imaging::BoundingBox& box,
                      const RoiOptions& options) {
  const auto t0 = Clock::now();
  const double isovalue = options.isovalue();
  CroppedRoi crop = crop_and_fill(volume, box, options);
  const auto t1 = Clock::now();

  RoiResult result{
      {},
      imaging::Volume(crop.volume.dims(), crop.volume.spacing_mm(), crop.volume.origin_mm(),
                      crop.volume.direction(), imaging::allocate_voxels(crop.volume.voxel_count())),
      crop.offset_voxels,
      crop.in_box_voxels,
      crop.fill_value,
      isovalue,
      median_isa_for(crop.volume.dims(), options.median),
      {}};
  median3x3x3(crop.volume.data(), crop.volume.dims(), result.filtered.data(), options.median);
  const auto t2 = Clock::now();

  result.mesh = isosurface(result.filtered, isovalue);
  const auto t3 = Clock::now();
  result.timings = {ms_between(t0, t1), ms_between(t1, t2), ms_between(t2, t3), ms_between(t0, t3)};
  return result;
}

}  // namespace lamina::roi
