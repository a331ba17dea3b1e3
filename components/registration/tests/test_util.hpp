// Shared helpers of the registration tests: seeded random rotations and noise.
#pragma once

#include <Eigen/Geometry>

#include <random>

#include "lamina/registration/rigid.hpp"

namespace lamina::registration::test {

inline Eigen::Isometry3d random_rigid(std::mt19937_64& rng, double translation_mm = 100.0) {
  std::normal_distribution<double> n(0.0, 1.0);
  Eigen::Quaterniond q(n(rng), n(rng), n(rng), n(rng));
  q.normalize();
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.toRotationMatrix();
  T.translation() = Eigen::Vector3d(n(rng), n(rng), n(rng)) * translation_mm;
  return T;
}

// Isotropic Gaussian with the given RMS 3-D magnitude (per-axis sigma = rms / sqrt(3)).
inline Eigen::Vector3d noise_3d(std::mt19937_64& rng, double rms_mm) {
  std::normal_distribution<double> n(0.0, rms_mm / std::sqrt(3.0));
  return {n(rng), n(rng), n(rng)};
}

inline Points add_noise(const Points& points, std::mt19937_64& rng, double rms_mm) {
  Points out = points;
  for (auto& p : out) p += noise_3d(rng, rms_mm);
  return out;
}

}  // namespace lamina::registration::test
