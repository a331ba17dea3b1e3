#include "lamina/registration/error_budget.hpp"

#include <algorithm>
#include <cmath>

#include "lamina/core/errors.hpp"
#include "lamina/registration/quality.hpp"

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

}  // namespace lamina::registration
