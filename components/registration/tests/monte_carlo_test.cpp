// Monte Carlo check of the FRE / TRE predictions (Fitzpatrick, West & Maurer 1998) for the
// registration block's six balls and a target on the lamina.
#include <gtest/gtest.h>

#include <cstdio>

#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/errors.hpp"
#include "lamina/registration/quality.hpp"
#include "test_util.hpp"

namespace lamina::registration {
namespace {

TEST(MonteCarlo, MeasuredFreAndTreAgreeWithPredictions) {
  const imaging::PhantomModel phantom;
  const auto balls = phantom.ball_centres_image_mm();
  const Points fiducials_image(balls.begin(), balls.end());
  // Planned target: the middle of the left hemilamina, ~20 mm from the block.
  const Eigen::Vector3d target_image = phantom.anat_to_image(Eigen::Vector3d(6.5, 0.0, 7.0));
  const double fle_mm = 0.25;  // RMS 3-D, as for a Polaris Vicra: per-axis sigma 0.25 / sqrt(3)
  std::mt19937_64 rng(1998);
  const Eigen::Isometry3d T_tracker_image = test::random_rigid(rng, 200.0);
  const Points fiducials_tracker = transform_points(T_tracker_image, fiducials_image);
  const Eigen::Vector3d target_tracker = T_tracker_image * target_image;

  const int trials = 1000;
  double sum_fre = 0.0, sum_fre2 = 0.0, sum_tre = 0.0, sum_tre2 = 0.0;
  for (int t = 0; t < trials; ++t) {
    // Noise in the tracker-side measurements only, so FLE is the stated 0.25 mm.
    const PairedRegistration reg =
        register_paired_points(fiducials_image, test::add_noise(fiducials_tracker, rng, fle_mm));
    const double tre = (reg.T_target_source * target_image - target_tracker).norm();
    sum_fre += reg.fre_mm;
    sum_fre2 += reg.fre_mm * reg.fre_mm;
    sum_tre += tre;
    sum_tre2 += tre * tre;
  }
  const double mean_fre = sum_fre / trials, rms_fre = std::sqrt(sum_fre2 / trials);
  const double mean_tre = sum_tre / trials, rms_tre = std::sqrt(sum_tre2 / trials);
  const double predicted_fre_mean = expected_fre_mean_mm(6, fle_mm);
  const double predicted_fre_rms = expected_fre_rms_mm(6, fle_mm);
  const TrePrediction tre = predict_tre(fiducials_image, target_image, fle_mm);

  Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
  for (const auto& p : fiducials_image) centroid += p;
  centroid /= 6.0;
  std::printf(
      "\nMonte Carlo, %d trials, 6 block balls, FLE %.2f mm RMS (isotropic), target %.1f mm from "
      "the "
      "fiducial centroid\n",
      trials, fle_mm, (target_image - centroid).norm());
  std::printf("%-10s %12s %12s %12s %10s\n", "quantity", "measured", "predicted", "ratio",
              "statistic");
  std::printf("%-10s %12.4f %12.4f %12.3f %10s\n", "FRE", mean_fre, predicted_fre_mean,
              mean_fre / predicted_fre_mean, "mean");
  std::printf("%-10s %12.4f %12.4f %12.3f %10s\n", "FRE", rms_fre, predicted_fre_rms,
              rms_fre / predicted_fre_rms, "RMS");
  std::printf("%-10s %12.4f %12.4f %12.3f %10s\n", "TRE", rms_tre, tre.tre_rms_mm,
              rms_tre / tre.tre_rms_mm, "RMS");
  std::printf("%-10s %12.4f %12s %12s %10s\n\n", "TRE", mean_tre, "-", "-", "mean");

  // The formulas predict E[FRE^2] and E[TRE^2]: compare RMS with them; the mean FRE with its
  // chi-distribution expectation (2 % lower for six fiducials).
  EXPECT_NEAR(mean_fre / predicted_fre_mean, 1.0, 0.10);
  EXPECT_NEAR(rms_fre / predicted_fre_rms, 1.0, 0.10);
  EXPECT_NEAR(rms_tre / tre.tre_rms_mm, 1.0, 0.10);
  // And the TRE prediction does depend on the target: far targets are worse.
  EXPECT_GT(
      predict_tre(fiducials_image, target_image + Eigen::Vector3d(0, 0, 100), fle_mm).tre_rms_mm,
      2.0 * tre.tre_rms_mm);
}

TEST(Quality, PredictionsRefuseBadInput) {
  const Points ok{{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {3, 3, 8}};
  EXPECT_THROW(predict_tre(ok, Eigen::Vector3d(0, std::nan(""), 0), 0.25), RegistrationError);
  EXPECT_THROW(predict_tre(ok, Eigen::Vector3d::Zero(), -1.0), RegistrationError);
  EXPECT_THROW(predict_tre(Points{{0, 0, 0}, {1, 1, 1}}, Eigen::Vector3d::Zero(), 0.25),
               RegistrationError);
  EXPECT_THROW(expected_fre_rms_mm(2, 0.25), RegistrationError);
  // At the centroid of an isotropic configuration TRE = FLE / sqrt(N).
  const Points cube{{1, 1, 1},  {1, 1, -1},  {1, -1, 1},  {1, -1, -1},
                    {-1, 1, 1}, {-1, 1, -1}, {-1, -1, 1}, {-1, -1, -1}};
  EXPECT_NEAR(predict_tre(cube, Eigen::Vector3d::Zero(), 0.3).tre_rms_mm, 0.3 / std::sqrt(8.0),
              1e-12);
}

}  // namespace
}  // namespace lamina::registration
