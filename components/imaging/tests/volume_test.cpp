#include "lamina/core/errors.hpp"
#include "lamina/imaging/volume.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <stdexcept>

namespace lamina::imaging {
namespace {

Eigen::Matrix3d oblique_direction() {
  return (Eigen::AngleAxisd(0.4, Eigen::Vector3d(1, 2, 3).normalized()) *
          Eigen::AngleAxisd(-0.7, Eigen::Vector3d::UnitX()))
      .toRotationMatrix();
}

TEST(Volume, IndexToPhysicalFollowsItkConvention) {
  const Eigen::Matrix3d d = oblique_direction();
  const Eigen::Vector3d s(0.3, 0.7, 1.9);
  const Eigen::Vector3d o(-12.5, 40.25, 3.0);
  const Volume v({4, 5, 6}, s, o, d);
  // Voxel (1,0,0) is one spacing along the first direction column, not along a row.
  EXPECT_TRUE(v.index_to_physical({1, 0, 0}).isApprox(o + d.col(0) * 0.3, 1e-12));
  EXPECT_TRUE(v.index_to_physical({0, 0, 2}).isApprox(o + d.col(2) * 3.8, 1e-12));
  const Eigen::Vector3d idx(1.25, 3.5, 4.75);
  const Eigen::Vector3d expected = o + d * s.asDiagonal() * idx;
  EXPECT_TRUE(v.index_to_physical(idx).isApprox(expected, 1e-12));
  const Eigen::Vector4d h = v.T_image_voxel() * idx.homogeneous();
  EXPECT_TRUE(h.head<3>().isApprox(expected, 1e-12));
}

TEST(Volume, IndexPhysicalRoundTripObliqueAnisotropic) {
  const Volume v({10, 20, 30}, {0.25, 0.6, 2.5}, {100.0, -50.0, 7.5}, oblique_direction());
  std::mt19937_64 rng(42);
  std::uniform_real_distribution<double> u(-5.0, 35.0);
  for (int n = 0; n < 200; ++n) {
    const Eigen::Vector3d idx(u(rng), u(rng), u(rng));
    const Eigen::Vector3d back = v.physical_to_index(v.index_to_physical(idx));
    EXPECT_LT((back - idx).norm(), 1e-10);
    const Eigen::Vector3d p(u(rng), u(rng), u(rng));
    EXPECT_LT((v.index_to_physical(v.physical_to_index(p)) - p).norm(), 1e-10);
  }
}

TEST(Volume, TrilinearIsExactOnLinearField) {
  const Volume::Dims dims{7, 9, 5};
  Volume v(dims, {0.4, 1.1, 2.0}, {3.0, -4.0, 5.0}, oblique_direction());
  for (std::uint32_t k = 0; k < dims[2]; ++k)
    for (std::uint32_t j = 0; j < dims[1]; ++j)
      for (std::uint32_t i = 0; i < dims[0]; ++i)
        v(i, j, k) = static_cast<std::int16_t>(3 * i - 2 * static_cast<int>(j) + 5 * k + 100);
  const auto field = [&](const Eigen::Vector3d& p) {
    const Eigen::Vector3d c = v.physical_to_index(p);
    return 3 * c.x() - 2 * c.y() + 5 * c.z() + 100;
  };
  std::mt19937_64 rng(7);
  for (int n = 0; n < 500; ++n) {
    const Eigen::Vector3d idx(std::uniform_real_distribution<double>(0, 6)(rng),
                              std::uniform_real_distribution<double>(0, 8)(rng),
                              std::uniform_real_distribution<double>(0, 4)(rng));
    const Eigen::Vector3d p = v.index_to_physical(idx);
    EXPECT_NEAR(v.sample_trilinear(p, -999.0), field(p), 1e-9);
  }
  // The last voxel centre is inside; half a voxel beyond it is outside.
  EXPECT_NEAR(v.sample_trilinear(v.index_to_physical({6, 8, 4}), -999.0), 3 * 6 - 16 + 20 + 100,
              1e-9);
  EXPECT_EQ(v.sample_trilinear(v.index_to_physical({6.5, 4, 2}), -999.0), -999.0);
  EXPECT_EQ(v.sample_trilinear(v.index_to_physical({3, -0.01, 2}), -999.0), -999.0);
  EXPECT_EQ(v.sample_trilinear(Eigen::Vector3d::Constant(std::nan("")), -5.0), -5.0);
}

TEST(Volume, SingleSliceAxisSamplesOnItsPlane) {
  Volume v({2, 2, 1}, {1, 1, 1}, {0, 0, 0}, Eigen::Matrix3d::Identity(), std::int16_t{10});
  v(1, 1, 0) = 50;
  EXPECT_NEAR(v.sample_trilinear({0.5, 0.5, 0.0}, 0.0), 20.0, 1e-12);
  EXPECT_EQ(v.sample_trilinear({0.5, 0.5, 0.1}, -1.0), -1.0);
}

TEST(Volume, RejectsBadGeometry) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  EXPECT_THROW(Volume({0, 2, 2}, {1, 1, 1}, {0, 0, 0}, I), lamina::core::InvalidArgument);
  EXPECT_THROW(Volume({2, 2, 2}, {1, 0, 1}, {0, 0, 0}, I), lamina::core::InvalidArgument);
  EXPECT_THROW(Volume({2, 2, 2}, {1, -1, 1}, {0, 0, 0}, I), lamina::core::InvalidArgument);
  EXPECT_THROW(Volume({2, 2, 2}, {1, std::nan(""), 1}, {0, 0, 0}, I),
               lamina::core::InvalidArgument);
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, std::nan(""), 0}, I),
               lamina::core::InvalidArgument);
  Eigen::Matrix3d sheared = I;
  sheared(0, 1) = 0.1;
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, sheared), lamina::core::InvalidArgument);
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, 2.0 * I), lamina::core::InvalidArgument);
  EXPECT_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, I, VoxelBuffer(7)),
               lamina::core::InvalidArgument);
  try {
    Volume({2, 2, 2}, {1, 0, 1}, {0, 0, 0}, I);
  } catch (const lamina::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("spacing"), std::string::npos) << e.what();
  }
  // A left-handed (reflected) but orthonormal direction is legal, as in ITK.
  EXPECT_NO_THROW(Volume({2, 2, 2}, {1, 1, 1}, {0, 0, 0}, Eigen::Vector3d(1, 1, -1).asDiagonal()));
}

TEST(Volume, CheckedAccessAndRange) {
  Volume v({3, 2, 2}, {1, 1, 1}, {0, 0, 0}, Eigen::Matrix3d::Identity(), std::int16_t{5});
  v.at(2, 1, 1) = -300;
  v.at(0, 1, 0) = 1200;
  EXPECT_EQ(v.voxels()[v.linear_index(2, 1, 1)], -300);
  EXPECT_EQ(v.linear_index(2, 1, 1), 11u);
  EXPECT_THROW(v.at(3, 0, 0), std::out_of_range);
  EXPECT_EQ(v.intensity_range().min, -300);
  EXPECT_EQ(v.intensity_range().max, 1200);
}

TEST(Volume, PhysicalBoundsIsHullOfCorners) {
  // 90 degrees about z: voxel x runs along physical +y, voxel y along physical -x.
  Eigen::Matrix3d d;
  d << 0, -1, 0, 1, 0, 0, 0, 0, 1;
  const Volume v({11, 21, 3}, {0.5, 0.25, 2.0}, {10, 20, 30}, d);
  const PhysicalBounds b = v.physical_bounds();
  EXPECT_TRUE(b.min_mm.isApprox(Eigen::Vector3d(10 - 5, 20, 30), 1e-12));
  EXPECT_TRUE(b.max_mm.isApprox(Eigen::Vector3d(10, 25, 34), 1e-12));
  const PhysicalBounds e = v.physical_bounds_of_voxel_edges();
  EXPECT_TRUE(e.min_mm.isApprox(Eigen::Vector3d(10 - 5.125, 19.75, 29), 1e-12));
  EXPECT_TRUE(e.max_mm.isApprox(Eigen::Vector3d(10.125, 25.25, 35), 1e-12));
}

TEST(Volume, ChecksumIsXxh3OverLittleEndianBytes) {
  // Reference value of XXH3-64 (seed 0) for the empty input, from the xxHash sanity tests.
  EXPECT_EQ(xxh3_64("", 0), 0x2D06800538D394C2ULL);
  EXPECT_NE(xxh3_64("a", 1), xxh3_64("b", 1));
  Volume v({2, 1, 1}, {1, 1, 1}, {0, 0, 0}, Eigen::Matrix3d::Identity());
  v(0, 0, 0) = 0x6261;  // bytes 'a','b'
  v(1, 0, 0) = -2;      // bytes 0xfe, 0xff
  const unsigned char bytes[] = {'a', 'b', 0xfe, 0xff};
  EXPECT_EQ(v.checksum(), format_checksum(xxh3_64(bytes, 4)));
  EXPECT_EQ(v.checksum().rfind("xxh3_64:", 0), 0u);
  EXPECT_EQ(v.checksum().size(), 8u + 16u);
  const std::string before = v.checksum();
  v(1, 0, 0) = -3;
  EXPECT_NE(v.checksum(), before);
}

}  // namespace
}  // namespace lamina::imaging
