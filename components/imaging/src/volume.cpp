#include "lamina/imaging/volume.hpp"

#include <sys/mman.h>

#include <xxhash.h>

#include <Eigen/Dense>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::imaging {
namespace {

std::string vec_str(const Eigen::Vector3d& v) {
  std::ostringstream s;
  s.precision(17);
  s << "(" << v.x() << ", " << v.y() << ", " << v.z() << ")";
  return s.str();
}

void validate_geometry(const Dims& dims, const Eigen::Vector3d& spacing_mm,
                       const Eigen::Vector3d& origin_mm, const Eigen::Matrix3d& direction) {
  if (dims[0] == 0 || dims[1] == 0 || dims[2] == 0) {
    throw core::InvalidArgument("Volume: dims must all be > 0, got " + std::to_string(dims[0]) +
                                " x " + std::to_string(dims[1]) + " x " + std::to_string(dims[2]));
  }
  const double count = static_cast<double>(dims[0]) * dims[1] * dims[2];
  if (count > static_cast<double>(std::numeric_limits<std::ptrdiff_t>::max() / 2)) {
    throw core::InvalidArgument("Volume: dims too large");
  }
  for (int a = 0; a < 3; ++a) {
    // The negated comparison also rejects NaN.
    if (!(spacing_mm[a] > 0.0) || !std::isfinite(spacing_mm[a])) {
      throw core::InvalidArgument("Volume: spacing_mm must be finite and > 0 on every axis, got " +
                                  vec_str(spacing_mm));
    }
  }
  if (!origin_mm.allFinite()) {
    throw core::InvalidArgument("Volume: origin_mm must be finite, got " + vec_str(origin_mm));
  }
  if (!direction.allFinite()) {
    throw core::InvalidArgument("Volume: direction contains NaN or infinity");
  }
  const double err =
      (direction.transpose() * direction - Eigen::Matrix3d::Identity()).cwiseAbs().maxCoeff();
  if (err > Volume::kDirectionTolerance) {
    std::ostringstream s;
    s << "Volume: direction columns must be orthonormal (max |D^T D - I| = " << err
      << ", tolerance " << Volume::kDirectionTolerance << ")";
    throw core::InvalidArgument(s.str());
  }
}

}  // namespace

Volume::Volume(const Dims& dims, const Eigen::Vector3d& spacing_mm,
               const Eigen::Vector3d& origin_mm, const Eigen::Matrix3d& direction,
               VoxelBuffer voxels)
    : dims_(dims), spacing_mm_(spacing_mm), origin_mm_(origin_mm), direction_(direction) {
  validate_geometry(dims, spacing_mm, origin_mm, direction);
  const std::size_t expected = static_cast<std::size_t>(dims[0]) * dims[1] * dims[2];
  if (voxels.size() != expected) {
    throw core::InvalidArgument("Volume: voxel count " + std::to_string(voxels.size()) +
                                " does not match dims product " + std::to_string(expected));
  }
  voxels_ = std::move(voxels);
  index_to_physical_ = direction_ * spacing_mm_.asDiagonal();
  physical_to_index_ = index_to_physical_.inverse();
}

Volume::Volume(const Dims& dims, const Eigen::Vector3d& spacing_mm,
               const Eigen::Vector3d& origin_mm, const Eigen::Matrix3d& direction,
               std::int16_t fill_value)
    : dims_(dims), spacing_mm_(spacing_mm), origin_mm_(origin_mm), direction_(direction) {
  validate_geometry(dims, spacing_mm, origin_mm, direction);
  voxels_.assign(static_cast<std::size_t>(dims[0]) * dims[1] * dims[2], fill_value);
  index_to_physical_ = direction_ * spacing_mm_.asDiagonal();
  physical_to_index_ = index_to_physical_.inverse();
}

Eigen::Matrix4d Volume::T_image_voxel() const {
  Eigen::Matrix4d t = Eigen::Matrix4d::Identity();
  t.block<3, 3>(0, 0) = index_to_physical_;
  t.block<3, 1>(0, 3) = origin_mm_;
  return t;
}

Eigen::Vector3d Volume::index_to_physical(const Eigen::Vector3d& continuous_index) const {
  return origin_mm_ + index_to_physical_ * continuous_index;
}

Eigen::Vector3d Volume::physical_to_index(const Eigen::Vector3d& p_image_mm) const {
  return physical_to_index_ * (p_image_mm - origin_mm_);
}

bool Volume::contains_index(std::int64_t i, std::int64_t j, std::int64_t k) const {
  return i >= 0 && j >= 0 && k >= 0 && i < dims_[0] && j < dims_[1] && k < dims_[2];
}

std::int16_t Volume::at(std::uint32_t i, std::uint32_t j, std::uint32_t k) const {
  if (!contains_index(i, j, k)) {
    throw std::out_of_range("Volume::at: index (" + std::to_string(i) + ", " + std::to_string(j) +
                            ", " + std::to_string(k) + ") outside dims " +
                            std::to_string(dims_[0]) + " x " + std::to_string(dims_[1]) + " x " +
                            std::to_string(dims_[2]));
  }
  return (*this)(i, j, k);
}

std::int16_t& Volume::at(std::uint32_t i, std::uint32_t j, std::uint32_t k) {
  static_cast<const Volume&>(*this).at(i, j, k);  // bounds check only
  return (*this)(i, j, k);
}

double Volume::sample_trilinear(const Eigen::Vector3d& p_image_mm, double outside_value) const {
  const Eigen::Vector3d c = physical_to_index(p_image_mm);
  std::uint32_t i0[3];
  double f[3];
  for (int a = 0; a < 3; ++a) {
    const double hi = static_cast<double>(dims_[a] - 1);
    // Negated test so that NaN coordinates are "outside" too.
    if (!(c[a] >= 0.0 && c[a] <= hi)) {
      return outside_value;
    }
    // On the last centre use the cell below with weight 1, so the upper edge is inside.
    const double fl = std::floor(c[a]);
    std::uint32_t base = static_cast<std::uint32_t>(fl);
    if (dims_[a] == 1) {
      base = 0;
    } else if (base >= dims_[a] - 1) {
      base = dims_[a] - 2;
    }
    i0[a] = base;
    f[a] = dims_[a] == 1 ? 0.0 : c[a] - base;
  }
  const std::uint32_t i1 = std::min(i0[0] + 1, dims_[0] - 1);
  const std::uint32_t j1 = std::min(i0[1] + 1, dims_[1] - 1);
  const std::uint32_t k1 = std::min(i0[2] + 1, dims_[2] - 1);
  const double c000 = (*this)(i0[0], i0[1], i0[2]);
  const double c100 = (*this)(i1, i0[1], i0[2]);
  const double c010 = (*this)(i0[0], j1, i0[2]);
  const double c110 = (*this)(i1, j1, i0[2]);
  const double c001 = (*this)(i0[0], i0[1], k1);
  const double c101 = (*this)(i1, i0[1], k1);
  const double c011 = (*this)(i0[0], j1, k1);
  const double c111 = (*this)(i1, j1, k1);
  const double c00 = c000 + f[0] * (c100 - c000);
  const double c10 = c010 + f[0] * (c110 - c010);
  const double c01 = c001 + f[0] * (c101 - c001);
  const double c11 = c011 + f[0] * (c111 - c011);
  const double c0 = c00 + f[1] * (c10 - c00);
  const double c1 = c01 + f[1] * (c11 - c01);
  return c0 + f[2] * (c1 - c0);
}

IntensityRange Volume::intensity_range() const {
  const auto mm = std::minmax_element(voxels_.begin(), voxels_.end());
  return IntensityRange{*mm.first, *mm.second};
}

PhysicalBounds Volume::hull_of_index_box(double lo, double hi_offset) const {
  PhysicalBounds b;
  b.min_mm.setConstant(std::numeric_limits<double>::infinity());
  b.max_mm.setConstant(-std::numeric_limits<double>::infinity());
  for (int corner = 0; corner < 8; ++corner) {
    Eigen::Vector3d idx;
    for (int a = 0; a < 3; ++a) {
      idx[a] = (corner >> a) & 1 ? static_cast<double>(dims_[a] - 1) + hi_offset : lo;
    }
    const Eigen::Vector3d p = index_to_physical(idx);
    b.min_mm = b.min_mm.cwiseMin(p);
    b.max_mm = b.max_mm.cwiseMax(p);
  }
  return b;
}

PhysicalBounds Volume::physical_bounds() const { return hull_of_index_box(0.0, 0.0); }

PhysicalBounds Volume::physical_bounds_of_voxel_edges() const {
  return hull_of_index_box(-0.5, 0.5);
}

std::string Volume::checksum() const {
  static_assert(__BYTE_ORDER__ == __ORDER_LITTLE_ENDIAN__,
                "the checksum is defined over little-endian voxel bytes");
  return format_checksum(xxh3_64(voxels_.data(), voxels_.size() * sizeof(std::int16_t)));
}

std::uint64_t xxh3_64(const void* data, std::size_t size_bytes) {
  return XXH3_64bits(data, size_bytes);
}

std::string format_checksum(std::uint64_t xxh3_64_value) {
  char buf[17];
  std::snprintf(buf, sizeof buf, "%016llx", static_cast<unsigned long long>(xxh3_64_value));
  return std::string("xxh3_64:") + buf;
}

VoxelBuffer allocate_voxels(std::size_t count) {
  VoxelBuffer v;
  v.reserve(count);
  // Ask for transparent huge pages before the first touch: on this VM faulting in 128 MiB of
  // 4 KiB pages takes ~330 ms, of 2 MiB pages ~20 ms. Advice only; harmless where unsupported.
  constexpr std::uintptr_t kHuge = std::uintptr_t{1} << 21;
  const auto begin = reinterpret_cast<std::uintptr_t>(v.data());
  const auto end = begin + count * sizeof(std::int16_t);
  const auto aligned = (begin + kHuge - 1) & ~(kHuge - 1);
  if (end > aligned + kHuge)
    ::madvise(reinterpret_cast<void*>(aligned), (end - aligned) & ~(kHuge - 1), MADV_HUGEPAGE);
  v.resize(count);  // no touch: pages fault in as the caller fills them
  return v;
}

}  // namespace lamina::imaging
