// Automatic fiducial localisation in the phantom and matching to the block model.
#include <gtest/gtest.h>

#include <cstdio>

#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/errors.hpp"
#include "lamina/registration/fiducials.hpp"

namespace lamina::registration {
namespace {

Points model_points(const imaging::PhantomModel& model) {
  const auto balls = model.ball_centres_marker_mm();
  return Points(balls.begin(), balls.end());
}

void expect_found_at_ground_truth(const imaging::PhantomOptions& options, const char* label) {
  const imaging::PhantomModel model(options);
  const imaging::Volume volume = imaging::generate_phantom(model);
  const LocatedFiducials found = locate_block_fiducials(volume, model_points(model));
  const auto truth = model.ball_centres_image_mm();
  ASSERT_EQ(found.match.image_mm.size(), 6u);
  double worst = 0.0;
  std::printf("%s: %zu candidates, %zu rejected components, fit RMS %.4f mm\n", label,
              found.detection.candidates.size(), found.detection.rejected.size(),
              found.match.fit.fre_mm);
  for (std::size_t k = 0; k < 6; ++k) {
    const double error = (found.match.image_mm[k] - truth[k]).norm();
    worst = std::max(worst, error);
    std::printf("  ball %zu: error %.4f mm (peak %.0f HU)\n", k, error,
                found.detection.candidates[found.match.candidate_of_model[k]].peak_hu);
    EXPECT_LT(error, 0.1) << label << ", ball " << k;
  }
  // The block pose in the image follows from the match.
  const Eigen::Matrix4d T_diff = found.match.fit.T_target_source.matrix() - model.T_image_markerR();
  const double translation_error = T_diff.block<3, 1>(0, 3).norm();
  const double rotation_error = T_diff.block<3, 3>(0, 0).cwiseAbs().maxCoeff();
  EXPECT_LT(translation_error, 0.1) << label;
  EXPECT_LT(rotation_error, 0.01) << label;
}

TEST(Fiducials, FoundInThePhantomWithinTenthOfMillimetre) {
  expect_found_at_ground_truth(imaging::PhantomOptions{}, "phantom 0.3 mm");
}

TEST(Fiducials, FoundInAnObliqueAnisotropicPhantom) {
  imaging::PhantomOptions options;
  options.spacing_mm = Eigen::Vector3d(0.3, 0.35, 0.45);
  options.direction = imaging::rotation_about_axis(Eigen::Vector3d(1.0, 2.0, 0.5), 23.0);
  options.seed = 7;
  expect_found_at_ground_truth(options, "oblique anisotropic 0.3 x 0.35 x 0.45 mm");
}

TEST(Fiducials, FoundDespiteMetalStreaks) {
  imaging::PhantomOptions options;
  options.metal_streaks = true;
  options.spacing_mm = Eigen::Vector3d::Constant(0.5);
  expect_found_at_ground_truth(options, "0.5 mm with metal streaks");
}

TEST(Fiducials, LargeBrightObjectIsRejectedAndNotABall) {
  imaging::Volume volume({40, 40, 40}, Eigen::Vector3d::Constant(0.5), Eigen::Vector3d::Zero(),
                         Eigen::Matrix3d::Identity(), std::int16_t{-80});
  for (std::uint32_t k = 16; k < 24; ++k) volume(20, 20, k) = 3000;  // a 4 mm pin (1 mm^3)
  volume(5, 5, 5) = 3000;                                            // a one-voxel speck
  const FiducialDetection d = detect_fiducials(volume);
  ASSERT_EQ(d.rejected.size(), 1u);
  EXPECT_NE(d.rejected[0].reason.find("not compact"), std::string::npos) << d.rejected[0].reason;
  ASSERT_EQ(d.candidates.size(), 1u);
  EXPECT_LT((d.candidates[0].position_image_mm - Eigen::Vector3d(2.5, 2.5, 2.5)).norm(), 1e-9);
}

TEST(FiducialMatching, ExtraCandidatesAreToleratedAndOrderIsFound) {
  const imaging::PhantomModel model;
  const Points block = model_points(model);
  const auto truth = model.ball_centres_image_mm();
  // Shuffled, plus two spurious bright specks.
  Points candidates{truth[3], truth[0], Eigen::Vector3d(30, 2, 1),   truth[5],
                    truth[1], truth[4], Eigen::Vector3d(14, -3, 40), truth[2]};
  const FiducialMatch match = match_fiducials(candidates, block);
  const std::vector<std::size_t> expected{1, 4, 7, 0, 5, 3};
  EXPECT_EQ(match.candidate_of_model, expected);
  EXPECT_LT(match.fit.fre_mm, 1e-9);
}

TEST(FiducialMatching, RefusesMissingBallsAndAmbiguousPatterns) {
  const imaging::PhantomModel model;
  const Points block = model_points(model);
  const auto truth = model.ball_centres_image_mm();
  try {
    match_fiducials(Points(truth.begin(), truth.begin() + 5), block);
    FAIL() << "five balls accepted";
  } catch (const RegistrationError& e) {
    EXPECT_EQ(e.field(), "fiducials");
    EXPECT_NE(std::string(e.what()).find("found 5"), std::string::npos) << e.what();
  }
  // A symmetric block (rectangle plus its centre line) has two equally good assignments.
  const Points symmetric{{0, 0, 0}, {10, 0, 0}, {10, 20, 0}, {0, 20, 0}, {5, 10, 6}};
  try {
    match_fiducials(symmetric, symmetric);
    FAIL() << "ambiguous match accepted";
  } catch (const RegistrationError& e) {
    EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos) << e.what();
  }
  // Wrong geometry altogether.
  Points wrong(truth.begin(), truth.end());
  wrong[2] += Eigen::Vector3d(3.0, 0.0, 0.0);
  EXPECT_THROW(match_fiducials(wrong, block), RegistrationError);
}

}  // namespace
}  // namespace lamina::registration
