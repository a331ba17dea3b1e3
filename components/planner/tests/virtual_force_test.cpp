// Eq. 11-13: soft tissue 0, cortical bone 1, an edge in between, and the same physical scene
// gives the same F_v whatever the volume's orientation.
#include <cmath>
#include <cstdio>

#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/planner/virtual_force.hpp"

using namespace lamina;
using namespace lamina::planner;

namespace {
imaging::Volume uniform(std::int16_t hu) {
  return imaging::Volume({40, 40, 40}, Eigen::Vector3d::Constant(0.3), Eigen::Vector3d::Zero(),
                         Eigen::Matrix3d::Identity(), hu);
}
}  // namespace

TEST(VirtualForce, ZeroInSoftTissueOneInCorticalBone) {
  const Eigen::Vector3d centre(6.0, 6.0, 6.0);
  EXPECT_DOUBLE_EQ(VirtualForce(uniform(40), {}).at(centre), 0.0);
  EXPECT_DOUBLE_EQ(VirtualForce(uniform(1400), {}).at(centre), 1.0);
}

TEST(VirtualForce, InBetweenAtAnEdgeAndGrowingIntoTheBone) {
  // Cortical bone for z > 6 mm, soft tissue below.
  auto v = uniform(40);
  for (std::uint32_t k = 0; k < 40; ++k)
    for (std::uint32_t j = 0; j < 40; ++j)
      for (std::uint32_t i = 0; i < 40; ++i)
        if (k * 0.3 > 6.0) v(i, j, k) = 1400;
  const VirtualForce f(v, {});
  // Trilinear HU reaches the window's middle (1150 HU, gray 0.5) at z = 6.0 + 0.3 * 1110 / 1360.
  const double at_edge = f.at({6.0, 6.0, 6.0 + 0.3 * 1110.0 / 1360.0});
  EXPECT_GT(at_edge, 0.2);
  EXPECT_LT(at_edge, 0.8);
  double last = -1;
  for (double z = 3.0; z <= 9.0; z += 0.25) {
    const double fv = f.at({6.0, 6.0, z});
    EXPECT_GE(fv, last - 1e-12);
    last = fv;
  }
  EXPECT_DOUBLE_EQ(f.at({6.0, 6.0, 3.0}), 0.0);  // more than R below the edge
  EXPECT_DOUBLE_EQ(f.at({6.0, 6.0, 9.2}), 1.0);  // more than R above it
}

TEST(VirtualForce, OutsideTheVolumeIsAir) {
  EXPECT_DOUBLE_EQ(VirtualForce(uniform(1400), {}).at({-50.0, 0.0, 0.0}), 0.0);
}

TEST(VirtualForce, WeightProfilesAndThreshold) {
  EXPECT_EQ(parse_weight_profile("gaussian"), WeightProfile::Gaussian);
  EXPECT_THROW(parse_weight_profile("cubic"), lamina::core::InvalidArgument);
  // 1150 HU is gray 0.5 in the velocity window (1150 / 190): above t = 0.4 it counts as 1.
  VirtualForceOptions o;
  o.threshold = 0.4;
  EXPECT_DOUBLE_EQ(VirtualForce(uniform(1150), o).at({6, 6, 6}), 1.0);
  o.threshold = 0.6;
  EXPECT_NEAR(VirtualForce(uniform(1150), o).at({6, 6, 6}), 0.5, 1e-9);
  o.radius_mm = 0;
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
}

TEST(VirtualForce, InvariantToTheVolumesOrientation) {
  imaging::PhantomOptions straight;
  straight.noise_sigma_hu = 0;
  straight.fov_mm = Eigen::Vector3d(40, 40, 34);
  imaging::PhantomOptions oblique = straight;
  oblique.direction = imaging::rotation_about_axis(Eigen::Vector3d(1, 2, 3), 30.0);
  const imaging::PhantomModel ma(straight), mb(oblique);
  const auto va = imaging::generate_phantom(ma), vb = imaging::generate_phantom(mb);
  const VirtualForce fa(va, {}), fb(vb, {});
  // Points through the lamina of the same physical scene (the anatomy is defined in frame I).
  // The two voxel grids resolve the 1 mm cortical shell's edges a little differently, so F_v
  // agrees to a few hundredths, not exactly; discs taken in the voxel planes instead of the
  // anatomical ones would differ by the rotation itself.
  double worst = 0, sum = 0;
  int n = 0;
  for (double x = -8; x <= 8; x += 4) {
    for (double y = -4; y <= 4; y += 4) {
      const double zu = ma.upper_surface_z(x, y), zl = ma.lower_surface_z(x, y);
      for (double t = 0; t <= 1.0; t += 0.25) {
        const Eigen::Vector3d p = ma.anat_to_image({x, y, zl + t * (zu - zl)});
        worst = std::max(worst, std::abs(fa.at(p) - fb.at(p)));
        sum += std::abs(fa.at(p) - fb.at(p));
        ++n;
      }
    }
  }
  EXPECT_GT(n, 50);
  std::printf("F_v straight vs oblique volume: mean |difference| %.4f, worst %.4f over %d points\n",
              sum / n, worst, n);
  EXPECT_LT(sum / n, 0.02);
  EXPECT_LT(worst, 0.12) << "F_v differs by " << worst
                         << " between the straight and the oblique volume";
}

TEST(VirtualForce, TheFieldForManyPointsEqualsSamplingEachPoint) {
  imaging::PhantomOptions po;
  po.fov_mm = Eigen::Vector3d(40, 40, 34);
  po.spacing_mm = Eigen::Vector3d(0.3, 0.3, 0.5);  // anisotropic: the disc taps differ per plane
  const imaging::PhantomModel model(po);
  const auto volume = imaging::generate_phantom(model);
  const VirtualForce f(volume, {});
  ASSERT_TRUE(f.axis_aligned());
  std::vector<Eigen::Vector3d> points;
  for (double x = -10; x <= 10; x += 0.37)
    for (double y = -6; y <= 6; y += 0.41)
      for (double t = 0; t <= 1.0; t += 0.2)
        points.push_back(model.anat_to_image(
            {x, y, model.lower_surface_z(x, y) + t * model.lamina_thickness_mm(x, y)}));
  const auto field = f.at(points, 2, false);
  const auto direct = f.at(points, 2, true);
  double worst = 0;
  for (std::size_t i = 0; i < points.size(); ++i)
    worst = std::max(worst, std::abs(field[i] - direct[i]));
  EXPECT_LT(worst, 1e-5) << "over " << points.size() << " points";
}
