// Stages 1 and 2 of Algorithm 1: crop to the box's voxel hull (plus the median's margin) and
// set the voxels outside the box to the fill value. Membership is BoxMembership::contains, the
// definition (docs/BOX_FORMAT.md), evaluated at each voxel centre; per row it is computed as an
// interval (the box is convex and a row is a line) and the interval's ends are then settled by
// the definition itself, so the result is exactly the voxels the definition selects.
#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstring>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <vector>

#include "lamina/core/errors.hpp"
#include "lamina/roi/roi.hpp"

namespace lamina::roi {
namespace {

// In-box voxels of one row (j, k): x in [begin, end); empty when begin >= end.
struct RowSpan {
  std::int64_t begin = 0;
  std::int64_t end = 0;
};

std::string dims_text(const imaging::Dims& d) {
  return std::to_string(d[0]) + " x " + std::to_string(d[1]) + " x " + std::to_string(d[2]);
}

}  // namespace

CroppedRoi crop_and_fill(const imaging::Volume& volume, const imaging::BoundingBox& box,
                         const RoiOptions& options) {
  box.validate();
  options.validate();
  const imaging::BoxMembership membership(box);
  const imaging::Dims& dims = volume.dims();

  // Loose hull: the box corners in continuous voxel index, rounded inwards to voxel centres
  // (with a little slack: the definition, not this rounding, decides at the faces).
  constexpr double kSlackVoxels = 1e-6;
  Eigen::Vector3d lo_c = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
  Eigen::Vector3d hi_c = -lo_c;
  for (const auto& corner : box.corners_image_mm()) {
    const Eigen::Vector3d c = volume.physical_to_index(corner);
    lo_c = lo_c.cwiseMin(c);
    hi_c = hi_c.cwiseMax(c);
  }
  std::int64_t lo[3], hi[3];
  for (int a = 0; a < 3; ++a) {
    // Outside means beyond the outer voxel faces (index -0.5 .. n - 0.5) on some axis.
    if (hi_c[a] < -0.5 || lo_c[a] > dims[a] - 0.5) {
      std::ostringstream s;
      s << "box '" << box.box_id << "' lies entirely outside the volume: its voxel-index hull is ["
        << lo_c.x() << ", " << hi_c.x() << "] x [" << lo_c.y() << ", " << hi_c.y() << "] x ["
        << lo_c.z() << ", " << hi_c.z() << "], the volume has " << dims_text(dims) << " voxels";
      throw core::InvalidArgument(s.str());
    }
    lo[a] = std::max<std::int64_t>(0, static_cast<std::int64_t>(std::ceil(lo_c[a] - kSlackVoxels)));
    hi[a] = std::min<std::int64_t>(dims[a] - 1,
                                   static_cast<std::int64_t>(std::floor(hi_c[a] + kSlackVoxels)));
  }
  const auto no_voxel = [&box] {
    return core::InvalidArgument(
        "box '" + box.box_id +
        "' contains no voxel centre of the volume (it lies outside the volume's voxel "
        "centres or between them)");
  };
  for (int a = 0; a < 3; ++a) {
    if (lo[a] > hi[a]) throw no_voxel();
  }

  // Per row of the loose hull: the in-box x interval. Along a row the box coordinates are
  // affine in i: q(i) = q0 + i * dq.
  const Eigen::Matrix4d T_box_voxel = box.T_box_image() * volume.T_image_voxel();
  const Eigen::Matrix3d A = T_box_voxel.block<3, 3>(0, 0);
  const Eigen::Vector3d t = T_box_voxel.block<3, 1>(0, 3);
  const Eigen::Vector3d dq = A.col(0);
  const auto inside = [&](std::int64_t i, std::int64_t j, std::int64_t k) {
    return membership.contains(
        volume.index_to_physical(Eigen::Vector3d(double(i), double(j), double(k))));
  };
  const std::int64_t ny_loose = hi[1] - lo[1] + 1;  // rows of the loose hull: ny_loose per slice
  std::vector<RowSpan> spans(static_cast<std::size_t>(ny_loose * (hi[2] - lo[2] + 1)));
  std::int64_t tight_lo[3] = {hi[0] + 1, hi[1] + 1, hi[2] + 1};
  std::int64_t tight_hi[3] = {lo[0] - 1, lo[1] - 1, lo[2] - 1};
  std::size_t in_box = 0;
  for (std::int64_t k = lo[2]; k <= hi[2]; ++k) {
    for (std::int64_t j = lo[1]; j <= hi[1]; ++j) {
      const Eigen::Vector3d q0 = A.col(1) * double(j) + A.col(2) * double(k) + t;
      double first = double(lo[0]), last = double(hi[0]);
      for (int a = 0; a < 3 && first <= last; ++a) {
        const double b_lo = box.bounds_mm[2 * a], b_hi = box.bounds_mm[2 * a + 1];
        if (std::abs(dq[a]) < 1e-12) {
          if (q0[a] < b_lo - 1e-6 || q0[a] > b_hi + 1e-6)
            first = last + 1;  // the row misses this slab
          continue;
        }
        double e0 = (b_lo - q0[a]) / dq[a], e1 = (b_hi - q0[a]) / dq[a];
        if (e0 > e1) std::swap(e0, e1);
        first = std::max(first, e0);
        last = std::min(last, e1);
      }
      RowSpan span;
      if (first <= last + 2 * kSlackVoxels) {
        span.begin = std::max<std::int64_t>(
            lo[0], static_cast<std::int64_t>(std::ceil(first - kSlackVoxels)));
        span.end = std::min<std::int64_t>(
                       hi[0], static_cast<std::int64_t>(std::floor(last + kSlackVoxels))) +
                   1;
        // Settle both ends by the definition (the analytic ends can differ by an ulp).
        while (span.begin < span.end && !inside(span.begin, j, k)) ++span.begin;
        while (span.begin < span.end && !inside(span.end - 1, j, k)) --span.end;
      }
      spans[static_cast<std::size_t>((k - lo[2]) * ny_loose + (j - lo[1]))] = span;
      if (span.begin >= span.end) continue;
      in_box += static_cast<std::size_t>(span.end - span.begin);
      tight_lo[0] = std::min(tight_lo[0], span.begin);
      tight_hi[0] = std::max(tight_hi[0], span.end - 1);
      tight_lo[1] = std::min(tight_lo[1], j);
      tight_hi[1] = std::max(tight_hi[1], j);
      tight_lo[2] = std::min(tight_lo[2], k);
      tight_hi[2] = std::max(tight_hi[2], k);
    }
  }
  if (in_box == 0) throw no_voxel();

  // The crop: the tight hull plus the median's one-voxel margin, clamped to the volume.
  std::int64_t c0[3];
  imaging::Dims crop_dims{};
  for (int a = 0; a < 3; ++a) {
    c0[a] = std::max<std::int64_t>(0, tight_lo[a] - 1);
    const std::int64_t c1 = std::min<std::int64_t>(dims[a] - 1, tight_hi[a] + 1);
    crop_dims[a] = static_cast<std::uint32_t>(c1 - c0[a] + 1);
  }
  const Eigen::Vector3d origin =
      volume.index_to_physical(Eigen::Vector3d(double(c0[0]), double(c0[1]), double(c0[2])));
  imaging::Volume crop(
      crop_dims, volume.spacing_mm(), origin, volume.direction(),
      imaging::allocate_voxels(std::size_t{crop_dims[0]} * crop_dims[1] * crop_dims[2]));
  const auto span_of_crop_row = [&](std::uint32_t jc, std::uint32_t kc) {
    const std::int64_t j = c0[1] + jc, k = c0[2] + kc;
    if (j < lo[1] || j > hi[1] || k < lo[2] || k > hi[2]) return RowSpan{};
    return spans[static_cast<std::size_t>((k - lo[2]) * ny_loose + (j - lo[1]))];
  };
  // Pass 1: copy the in-box voxels (the only read of the source volume) and take their minimum
  // while they are in L1. Spans lie within the tight hull, hence within the crop's x range.
  std::int16_t in_box_min = std::numeric_limits<std::int16_t>::max();
  for (std::uint32_t kc = 0; kc < crop_dims[2]; ++kc) {
    for (std::uint32_t jc = 0; jc < crop_dims[1]; ++jc) {
      const RowSpan span = span_of_crop_row(jc, kc);
      if (span.begin >= span.end) continue;
      std::int16_t* dst =
          crop.data() + crop.linear_index(static_cast<std::uint32_t>(span.begin - c0[0]), jc, kc);
      const std::int64_t n = span.end - span.begin;
      std::memcpy(dst,
                  volume.data() + volume.linear_index(static_cast<std::uint32_t>(span.begin),
                                                      static_cast<std::uint32_t>(c0[1] + jc),
                                                      static_cast<std::uint32_t>(c0[2] + kc)),
                  static_cast<std::size_t>(n) * sizeof(std::int16_t));
      // A plain reduction (std::min_element tracks a position and does not vectorise).
      for (std::int64_t i = 0; i < n; ++i) in_box_min = std::min(in_box_min, dst[i]);
    }
  }
  const std::int16_t fill =
      options.fill_mode == FillMode::kInBoxMinimum ? in_box_min : options.fill_value;
  // Pass 2: everything else gets the fill value.
  for (std::uint32_t kc = 0; kc < crop_dims[2]; ++kc) {
    for (std::uint32_t jc = 0; jc < crop_dims[1]; ++jc) {
      std::int16_t* row = crop.data() + crop.linear_index(0, jc, kc);
      const RowSpan span = span_of_crop_row(jc, kc);
      if (span.begin >= span.end) {
        std::fill_n(row, crop_dims[0], fill);
        continue;
      }
      const std::size_t left = static_cast<std::size_t>(span.begin - c0[0]);
      const std::size_t right = static_cast<std::size_t>(span.end - c0[0]);
      std::fill_n(row, left, fill);
      std::fill_n(row + right, crop_dims[0] - right, fill);
    }
  }
  CroppedRoi out{std::move(crop), {}, in_box, fill};
  for (int a = 0; a < 3; ++a) out.offset_voxels[a] = static_cast<std::uint32_t>(c0[a]);
  return out;
}

}  // namespace lamina::roi
