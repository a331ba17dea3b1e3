#include "lamina/sampler/ray_cast.hpp"

#include <random>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

using namespace lamina::sampler;
using lamina::imaging::Volume;

namespace {
// An oblique, anisotropic volume holding the linear field f(p) = a . p + c exactly (trilinear
// interpolation reproduces a linear field, so every crossing is known in closed form).
Volume linear_field(const Eigen::Vector3d& a, double c) {
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(0.5, Eigen::Vector3d(1, -2, 0.5).normalized()).toRotationMatrix();
  Volume v({40, 30, 25}, Eigen::Vector3d(0.3, 0.4, 0.5), Eigen::Vector3d(-3, 2, 1), R,
           std::int16_t{0});
  for (std::uint32_t k = 0; k < 25; ++k)
    for (std::uint32_t j = 0; j < 30; ++j)
      for (std::uint32_t i = 0; i < 40; ++i)
        v(i, j, k) = static_cast<std::int16_t>(
            std::lround(a.dot(v.index_to_physical(Eigen::Vector3d(i, j, k))) + c));
  return v;
}
}  // namespace

TEST(RayCast, IndexSpaceTrilinearMatchesTheVolumesPhysicalSampler) {
  const auto v = linear_field(Eigen::Vector3d(30, -20, 10), 100);
  std::mt19937 rng(7);
  std::uniform_real_distribution<double> u(0.0, 1.0);
  for (int n = 0; n < 500; ++n) {
    const Eigen::Vector3d idx(u(rng) * 39, u(rng) * 29, u(rng) * 24);
    const auto ours = trilinear_at_index(v, idx);
    ASSERT_TRUE(ours.has_value());
    EXPECT_NEAR(*ours, v.sample_trilinear(v.index_to_physical(idx), -9999), 1e-9);
  }
  EXPECT_FALSE(trilinear_at_index(v, Eigen::Vector3d(-0.01, 3, 3)).has_value());
  EXPECT_FALSE(trilinear_at_index(v, Eigen::Vector3d(3, 29.01, 3)).has_value());
}

TEST(RayCast, CrossingOfALinearFieldIsFoundToSubVoxelPrecision) {
  // Steep gradient so int16 rounding (0.5 HU) is 0.005 mm of position.
  const Eigen::Vector3d a(0, 0, 100.0);  // HU per mm along physical z
  const auto v = linear_field(a, 0);
  const Eigen::Vector3d centre = v.index_to_physical(Eigen::Vector3d(20, 15, 12));
  const Eigen::Vector3d dir = Eigen::Vector3d(0.2, -0.1, 1.0).normalized();
  const Eigen::Vector3d start = centre - 2.0 * dir;
  const double iso = a.dot(centre) + 25.0;
  const RayHit hit = first_crossing(v, start, dir, 4.0, iso);
  ASSERT_EQ(hit.outcome, RayOutcome::Hit);
  EXPECT_NEAR(a.dot(hit.p_image_mm), iso, 1.0);  // within 0.01 mm along the gradient
  EXPECT_NEAR((hit.p_image_mm - start).norm(), hit.distance_mm, 1e-9);
}

TEST(RayCast, MissesAreExplicit) {
  const auto v = linear_field(Eigen::Vector3d(0, 0, 100.0), 0);
  const Eigen::Vector3d centre = v.index_to_physical(Eigen::Vector3d(20, 15, 12));
  const double f = 100.0 * centre.z();
  // The field falls along -z: never rises through a level above the start.
  EXPECT_EQ(first_crossing(v, centre, -Eigen::Vector3d::UnitZ(), 2.0, f + 50).outcome,
            RayOutcome::NoCrossing);
  // Start already above the level: the ray never entered, nothing is invented.
  EXPECT_EQ(first_crossing(v, centre, Eigen::Vector3d::UnitZ(), 2.0, f - 50).outcome,
            RayOutcome::StartsInside);
  // Leaving the data before any crossing.
  EXPECT_EQ(first_crossing(v, centre, Eigen::Vector3d::UnitX(), 100.0, f + 50).outcome,
            RayOutcome::LeavesVolume);
}
