// Paired-point registration, point-set checks, ICP and the chain.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>

#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/chain.hpp"
#include "lamina/registration/errors.hpp"
#include "lamina/registration/icp.hpp"
#include "lamina/registration/rigid.hpp"
#include "test_util.hpp"

namespace lamina::registration {
namespace {

Points block_model() {
  const auto balls = imaging::PhantomModel().ball_centres_marker_mm();
  return Points(balls.begin(), balls.end());
}

TEST(PairedRegistration, RecoversKnownTransformsExactlyFromNoiseFreeData) {
  std::mt19937_64 rng(42);
  const Points source = block_model();
  for (int trial = 0; trial < 200; ++trial) {
    const Eigen::Isometry3d T_true = test::random_rigid(rng, 300.0);
    const Points target = transform_points(T_true, source);
    const PairedRegistration reg = register_paired_points(source, target);
    EXPECT_LT((reg.T_target_source.matrix() - T_true.matrix()).cwiseAbs().maxCoeff(), 1e-9)
        << "trial " << trial;
    EXPECT_LT(reg.fre_mm, 1e-9);
    EXPECT_NEAR(reg.T_target_source.linear().determinant(), 1.0, 1e-12);
  }
}

TEST(PairedRegistration, CoplanarSetsAreFine) {
  const Points source{{0, 0, 0}, {10, 0, 0}, {0, 12, 0}, {7, 9, 0}};
  std::mt19937_64 rng(3);
  const Eigen::Isometry3d T_true = test::random_rigid(rng);
  const PairedRegistration reg = register_paired_points(source, transform_points(T_true, source));
  EXPECT_LT((reg.T_target_source.matrix() - T_true.matrix()).cwiseAbs().maxCoeff(), 1e-9);
}

TEST(PairedRegistration, NeverReturnsAReflection) {
  std::mt19937_64 rng(7);
  const Points source = block_model();
  for (int trial = 0; trial < 50; ++trial) {
    // Mirror the set (x -> -x), then move it: the best orthogonal map is a reflection, and
    // the unfixed Arun method would return it with zero residual.
    const Eigen::Isometry3d T = test::random_rigid(rng);
    Points target;
    for (const auto& p : source) target.push_back(T * Eigen::Vector3d(-p.x(), p.y(), p.z()));
    const PairedRegistration reg = register_paired_points(source, target);
    EXPECT_NEAR(reg.T_target_source.linear().determinant(), 1.0, 1e-9);
    EXPECT_LT((reg.T_target_source.linear().transpose() * reg.T_target_source.linear() -
               Eigen::Matrix3d::Identity())
                  .cwiseAbs()
                  .maxCoeff(),
              1e-9);
    // A mirrored 6-ball block cannot be fitted rigidly: the FRE must show it.
    EXPECT_GT(reg.fre_mm, 0.5);
  }
}

TEST(PairedRegistration, ReflectionFixGivesTheBestRotation) {
  // For a mirrored planar-ish set, the fixed solution must beat random perturbations of it.
  const Points source = block_model();
  Points target;
  for (const auto& p : source) target.push_back(Eigen::Vector3d(p.x(), p.y(), -p.z()));
  const PairedRegistration reg = register_paired_points(source, target);
  std::mt19937_64 rng(11);
  std::normal_distribution<double> n(0.0, 0.02);
  for (int k = 0; k < 200; ++k) {
    Eigen::Isometry3d P = reg.T_target_source;
    P.linear() = Eigen::AngleAxisd(std::abs(n(rng)) + 1e-3,
                                   Eigen::Vector3d(n(rng), n(rng), n(rng)).normalized())
                     .toRotationMatrix() *
                 P.linear();
    EXPECT_GE(rms(residuals_mm(P, source, target)) + 1e-12, reg.fre_mm);
  }
}

TEST(PointSetChecks, RefuseTooFewNanCoincidentAndCollinear) {
  const auto message_of = [](const Points& p) {
    try {
      check_point_set(p, "target_points_mm");
    } catch (const RegistrationError& e) {
      EXPECT_EQ(e.field(), "target_points_mm");
      return std::string(e.what());
    }
    return std::string("accepted");
  };
  EXPECT_NE(message_of({{0, 0, 0}, {1, 0, 0}}).find("at least 3"), std::string::npos);
  EXPECT_NE(message_of({{0, 0, 0}, {1, std::nan(""), 0}, {0, 1, 0}}).find("non-finite"),
            std::string::npos);
  EXPECT_NE(message_of({{0, 0, 0}, {std::numeric_limits<double>::infinity(), 0, 0}, {0, 1, 0}})
                .find("non-finite"),
            std::string::npos);
  EXPECT_NE(message_of({{0, 0, 0}, {10, 0, 0}, {0, 10, 0}, {10, 0, 0.01}}).find("coincide"),
            std::string::npos);
  EXPECT_NE(message_of({{0, 0, 0}, {10, 0.1, 0}, {20, 0, 0.1}, {30, 0.1, 0.1}}).find("collinear"),
            std::string::npos);
  // Just above the documented tolerance is accepted.
  EXPECT_EQ(message_of({{0, 0, 0}, {10, 0, 0}, {20, 0, 0}, {30, 0, 0}, {15, 3, 0}}), "accepted");
  // Mismatched sizes name the target field.
  try {
    register_paired_points(block_model(), Points{{0, 0, 0}, {10, 0, 0}, {0, 10, 0}});
    FAIL() << "size mismatch accepted";
  } catch (const RegistrationError& e) {
    EXPECT_EQ(e.field(), "target_points_mm");
  }
}

TEST(Icp, RecoversTransformWithoutCorrespondences) {
  // Points scattered at random over a bumpy, asymmetric patch (a lattice would have shifted
  // local minima), shuffled: ICP must find the transform from a nearby initial guess, the
  // case the closed form cannot handle.
  std::mt19937_64 points_rng(17);
  std::uniform_real_distribution<double> u(-15.0, 15.0);
  Points source;
  for (int k = 0; k < 500; ++k) {
    const double x = u(points_rng), y = u(points_rng);
    source.push_back({x, y, 3.0 * std::sin(x / 5.0) * std::cos(y / 7.0) + 0.01 * x * y + 0.05 * x});
  }
  Eigen::Isometry3d T_true = Eigen::Isometry3d::Identity();
  T_true.linear() =
      Eigen::AngleAxisd(0.05, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();
  T_true.translation() = Eigen::Vector3d(120.0, -40.0, 300.0);
  Points target = transform_points(T_true, source);
  std::mt19937_64 rng(5);
  std::shuffle(target.begin(), target.end(), rng);
  Eigen::Isometry3d initial = T_true;
  initial.translation() += Eigen::Vector3d(0.8, -0.5, 0.6);
  const IcpResult icp = icp_register(source, target, initial);
  EXPECT_TRUE(icp.converged);
  EXPECT_LT((icp.T_target_source.translation() - T_true.translation()).norm(), 0.05);
  EXPECT_LT(Eigen::AngleAxisd(icp.T_target_source.linear().transpose() * T_true.linear()).angle(),
            1e-3);
  EXPECT_LT(icp.rms_closest_point_mm, 0.02);
  EXPECT_THROW(icp_register(Points{{0, 0, 0}}, target, initial), RegistrationError);
}

TEST(Chain, RelativeToBaseMarkerAndEq9) {
  std::mt19937_64 rng(9);
  const Eigen::Isometry3d T_camera_MB = test::random_rigid(rng, 1000.0);
  const Eigen::Isometry3d T_N_MR = test::random_rigid(rng, 100.0);
  // Moving the camera changes both camera poses but not the pose relative to M_B.
  for (int k = 0; k < 5; ++k) {
    const Eigen::Isometry3d camera_motion = test::random_rigid(rng, 500.0);
    const Eigen::Isometry3d T_camera_MR = camera_motion * T_camera_MB * T_N_MR;
    const Eigen::Isometry3d rel = pose_relative_to_base(camera_motion * T_camera_MB, T_camera_MR);
    EXPECT_LT((rel.matrix() - T_N_MR.matrix()).cwiseAbs().maxCoeff(), 1e-9);
  }
  const Eigen::Isometry3d T_RN = test::random_rigid(rng), T_NI = test::random_rigid(rng);
  const Eigen::Vector3d p_image(3, -4, 5);
  EXPECT_LT((chain_robot_image(T_RN, T_NI) * p_image - T_RN * (T_NI * p_image)).norm(), 1e-9);
  EXPECT_THROW(isometry_from_pose(Eigen::Vector3d::Zero(), {0.5, 0.5, 0.5, 0.0}, "pose"),
               RegistrationError);
  Eigen::Matrix4d not_rigid = Eigen::Matrix4d::Identity();
  not_rigid(0, 0) = -1.0;
  EXPECT_THROW(checked_rigid(not_rigid, "T"), RegistrationError);
}

}  // namespace
}  // namespace lamina::registration
