// The registration chain's error budget (METHOD §4, Eq. 9; issue 22 step 5): each stage's
// predicted TRE at the target, from what the stage measured and the devices' noise, and the
// chain's. First order, independent stages, errors added in quadrature.
//
// Image to tracker (the block): the image side localises each ball with an FLE estimated from
// the fit itself (FRE / sqrt(1 - 2/N), the inverse of expected_fre_rms_mm), spread over the
// balls by Fitzpatrick-West-Maurer; the tracker side is one rigid pose of M_R relative to M_B,
// averaged over `frames` tracker frames, whose error moves every ball alike: sqrt(2) x the
// tracker's per-marker noise / sqrt(frames), not reduced by the ball count.
//
// Tracker to robot (the touches): each station's FLE is the probe relative to M_B averaged
// over its frames (sqrt(2) x noise / sqrt(frames)), the touch itself (how squarely a surgeon's
// probe sits on the ball) and the arm's repeatability, spread by FWM over the stations; the
// probe tip's calibration error (sqrt(3) x its predicted 1-sd along the worst direction, an
// upper bound) moves every touch alike (the probe meets the burr from much the same side).
//
// With the bit calibrated by the same touches (tilted stations, touch_registration.hpp) the
// stations' part is the joint fit's first-order covariance carried to the target: T's error
// at the target plus the bit's error turned into R by the cut's tool orientation
// (touch_budget_with_bit); the probe tip's part is unchanged (a common shift of every touch
// is taken up by T's translation alone).
#pragma once

#include <cmath>
#include <cstddef>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

#include "lamina/registration/rigid.hpp"

namespace lamina::registration {

struct ImageTrackerBudget {
  double image_fle_mm = 0;     // estimated from the fit's FRE
  double image_part_mm = 0;    // FWM with image_fle_mm
  double tracker_part_mm = 0;  // the averaged marker pose
  double tre_mm = 0;           // sqrt of the sum of squares
};
ImageTrackerBudget image_tracker_budget(const Points& image_fiducials_mm,
                                        const Eigen::Vector3d& target_image_mm, double fit_fre_mm,
                                        double tracker_noise_mm, std::size_t frames);

struct TouchBudget {
  double station_fle_mm = 0;    // one station's
  double stations_part_mm = 0;  // FWM with station_fle_mm
  double probe_tip_part_mm = 0;
  double tre_mm = 0;
};
TouchBudget touch_budget(const Points& stations_tracker_mm,
                         const Eigen::Vector3d& target_tracker_mm, double tracker_noise_mm,
                         double mean_frames_per_station, double touch_fle_mm,
                         double robot_repeatability_mm, double probe_tip_sd_mm);

TouchBudget touch_budget_with_bit(const Points& stations_tracker_mm,
                                  const std::vector<Eigen::Matrix3d>& tool_rotations,
                                  const Eigen::Isometry3d& T_robot_tracker,
                                  const Eigen::Matrix3d& tool_rotation_at_cut,
                                  const Eigen::Vector3d& target_tracker_mm, double tracker_noise_mm,
                                  double mean_frames_per_station, double touch_fle_mm,
                                  double robot_repeatability_mm, double probe_tip_sd_mm);

inline double chain_tre_mm(double image_tracker_mm, double tracker_robot_mm) {
  return std::sqrt(image_tracker_mm * image_tracker_mm + tracker_robot_mm * tracker_robot_mm);
}

}  // namespace lamina::registration
