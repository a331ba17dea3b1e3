// End-to-end simulation of the paper's registration procedure (Sec. III.A, Fig. 15) with a
// stated noise model, printing our image-tracker (I-N) and tracker-robot (N-R) errors next to
// the paper's Table 3 (0.235 mm and 0.573 mm). Run:
//   lamina_registration_tests --gtest_filter='Simulation.*'
//
// Noise model (the paper states none; these are the devices' published figures):
//  - NDI Polaris Vicra: every reflective sphere is measured with isotropic Gaussian error of
//    0.25 mm RMS (3-D), the Vicra's acceptance figure; marker poses (M_B, M_R, M_P, four spheres,
//    ~90 mm across) are fitted to the noisy spheres with register_paired_points.
//  - CT / C-arm: the phantom (0.3 mm voxels, 20 HU noise, 0.2 mm blur) and our automatic
//    ball detector give the image fiducials; the block model in M_R is exact (calibrated).
//  - UR5: TCP positions with isotropic Gaussian error of 0.1 mm RMS (its +/-0.1 mm
//    repeatability); the bit offset t_EG from our least-squares pivot on six such poses.
//  - Probe M_P: tip 150 mm from the marker, calibrated by pivoting on six noisy tracker poses.
// I-N: the six balls, image vs M_R model through the M_R pose relative to M_B. N-R: six robot
// positions (spread ~60 mm, asymmetric) where the probe tip touches the bit tip (paper Fig. 15).
// The "registration error" of Table 3 is read as the RMS residual over the points (FRE); we
// also print the TRE at a lamina target, which is what the surgery feels.
#include <gtest/gtest.h>

#include <cstdio>

#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/chain.hpp"
#include "lamina/registration/fiducials.hpp"
#include "lamina/registration/pivot.hpp"
#include "lamina/registration/quality.hpp"
#include "test_util.hpp"

namespace lamina::registration {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kTrackerSphereRms = 0.25;
constexpr double kRobotRms = 0.1;

// Four-sphere passive tool geometry (marker frame, mm), similar to NDI's 8700339.
const Points kMarkerSpheres{
    {0.0, 0.0, 0.0}, {0.0, 28.59, 41.02}, {0.0, 0.0, 88.0}, {0.0, -44.32, 40.45}};

Eigen::Isometry3d make(const Eigen::Matrix3d& R, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = R;
  T.translation() = t;
  return T;
}

Eigen::Matrix3d rot(const Eigen::Vector3d& axis, double deg) {
  return Eigen::AngleAxisd(deg * kPi / 180.0, axis.normalized()).toRotationMatrix();
}

// What the tracker reports for a marker at true pose T_camera_marker.
Eigen::Isometry3d measure_marker(const Eigen::Isometry3d& T_camera_marker, std::mt19937_64& rng) {
  const Points measured =
      test::add_noise(transform_points(T_camera_marker, kMarkerSpheres), rng, kTrackerSphereRms);
  return register_paired_points(kMarkerSpheres, measured).T_target_source;
}

struct Stats {
  double sum = 0.0, sum2 = 0.0;
  int n = 0;
  void add(double v) {
    sum += v;
    sum2 += v * v;
    ++n;
  }
  double mean() const { return sum / n; }
  double rms() const { return std::sqrt(sum2 / n); }
};

TEST(Simulation, RegistrationErrorsComparedWithPaperTable3) {
  const imaging::PhantomModel phantom;
  const auto balls_marker = phantom.ball_centres_marker_mm();
  const Points block_MR(balls_marker.begin(), balls_marker.end());
  const LocatedFiducials found =
      locate_block_fiducials(imaging::generate_phantom(phantom), block_MR);
  const Points& balls_image = found.match.image_mm;
  const Eigen::Vector3d target_image = phantom.anat_to_image(Eigen::Vector3d(6.5, 0.0, 7.0));
  double image_fle2 = 0.0;
  for (std::size_t k = 0; k < 6; ++k)
    image_fle2 += (balls_image[k] - phantom.ball_centres_image_mm()[k]).squaredNorm();
  const double image_fle = std::sqrt(image_fle2 / 6.0);

  // True geometry: camera 1 m away, M_B beside the patient, robot base 600 mm off.
  const Eigen::Isometry3d T_camera_MB = make(rot({0.2, 1.0, 0.1}, 160.0), {40.0, -30.0, -1000.0});
  const Eigen::Isometry3d T_N_image = make(rot({1.0, -0.4, 0.3}, 35.0), {-80.0, 120.0, 30.0});
  const Eigen::Isometry3d T_robot_N = make(rot({0.1, 0.2, 1.0}, -120.0), {450.0, 200.0, -150.0});
  const Eigen::Isometry3d T_N_MR = T_N_image * Eigen::Isometry3d(phantom.T_image_markerR());
  const Eigen::Vector3d t_EG_true(1.5, -2.0, 185.0);
  const Eigen::Vector3d tip_MP_true(0.0, 0.0, -150.0);
  const Eigen::Vector3d target_robot = T_robot_N * (T_N_image * target_image);

  std::mt19937_64 rng(2022);
  Stats fre_in, fre_nr, tre_in, tre_nr, tre_chain, bit_err, probe_err;
  const int trials = 300;
  for (int trial = 0; trial < trials; ++trial) {
    // --- Tool offset of the bit (six free-drive poses about a tip on the table, frame R).
    std::vector<ToolPoseSample> flange;
    const Eigen::Vector3d cal_point_R(380.0, -60.0, 40.0);
    for (int i = 0; i < 6; ++i) {
      const double az = 360.0 * i / 6;
      ToolPoseSample s;
      s.R_ref_tool = rot({std::cos(az * kPi / 180), std::sin(az * kPi / 180), 0.0}, 30.0) *
                     rot({1, 0, 0}, 180.0) * rot({0, 0, 1}, i % 2 ? 25.0 : -20.0);
      s.p_tool_in_ref_mm = cal_point_R - s.R_ref_tool * t_EG_true + test::noise_3d(rng, kRobotRms);
      flange.push_back(s);
    }
    const Eigen::Vector3d t_EG = calibrate_pivot(flange).t_tool_tip_mm;
    bit_err.add((t_EG - t_EG_true).norm());

    // --- Probe tip (pivoting in a divot fixed relative to M_B, poses relative to M_B).
    std::vector<ToolPoseSample> probe;
    const Eigen::Vector3d divot_N(60.0, 40.0, 20.0);
    const Eigen::Isometry3d T_camera_MB_meas_cal = measure_marker(T_camera_MB, rng);
    for (int i = 0; i < 6; ++i) {
      const double az = 360.0 * i / 6;
      const Eigen::Matrix3d R =
          rot({std::cos(az * kPi / 180), std::sin(az * kPi / 180), 0.0}, 30.0) *
          rot({0, 1, 0}, 180.0) * rot({0, 0, 1}, i % 2 ? 20.0 : -25.0);
      const Eigen::Isometry3d T_N_MP = make(R, divot_N - R * tip_MP_true);
      const Eigen::Isometry3d meas =
          pose_relative_to_base(T_camera_MB_meas_cal, measure_marker(T_camera_MB * T_N_MP, rng));
      probe.push_back({meas.linear(), meas.translation()});
    }
    const Eigen::Vector3d tip_MP = calibrate_pivot(probe).t_tool_tip_mm;
    probe_err.add((tip_MP - tip_MP_true).norm());

    // --- I-N: block balls through the measured M_R pose relative to M_B.
    const Eigen::Isometry3d T_camera_MB_meas = measure_marker(T_camera_MB, rng);
    const Eigen::Isometry3d T_N_MR_meas =
        pose_relative_to_base(T_camera_MB_meas, measure_marker(T_camera_MB * T_N_MR, rng));
    const PairedRegistration in =
        register_paired_points(balls_image, transform_points(T_N_MR_meas, block_MR));
    fre_in.add(in.fre_mm);
    tre_in.add((in.T_target_source * target_image - T_N_image * target_image).norm());

    // --- N-R: six robot positions; the probe tip touches the bit tip at each.
    const Points robot_targets{{470, 150, -60}, {520, 175, -55}, {490, 230, -70},
                               {455, 205, -30}, {530, 140, -25}, {505, 190, -85}};
    Points in_robot, in_tracker;
    for (std::size_t i = 0; i < robot_targets.size(); ++i) {
      const Eigen::Matrix3d R_E =
          rot({std::cos(0.7 * i), std::sin(0.7 * i), 0.0}, 15.0) * rot({1, 0, 0}, 180.0);
      const Eigen::Vector3d p_E_reported =
          robot_targets[i] - R_E * t_EG_true + test::noise_3d(rng, kRobotRms);
      in_robot.push_back(R_E * t_EG + p_E_reported);
      const Eigen::Vector3d tip_N = T_robot_N.inverse() * robot_targets[i];
      const Eigen::Matrix3d R_P =
          rot({std::sin(1.1 * i), std::cos(1.1 * i), 0.3}, 25.0) * rot({0, 1, 0}, 150.0);
      const Eigen::Isometry3d T_N_MP = make(R_P, tip_N - R_P * tip_MP_true);
      const Eigen::Isometry3d meas =
          pose_relative_to_base(T_camera_MB_meas, measure_marker(T_camera_MB * T_N_MP, rng));
      in_tracker.push_back(meas * tip_MP);
    }
    const PairedRegistration nr = register_paired_points(in_tracker, in_robot);
    fre_nr.add(nr.fre_mm);
    const Eigen::Vector3d target_N = T_N_image * target_image;
    tre_nr.add((nr.T_target_source * target_N - target_robot).norm());
    tre_chain.add(
        (chain_robot_image(nr.T_target_source, in.T_target_source) * target_image - target_robot)
            .norm());
  }

  std::printf(
      "\nRegistration accuracy, simulation (%d trials; noise model in simulation_test.cpp)\n",
      trials);
  std::printf("image fiducial localisation (our detector, phantom 0.3 mm): %.3f mm RMS\n",
              image_fle);
  std::printf("bit offset t_EG error %.3f mm RMS; probe tip error %.3f mm RMS\n", bit_err.rms(),
              probe_err.rms());
  std::printf("%-32s %12s %12s %14s\n", "", "ours mean", "ours RMS", "paper Table 3");
  std::printf("%-32s %12.3f %12.3f %14.3f\n", "I-N registration error (FRE)", fre_in.mean(),
              fre_in.rms(), 0.235);
  std::printf("%-32s %12.3f %12.3f %14.3f\n", "N-R registration error (FRE)", fre_nr.mean(),
              fre_nr.rms(), 0.573);
  std::printf("%-32s %12.3f %12.3f %14s\n", "I-N TRE at lamina target", tre_in.mean(), tre_in.rms(),
              "-");
  std::printf("%-32s %12.3f %12.3f %14s\n", "N-R TRE at lamina target", tre_nr.mean(), tre_nr.rms(),
              "-");
  std::printf("%-32s %12.3f %12.3f %14s\n\n", "I-R (chain) TRE at lamina target", tre_chain.mean(),
              tre_chain.rms(), "-");

  // Bounds that can fail. The I-N FRE sees only the image localisation error: the tracker
  // error of the M_R and M_B poses moves all six balls rigidly, which the fit absorbs into
  // T_NI (it shows in the TRE instead). So FRE_IN must match the detector's error (expected
  // FRE^2 = (1 - 2/N) FLE^2), and I-N stays below N-R, as in the paper.
  EXPECT_LT(image_fle, 0.1);
  EXPECT_NEAR(fre_in.rms(), expected_fre_rms_mm(6, image_fle), 0.5 * image_fle);
  EXPECT_LT(fre_in.mean(), fre_nr.mean());
  EXPECT_LT(tre_chain.rms(), 1.5);
}

}  // namespace
}  // namespace lamina::registration
