// The UR5 grinding tests' volume: a 20 mm cube at 0.5 mm voxels, bone of `hu` for
// z_image < 10 mm, soft tissue (40 HU) above.
#pragma once

#include <memory>

#include "lamina/imaging/volume.hpp"

namespace lamina::testing {

inline std::shared_ptr<lamina::imaging::Volume> bone_slab(std::int16_t hu) {
  auto v = std::make_shared<lamina::imaging::Volume>(
      lamina::imaging::Dims{40, 40, 40}, Eigen::Vector3d::Constant(0.5), Eigen::Vector3d::Zero(),
      Eigen::Matrix3d::Identity(), std::int16_t{40});
  for (std::uint32_t k = 0; k < 20; ++k)
    for (std::uint32_t j = 0; j < 40; ++j)
      for (std::uint32_t i = 0; i < 40; ++i) (*v)(i, j, k) = hu;
  return v;
}

}  // namespace lamina::testing
