// The simulator's grinding model: bone under the swept burr is removed, nothing else; the force
// grows with removal rate and density and pushes the tool back out of the bone.
#include <gtest/gtest.h>

#include <iostream>

#include "bone_slab.hpp"
#include "grinding_model.hpp"
#include "ur5_kinematics.hpp"

using lamina::sim::ur5::GrindingModel;
using lamina::sim::ur5::GrindingParams;

namespace {
using lamina::testing::bone_slab;
Eigen::Matrix4d T_robot_image() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topRightCorner<3, 1>() = Eigen::Vector3d(400, -10, 0);
  return T;
}
// Robot-frame metres of an image point in mm.
Eigen::Vector3d robot_m(const Eigen::Vector3d& image_mm) {
  return (image_mm + Eigen::Vector3d(400, -10, 0)) / 1000.0;
}

double run_groove(GrindingModel& g, double speed_mm_s, double* peak_force = nullptr,
                  Eigen::Vector3d* force_dir = nullptr) {
  const double dt = 0.002;
  Eigen::Vector3d prev = robot_m({3, 10, 9.5});
  const double length_mm = 10;
  const int steps = static_cast<int>(length_mm / speed_mm_s / dt);
  // Mean force over the second half of the groove (steady cutting, after the start, where the
  // ball appears embedded in the bone at once).
  double sum = 0;
  int count = 0;
  for (int n = 1; n <= steps; ++n) {
    const Eigen::Vector3d now = robot_m({3 + length_mm * n / steps, 10, 9.5});
    g.step(prev, now, dt);
    prev = now;
    if (n > steps / 2) {
      sum += g.force_robot_n().norm();
      ++count;
      if (force_dir) *force_dir = g.force_robot_n().normalized();
    }
  }
  if (peak_force) *peak_force = sum / count;
  return g.removed_mass_mg();
}
}  // namespace

TEST(Grinding, RemovesExactlyTheBoneTheBallSweeps) {
  GrindingParams p;
  p.burr_radius_mm = 1.5;
  auto vol = bone_slab(1000);
  GrindingModel g(vol, T_robot_image(), p);
  run_groove(g, 2.0);
  EXPECT_GT(g.removed_voxels(), 0u);
  std::uint64_t removed = 0;
  for (std::uint32_t k = 0; k < 40; ++k)
    for (std::uint32_t j = 0; j < 40; ++j)
      for (std::uint32_t i = 0; i < 40; ++i) {
        const Eigen::Vector3d c(0.5 * i, 0.5 * j, 0.5 * k);
        // Distance from the voxel centre to the swept segment.
        const double x = std::clamp(c.x(), 3.0, 13.0);
        const double d = (c - Eigen::Vector3d(x, 10, 9.5)).norm();
        const std::int16_t hu = (*vol)(i, j, k);
        if (k < 20 && d <= 1.5 - 1e-9) {
          EXPECT_EQ(hu, -1000) << i << "," << j << "," << k;
        }
        if (d > 1.5 + 1e-9) {
          EXPECT_NE(hu, -1000) << "voxel outside the burr removed: " << i << "," << j << "," << k;
        }
        if (hu == -1000) ++removed;
      }
  EXPECT_EQ(removed, g.removed_voxels());
  const double expected_mass =
      static_cast<double>(removed) * 0.125 * 2.0;  // rho(1000 HU) = 2 mg/mm^3
  EXPECT_NEAR(g.removed_mass_mg(), expected_mass, 1e-9);
}

TEST(Grinding, ForceGrowsWithRemovalRateAndDensityAndPushesBack) {
  GrindingParams p;
  double slow = 0, fast = 0, dense = 0;
  Eigen::Vector3d dir;
  {
    GrindingModel g(bone_slab(600), T_robot_image(), p);
    run_groove(g, 1.0, &slow);
  }
  {
    GrindingModel g(bone_slab(600), T_robot_image(), p);
    run_groove(g, 4.0, &fast, &dir);
  }
  {
    GrindingModel g(bone_slab(1400), T_robot_image(), p);
    run_groove(g, 4.0, &dense);
  }
  EXPECT_GT(slow, 0.0);
  std::cout << "steady grinding force: 1 mm/s " << slow << " N, 4 mm/s " << fast
            << " N, 4 mm/s dense " << dense << " N\n";
  EXPECT_NEAR(fast / slow, 4.0, 0.8)
      << "four times the feed removes four times the mass per second";
  EXPECT_NEAR(dense / fast, 2.4 / 1.6, 0.15) << "rho(1400 HU) / rho(600 HU)";
  // Moving along +x through bone below: the force points back (-x) and up (+z).
  EXPECT_LT(dir.x(), 0.0);
  EXPECT_GT(dir.z(), 0.0);
  // Out of the bone, the force decays.
  GrindingModel g(bone_slab(600), T_robot_image(), p);
  run_groove(g, 4.0);
  for (int n = 0; n < 200; ++n) g.step(robot_m({13, 10, 9.5}), robot_m({13, 10, 9.5}), 0.002);
  EXPECT_LT(g.force_robot_n().norm(), 1e-3);
}

// A slow plunge into dense bone: voxel centres enter the ball in bursts (whole rings at once),
// but the force follows the continuous removal rate pi r^2 v rho k_f instead of spiking (per-cycle
// voxel counting gave peaks of several times the steady force here, above a 150 N protective stop).
TEST(Grinding, SlowPlungeForceHasNoVoxelSpikes) {
  GrindingParams p;
  GrindingModel g(bone_slab(1400), T_robot_image(), p);
  const double dt = 0.002, speed_mm_s = 2.0;
  Eigen::Vector3d prev =
      robot_m({10.1, 10.2, 13.0});  // 1.5 mm above the surface at z = 10 (less r_b)
  double peak = 0, last = 0;
  for (int n = 1; n * dt * speed_mm_s <= 8.0; ++n) {
    const Eigen::Vector3d now = robot_m({10.1, 10.2, 13.0 - n * dt * speed_mm_s});
    g.step(prev, now, dt);
    prev = now;
    peak = std::max(peak, g.force_robot_n().norm());
    last = g.force_robot_n().norm();
  }
  const double continuous =
      M_PI * 1.5 * 1.5 * speed_mm_s * 2.4 * p.force_gain_n_per_mg_s;  // fully immersed
  std::cout << "plunge at 2 mm/s into 1400 HU: peak " << peak << " N, end " << last
            << " N, continuous " << continuous << " N\n";
  EXPECT_NEAR(last, continuous, 0.2 * continuous);
  EXPECT_LT(peak, 1.3 * continuous);
  EXPECT_GT(g.force_robot_n().z(), 0.0) << "pushes the burr back up";
}

TEST(Kinematics, InverseTracksForward) {
  lamina::sim::ur5::Joints q = {0.1, -1.4, 1.6, -1.8, -1.57, 0.2};
  const Eigen::Isometry3d want = lamina::sim::ur5::forward_kinematics(q);
  lamina::sim::ur5::Joints guess = q;
  for (auto& v : guess) v += 0.05;
  double err = 1;
  for (int i = 0; i < 10 && err > 1e-9; ++i)
    err = lamina::sim::ur5::track_inverse_kinematics(want, guess, 4);
  EXPECT_LT(err, 1e-8);
}
