// The error budget against Monte Carlo: registrations simulated with the noise the budget
// assumes, their TRE at the target measured against the truth, the RMS over trials compared
// with the prediction (within 10 %, the figure).
#include "lamina/registration/error_budget.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

#include "lamina/registration/touch_registration.hpp"

namespace lamina::registration {
namespace {

Eigen::Vector3d gaussian(std::mt19937& rng, double rms_3d) {
  std::normal_distribution<double> n(0, rms_3d / std::sqrt(3.0));
  return {n(rng), n(rng), n(rng)};
}

TEST(ErrorBudget, ImageTrackerPredictionMatchesMonteCarlo) {
  // The block's six balls (asymmetric, ~20 mm apart) and a target 60 mm away.
  const Points balls = {{0, 0, 0}, {22, 3, 1}, {5, 18, 4}, {-9, 7, 15}, {14, 14, 11}, {3, -6, 9}};
  const Eigen::Vector3d target(40, 35, -25);
  const double image_fle = 0.05, noise = 0.25;
  const std::size_t frames = 20;
  std::mt19937 rng(3);
  double sum_tre2 = 0, sum_fre2 = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    Points seen_image, tracker;
    // One rigid error of the averaged marker pose (translation) moves every tracker ball alike.
    const Eigen::Vector3d rigid = gaussian(rng, std::sqrt(2.0) * noise / std::sqrt(double(frames)));
    for (const auto& b : balls) {
      seen_image.push_back(b + gaussian(rng, image_fle));
      tracker.push_back(b + rigid);
    }
    const auto fit = register_paired_points(seen_image, tracker);
    sum_tre2 += (fit.T_target_source * target - target).squaredNorm();
    sum_fre2 += fit.fre_mm * fit.fre_mm;
  }
  const double observed = std::sqrt(sum_tre2 / trials);
  // The budget's image FLE comes from the FRE: give it the RMS FRE of the trials.
  const auto b = image_tracker_budget(balls, target, std::sqrt(sum_fre2 / trials), noise, frames);
  EXPECT_NEAR(b.image_fle_mm, image_fle, 0.1 * image_fle);
  EXPECT_NEAR(b.tre_mm, observed, 0.1 * observed) << "predicted " << b.tre_mm;
}

TEST(ErrorBudget, TouchPredictionMatchesMonteCarlo) {
  const Points stations = {{-445, -140, 228}, {-531, -127, 222}, {-544, -65, 279},
                           {-506, -115, 275}, {-455, -72, 221},  {-467, -76, 250},
                           {-485, -82, 272},  {-480, -149, 223}};
  const Eigen::Vector3d target(-487, -109, 190);
  const double noise = 0.25, frames = 15, touch = 0.15, repeat = 0.03, tip_sd = 0.08;
  std::mt19937 rng(5);
  double sum2 = 0;
  const int trials = 4000;
  for (int t = 0; t < trials; ++t) {
    // The probe tip's calibration error: one offset for every touch of this registration.
    const Eigen::Vector3d tip = gaussian(rng, std::sqrt(3.0) * tip_sd);
    Points robot, tracker;
    for (const auto& s : stations) {
      robot.push_back(s + gaussian(rng, repeat));
      tracker.push_back(s + tip + gaussian(rng, std::sqrt(2.0) * noise / std::sqrt(frames)) +
                        gaussian(rng, touch));
    }
    const auto fit = register_paired_points(tracker, robot);
    sum2 += (fit.T_target_source * target - target).squaredNorm();
  }
  const double observed = std::sqrt(sum2 / trials);
  const auto b = touch_budget(stations, target, noise, frames, touch, repeat, tip_sd);
  EXPECT_NEAR(b.tre_mm, observed, 0.1 * observed) << "predicted " << b.tre_mm;
  EXPECT_NEAR(chain_tre_mm(3, 4), 5, 1e-12);
}

}  // namespace
}  // namespace lamina::registration
