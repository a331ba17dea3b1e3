// Tool offset / pivot calibration (METHOD §4, Eq. 3-6).
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>

#include "lamina/registration/errors.hpp"
#include "lamina/registration/pivot.hpp"

namespace lamina::registration {
namespace {

constexpr double kPi = 3.14159265358979323846;
const Eigen::Vector3d kTipInFlange(2.0, -3.0, 180.0);  // t_EG: a bit 180 mm out of the flange
const Eigen::Vector3d kPivotInRobot(420.0, -110.0, 60.0);

// Flange pointing down (pi about x), tilted about a horizontal axis that turns by 360/n
// between poses, by a tilt that varies around `tilt_deg` (or exactly tilt_deg when
// `same_tilt`), with a spin about the tool axis: the way one drags the arm in free drive
// around the calibration tip (paper Fig. 5).
std::vector<ToolPoseSample> pivot_poses(int n, double tilt_deg, std::mt19937_64* rng,
                                        double noise_sigma_mm, bool same_tilt = false) {
  const double tilt_scale[6] = {0.5, 1.15, 0.8, 1.35, 0.65, 1.0};
  std::vector<ToolPoseSample> poses;
  std::normal_distribution<double> noise(0.0, noise_sigma_mm);
  for (int i = 0; i < n; ++i) {
    const double az = 2.0 * kPi * i / n;
    const Eigen::Vector3d tilt_axis(std::cos(az), std::sin(az), 0.0);
    ToolPoseSample s;
    const double tilt = same_tilt ? tilt_deg : tilt_deg * tilt_scale[i % 6];
    s.R_ref_tool = Eigen::AngleAxisd(tilt * kPi / 180.0, tilt_axis).toRotationMatrix() *
                   Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX()).toRotationMatrix() *
                   Eigen::AngleAxisd((i % 2 ? 25.0 : -20.0) * kPi / 180.0, Eigen::Vector3d::UnitZ())
                       .toRotationMatrix();
    s.p_tool_in_ref_mm = kPivotInRobot - s.R_ref_tool * kTipInFlange;
    if (rng) s.p_tool_in_ref_mm += Eigen::Vector3d(noise(*rng), noise(*rng), noise(*rng));
    poses.push_back(s);
  }
  return poses;
}

TEST(Pivot, ExactFromNoiseFreePosesBothMethods) {
  const auto poses = pivot_poses(6, 30.0, nullptr, 0.0);
  const PivotCalibration ls = calibrate_pivot(poses, PivotMethod::kLeastSquares);
  EXPECT_LT((ls.t_tool_tip_mm - kTipInFlange).norm(), 1e-9);
  EXPECT_LT((ls.pivot_in_ref_mm - kPivotInRobot).norm(), 1e-9);
  EXPECT_LT(ls.residual_rms_mm, 1e-9);
  const PivotCalibration it = calibrate_pivot(poses, PivotMethod::kSphereIteration);
  EXPECT_TRUE(it.converged) << it.iterations << " iterations";
  EXPECT_LT((it.t_tool_tip_mm - kTipInFlange).norm(), 1e-4);
  EXPECT_LT(it.residual_rms_mm, 1e-4);
}

TEST(Pivot, SixPosesWithNoiseWithinTenthOfMillimetreAndMethodsCompared) {
  // 0.05 mm per-axis noise on the flange positions (UR5 repeatability is +/-0.1 mm; a careful
  // free-drive calibration at rest averages several readings). 1000 sets of six poses.
  std::mt19937_64 rng(20240611);
  const int trials = 1000;
  double sum2_ls = 0.0, sum2_it = 0.0, max_ls = 0.0, max_it = 0.0, res_ls = 0.0, res_it = 0.0;
  int not_converged = 0, iterations = 0;
  for (int t = 0; t < trials; ++t) {
    const auto poses = pivot_poses(6, 30.0, &rng, 0.05);
    const PivotCalibration ls = calibrate_pivot(poses, PivotMethod::kLeastSquares);
    const PivotCalibration it = calibrate_pivot(poses, PivotMethod::kSphereIteration);
    const double e_ls = (ls.t_tool_tip_mm - kTipInFlange).norm(),
                 e_it = (it.t_tool_tip_mm - kTipInFlange).norm();
    sum2_ls += e_ls * e_ls;
    sum2_it += e_it * e_it;
    max_ls = std::max(max_ls, e_ls);
    max_it = std::max(max_it, e_it);
    res_ls += ls.residual_rms_mm;
    res_it += it.residual_rms_mm;
    not_converged += it.converged ? 0 : 1;
    iterations += it.iterations;
    if (t == 0) {
      EXPECT_LT(e_ls, 0.1) << "first (fixed-seed) set";
      EXPECT_LT(e_it, 0.1) << "first (fixed-seed) set";
      std::printf(
          "pose diversity of the six poses: max Jaccard %.3f (relative to mean), min pair angle "
          "%.1f deg, "
          "condition number %.2f\n",
          ls.diversity.max_jaccard, ls.diversity.min_pair_angle_deg, ls.diversity.condition_number);
    }
  }
  const double rms_ls = std::sqrt(sum2_ls / trials), rms_it = std::sqrt(sum2_it / trials);
  std::printf(
      "\nTool offset from 6 poses, 0.05 mm noise per axis, %d trials (true t_EG = [2, -3, 180] "
      "mm)\n",
      trials);
  std::printf("%-18s %14s %14s %18s %12s\n", "method", "RMS tip err mm", "max tip err mm",
              "mean residual mm", "iterations");
  std::printf("%-18s %14.4f %14.4f %18.4f %12s\n", "least_squares", rms_ls, max_ls, res_ls / trials,
              "-");
  std::printf("%-18s %14.4f %14.4f %18.4f %12.0f\n\n", "sphere_iteration", rms_it, max_it,
              res_it / trials, double(iterations) / trials);
  // The requirement is on the default (least squares). The paper's iteration uses only the
  // positions, i.e. fits a sphere to a ~60 degree cap, which amplifies the same noise several
  // times more: it is reported, and must not beat least squares.
  EXPECT_LT(rms_ls, 0.1);
  EXPECT_LT(rms_ls, rms_it);
  EXPECT_LT(rms_it, 1.0);
  EXPECT_EQ(not_converged, 0);
  // The least-squares solution minimises exactly the residual both report; the iteration
  // cannot beat it.
  EXPECT_LE(res_ls, res_it + 1e-9);
}

TEST(Pivot, JaccardRelativeToMeanDoesNotDependOnTheBaseFrame) {
  // Why the default evaluates Eq. 3 relative to the mean orientation: on the rotation vectors
  // in the base frame (the paper's literal reading) the same physical poses score differently
  // depending on how the robot base happens to be oriented.
  PivotOptions literal;
  literal.jaccard_relative_to_mean = false;
  const auto poses = pivot_poses(6, 30.0, nullptr, 0.0);
  auto turned = poses;  // the same poses seen from a base frame turned by 100 degrees
  const Eigen::Matrix3d Q =
      Eigen::AngleAxisd(100.0 * kPi / 180.0, Eigen::Vector3d(1, 1, 0).normalized())
          .toRotationMatrix();
  for (auto& s : turned) {
    s.R_ref_tool = Q * s.R_ref_tool;
    s.p_tool_in_ref_mm = Q * s.p_tool_in_ref_mm;
  }
  const double literal_a = assess_pose_diversity(poses, literal).max_jaccard;
  const double literal_b = assess_pose_diversity(turned, literal).max_jaccard;
  const double relative_a = assess_pose_diversity(poses).max_jaccard;
  const double relative_b = assess_pose_diversity(turned).max_jaccard;
  std::printf(
      "max Jaccard of one pose set, base frame: %.3f vs %.3f after turning the base; relative to "
      "the mean: "
      "%.3f vs %.3f\n",
      literal_a, literal_b, relative_a, relative_b);
  EXPECT_GT(std::abs(literal_a - literal_b), 0.005);
  EXPECT_NEAR(relative_a, relative_b, 1e-9);
  // Two poses 15 degrees apart, both pointing down: the literal reading calls them ~identical.
  const Eigen::Vector3d u1 = Eigen::AngleAxisd(poses[0].R_ref_tool).angle() *
                             Eigen::AngleAxisd(poses[0].R_ref_tool).axis();
  const Eigen::Matrix3d R2 =
      Eigen::AngleAxisd(15.0 * kPi / 180.0, Eigen::Vector3d::UnitY()) * poses[0].R_ref_tool;
  const Eigen::Vector3d u2 = Eigen::AngleAxisd(R2).angle() * Eigen::AngleAxisd(R2).axis();
  std::printf("base-frame Jaccard of two flange-down poses 15 deg apart: %.3f\n",
              generalised_jaccard(u1, u2));
  EXPECT_GT(generalised_jaccard(u1, u2), 0.95);
  EXPECT_NEAR(generalised_jaccard({1, 2, 3}, {1, 2, 3}), 1.0, 1e-15);
  EXPECT_NEAR(generalised_jaccard({1, 0, 0}, {0, 1, 0}), 0.0, 1e-15);
  EXPECT_NEAR(generalised_jaccard({1, 0, 0}, {2, 0, 0}), 2.0 / 3.0, 1e-15);
}

TEST(Pivot, SphereIterationRefusesCoCircularPositionsLeastSquaresDoesNot) {
  // Every pose tilted by the same 30 degrees: the flange positions lie on one circle.
  const auto poses = pivot_poses(6, 30.0, nullptr, 0.0, /*same_tilt=*/true);
  EXPECT_LT((calibrate_pivot(poses).t_tool_tip_mm - kTipInFlange).norm(), 1e-9);
  try {
    calibrate_pivot(poses, PivotMethod::kSphereIteration);
    FAIL() << "co-circular positions accepted by the sphere iteration";
  } catch (const RegistrationError& e) {
    EXPECT_NE(std::string(e.what()).find("coplanar"), std::string::npos) << e.what();
  }
}

std::string refusal(const std::vector<ToolPoseSample>& poses) {
  try {
    calibrate_pivot(poses);
  } catch (const RegistrationError& e) {
    EXPECT_EQ(e.field(), "poses");
    return e.what();
  }
  return "accepted";
}

TEST(Pivot, RefusesTooFewSimilarDegenerateAndNonFinitePoses) {
  auto poses = pivot_poses(6, 30.0, nullptr, 0.0);
  EXPECT_NE(refusal({poses.begin(), poses.begin() + 3}).find("at least 4"), std::string::npos);

  auto similar = poses;
  similar[3] = similar[2];
  similar[3].R_ref_tool =
      Eigen::AngleAxisd(1.0 * kPi / 180.0, Eigen::Vector3d::UnitY()) * similar[2].R_ref_tool;
  similar[3].p_tool_in_ref_mm = kPivotInRobot - similar[3].R_ref_tool * kTipInFlange;
  const std::string why = refusal(similar);
  EXPECT_TRUE(why.find("too similar") != std::string::npos ||
              why.find("differ by only") != std::string::npos)
      << why;

  // Every pose a rotation about the same (vertical) axis: the tip is unobservable along it.
  std::vector<ToolPoseSample> one_axis;
  for (int i = 0; i < 6; ++i) {
    ToolPoseSample s;
    s.R_ref_tool = Eigen::AngleAxisd(i * 40.0 * kPi / 180.0, Eigen::Vector3d::UnitZ()) *
                   Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitX());
    s.p_tool_in_ref_mm = kPivotInRobot - s.R_ref_tool * kTipInFlange;
    one_axis.push_back(s);
  }
  EXPECT_NE(refusal(one_axis).find("ill-conditioned"), std::string::npos) << refusal(one_axis);

  auto nan = poses;
  nan[1].p_tool_in_ref_mm.y() = std::nan("");
  EXPECT_NE(refusal(nan).find("non-finite"), std::string::npos);

  auto not_rotation = poses;
  not_rotation[0].R_ref_tool(0, 0) *= 1.5;
  EXPECT_NE(refusal(not_rotation).find("not a rotation"), std::string::npos);

  EXPECT_THROW(pivot_method_from_string("svd"), RegistrationError);
}

}  // namespace
}  // namespace lamina::registration
