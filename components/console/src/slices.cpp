// Orthogonal slices of an imaging::Volume (slices.hpp).
#include "lamina/console/slices.hpp"

#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::console {

namespace {
int fixed_axis(SliceAxis a) {
  return a == SliceAxis::kAxial ? 2 : a == SliceAxis::kCoronal ? 1 : 0;
}
}  // namespace

std::uint32_t slice_count(const imaging::Volume& volume, SliceAxis axis) {
  return volume.dims()[static_cast<std::size_t>(fixed_axis(axis))];
}

Slice extract_slice(const imaging::Volume& volume, SliceAxis axis, long long index) {
  const auto n = slice_count(volume, axis);
  if (index < 0 || index >= static_cast<long long>(n)) {
    throw core::InvalidArgument(std::string(slice_axis_name(axis)) + " slice " +
                                std::to_string(index) + " outside 0.." +
                                std::to_string(static_cast<long long>(n) - 1));
  }
  const auto& d = volume.dims();
  const auto& sp = volume.spacing_mm();
  Slice s;
  s.axis = axis;
  s.index = static_cast<std::uint32_t>(index);
  const auto k = s.index;
  switch (axis) {
    case SliceAxis::kAxial:
      s.width = d[0], s.height = d[1], s.spacing_u_mm = sp[0], s.spacing_v_mm = sp[1];
      s.voxels.assign(volume.data() + volume.linear_index(0, 0, k),
                      volume.data() + volume.linear_index(0, 0, k) + std::size_t{d[0]} * d[1]);
      break;
    case SliceAxis::kCoronal:
      s.width = d[0], s.height = d[2], s.spacing_u_mm = sp[0], s.spacing_v_mm = sp[2];
      s.voxels.resize(std::size_t{d[0]} * d[2]);
      for (std::uint32_t z = 0; z < d[2]; ++z)
        for (std::uint32_t x = 0; x < d[0]; ++x)
          s.voxels[std::size_t{z} * d[0] + x] = volume(x, k, z);
      break;
    case SliceAxis::kSagittal:
      s.width = d[1], s.height = d[2], s.spacing_u_mm = sp[1], s.spacing_v_mm = sp[2];
      s.voxels.resize(std::size_t{d[1]} * d[2]);
      for (std::uint32_t z = 0; z < d[2]; ++z)
        for (std::uint32_t y = 0; y < d[1]; ++y)
          s.voxels[std::size_t{z} * d[1] + y] = volume(k, y, z);
      break;
  }
  return s;
}

std::string encode_slice(const Slice& s, const std::string& volume_id) {
  nlohmann::json h = {{"kind", "slice"},
                      {"axis", slice_axis_name(s.axis)},
                      {"index", s.index},
                      {"width", s.width},
                      {"height", s.height},
                      {"spacing_u_mm", s.spacing_u_mm},
                      {"spacing_v_mm", s.spacing_v_mm},
                      {"volume_id", volume_id}};
  return encode_frame(std::move(h), {{"voxels", DType::kInt16, s.voxels.data(), s.voxels.size()}});
}

}  // namespace lamina::console
