#include "lamina/registration/error_budget.hpp"

#include <algorithm>
#include <cmath>

#include "lamina/core/errors.hpp"
#include "lamina/registration/quality.hpp"
#include "lamina/registration/touch_registration.hpp"

namespace lamina::registration {

namespace {

void require(bool ok, const char* what) {
  if (!ok) throw core::InvalidArgument(what);
}

}  // namespace

ImageTrackerBudget image_tracker_budget(const Points& image_fiducials_mm,
                                        const Eigen::Vector3d& target_image_mm, double fit_fre_mm,
                                        double tracker_noise_mm, std::size_t frames) {
  require(image_fiducials_mm.size() >= 3, "the budget needs at least three fiducials");
  require(std::isfinite(fit_fre_mm) && fit_fre_mm >= 0, "fit FRE must be finite and >= 0");
  require(std::isfinite(tracker_noise_mm) && tracker_noise_mm >= 0, "tracker noise must be >= 0");
  require(frames >= 1, "frames must be at least 1");
  ImageTrackerBudget b;
  const double n = static_cast<double>(image_fiducials_mm.size());
  // E[FRE^2] = (1 - 2/N) FLE^2: the FLE the fit's own residuals imply (N = 3 gives no estimate:
  // the fit is exact; take the FRE itself then).
  b.image_fle_mm = n > 3 ? fit_fre_mm / std::sqrt(1.0 - 2.0 / n) : fit_fre_mm;
  b.image_part_mm = predict_tre(image_fiducials_mm, target_image_mm, b.image_fle_mm).tre_rms_mm;
  b.tracker_part_mm = std::sqrt(2.0) * tracker_noise_mm / std::sqrt(static_cast<double>(frames));
  b.tre_mm = std::hypot(b.image_part_mm, b.tracker_part_mm);
  return b;
}

TouchBudget touch_budget(const Points& stations_tracker_mm,
                         const Eigen::Vector3d& target_tracker_mm, double tracker_noise_mm,
                         double mean_frames_per_station, double touch_fle_mm,
                         double robot_repeatability_mm, double probe_tip_sd_mm) {
  require(stations_tracker_mm.size() >= 3, "the budget needs at least three stations");
  for (double v : {tracker_noise_mm, touch_fle_mm, robot_repeatability_mm, probe_tip_sd_mm})
    require(std::isfinite(v) && v >= 0, "budget terms must be finite and >= 0");
  require(mean_frames_per_station >= 1, "frames per station must be at least 1");
  TouchBudget b;
  const double averaged = 2.0 * tracker_noise_mm * tracker_noise_mm / mean_frames_per_station;
  b.station_fle_mm = std::sqrt(averaged + touch_fle_mm * touch_fle_mm +
                               robot_repeatability_mm * robot_repeatability_mm);
  b.stations_part_mm =
      predict_tre(stations_tracker_mm, target_tracker_mm, b.station_fle_mm).tre_rms_mm;
  b.probe_tip_part_mm = std::sqrt(3.0) * probe_tip_sd_mm;
  b.tre_mm = std::hypot(b.stations_part_mm, b.probe_tip_part_mm);
  return b;
}

TouchBudget touch_budget_with_bit(const Points& stations_tracker_mm,
                                  const std::vector<Eigen::Matrix3d>& tool_rotations,
                                  const Eigen::Isometry3d& T_robot_tracker,
                                  const Eigen::Matrix3d& tool_rotation_at_cut,
                                  const Eigen::Vector3d& target_tracker_mm, double tracker_noise_mm,
                                  double mean_frames_per_station, double touch_fle_mm,
                                  double robot_repeatability_mm, double probe_tip_sd_mm) {
  // The station FLE and the probe tip's part as without the bit.
  TouchBudget b =
      touch_budget(stations_tracker_mm, target_tracker_mm, tracker_noise_mm,
                   mean_frames_per_station, touch_fle_mm, robot_repeatability_mm, probe_tip_sd_mm);
  const Eigen::Matrix<double, 9, 9> covariance =
      joint_touch_unit_covariance(stations_tracker_mm, tool_rotations, T_robot_tracker) *
      (b.station_fle_mm * b.station_fle_mm / 3.0);
  const Eigen::Vector3d x = T_robot_tracker.linear() * target_tracker_mm;
  Eigen::Matrix<double, 3, 9> A;
  A.block<3, 3>(0, 0) << 0, x.z(), -x.y(), -x.z(), 0, x.x(), x.y(), -x.x(), 0;  // -[R x]x
  A.block<3, 3>(0, 3).setIdentity();
  A.block<3, 3>(0, 6) = -tool_rotation_at_cut;
  b.stations_part_mm = std::sqrt(std::max(0.0, (A * covariance * A.transpose()).trace()));
  b.tre_mm = std::hypot(b.stations_part_mm, b.probe_tip_part_mm);
  return b;
}

}  // namespace lamina::registration
