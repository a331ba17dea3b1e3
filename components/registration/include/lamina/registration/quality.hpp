// Expected registration quality from the fiducial geometry and a fiducial localisation error
// (Fitzpatrick, West & Maurer 1998, "Predicting error in rigid-body point-based registration",
// IEEE TMI 17(5)). Valid to first order for independent, isotropic, identically distributed
// localisation errors; fle_rms_mm is the RMS 3-D magnitude of that error (sqrt(E|e|^2)), i.e.
// per-axis sigma = fle / sqrt(3). When both point sets are noisy, pass the combined
// sqrt(FLE_source^2 + FLE_target^2).
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstddef>

#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

struct TrePrediction {
  double tre_rms_mm = 0.0;       // sqrt(E[TRE^2]) at the target
  std::array<double, 3> d_mm{};  // distance of the target from principal axis k
  std::array<double, 3> f_mm{};  // RMS distance of the fiducials from axis k
};

// TRE^2(r) ~= FLE^2 / N * (1 + 1/3 * sum_k d_k^2 / f_k^2), principal axes of the centred
// fiducial configuration (in the frame the target is given in). Checks the set like
// check_point_set (field "fiducials") and refuses a non-finite target or FLE < 0.
TrePrediction predict_tre(const Points& fiducials, const Eigen::Vector3d& target_mm,
                          double fle_rms_mm, const PointSetLimits& limits = {});

// sqrt(E[FRE^2]) = sqrt(1 - 2/N) * FLE  (FRE = RMS over the N fiducials of one registration).
double expected_fre_rms_mm(std::size_t fiducial_count, double fle_rms_mm);

// E[FRE] over registrations. For isotropic Gaussian FLE, N * FRE^2 / sigma^2 is chi-square
// with 3N - 6 degrees of freedom (sigma = per-axis SD), so E[FRE] = sigma / sqrt(N) * E[chi]
// with E[chi_k] = sqrt(2) Gamma((k+1)/2) / Gamma(k/2). For N = 6 this is 2.1 % below the RMS:
// a mean over trials must be compared with this, an RMS over trials with expected_fre_rms_mm.
double expected_fre_mean_mm(std::size_t fiducial_count, double fle_rms_mm);

}  // namespace lamina::registration
