#include "lamina/registration/quality.hpp"

#include <Eigen/Eigenvalues>

#include <cmath>

#include "lamina/registration/errors.hpp"

namespace lamina::registration {

namespace {
void check_fle(double fle_rms_mm) {
  if (!std::isfinite(fle_rms_mm) || fle_rms_mm < 0.0) {
    throw RegistrationError("fle_mm",
                            "must be a finite number >= 0, got " + std::to_string(fle_rms_mm));
  }
}
}  // namespace

TrePrediction predict_tre(const Points& fiducials, const Eigen::Vector3d& target_mm,
                          double fle_rms_mm, const PointSetLimits& limits) {
  check_point_set(fiducials, "fiducials", limits);
  check_fle(fle_rms_mm);
  if (!target_mm.allFinite()) throw RegistrationError("target_mm", "has a non-finite coordinate");
  const double n = static_cast<double>(fiducials.size());
  Eigen::Vector3d c = Eigen::Vector3d::Zero();
  for (const auto& p : fiducials) c += p;
  c /= n;
  Eigen::Matrix3d scatter = Eigen::Matrix3d::Zero();
  for (const auto& p : fiducials) scatter += (p - c) * (p - c).transpose();
  const Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> eig(scatter / n);
  const Eigen::Vector3d r = target_mm - c;
  TrePrediction out;
  double sum = 0.0;
  for (int k = 0; k < 3; ++k) {
    const Eigen::Vector3d axis = eig.eigenvectors().col(k);
    // Squared distance from axis k: what is left of the vector after removing its component
    // along the axis. For the fiducials, averaged: the variances along the two other axes.
    const double d2 = r.squaredNorm() - std::pow(r.dot(axis), 2);
    const double f2 = eig.eigenvalues().sum() - eig.eigenvalues()[k];
    out.d_mm[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, d2));
    out.f_mm[static_cast<std::size_t>(k)] = std::sqrt(std::max(0.0, f2));
    sum += d2 / f2;  // f2 > 0: check_point_set refused collinear sets
  }
  out.tre_rms_mm = std::sqrt(fle_rms_mm * fle_rms_mm / n * (1.0 + sum / 3.0));
  return out;
}

double expected_fre_rms_mm(std::size_t fiducial_count, double fle_rms_mm) {
  check_fle(fle_rms_mm);
  if (fiducial_count < 3) throw RegistrationError("fiducials", "needs at least 3 points");
  return fle_rms_mm * std::sqrt(1.0 - 2.0 / static_cast<double>(fiducial_count));
}

double expected_fre_mean_mm(std::size_t fiducial_count, double fle_rms_mm) {
  check_fle(fle_rms_mm);
  if (fiducial_count < 3) throw RegistrationError("fiducials", "needs at least 3 points");
  const double n = static_cast<double>(fiducial_count);
  const double dof = 3.0 * n - 6.0;
  const double sigma = fle_rms_mm / std::sqrt(3.0);
  const double mean_chi =
      std::sqrt(2.0) * std::exp(std::lgamma((dof + 1.0) / 2.0) - std::lgamma(dof / 2.0));
  return sigma / std::sqrt(n) * mean_chi;
}

}  // namespace lamina::registration
