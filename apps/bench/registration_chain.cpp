// `lamina bench registration-chain`: the lab's registration procedure simulated run after run
// with fresh tracker noise, through the algorithms the registration component runs (the
// block's fiducials found in the phantom volume, the averaged M_R pose, LivePivot on a probe
// pivoting in its divot, TouchRegistration on the planner's tour with the probe touching the
// burr), each run's chain compared with the truth at the lamina's target and with the TRE the
// component would predict. The tracker model is the NDI simulator's (position noise N(0,
// noise/sqrt 3) per axis and a small rotation N(0, rot/sqrt 3) per axis, per marker and frame,
// 20 Hz; sim::ndi::true_pose and touch_pose for the probe), the arm exact (the simulator's).
// The bit on the flange is the bench scene's (0.47 mm off its drawing); the tour runs with the
// drawing's TCP and tilts the bit at each station, and the touches calibrate it together with
// T_robot_tracker: the error at the target is the ball's, for a cut in the tour's base
// orientation with the calibrated bit.
#include "lamina/bench/registration_chain.hpp"

#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <random>
#include <vector>

#include <nlohmann/json.hpp>

#include "bench.hpp"
#include "lamina/bench/grinding_sweep.hpp"
#include "lamina/core/clock.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/planner/robot_tour.hpp"
#include "lamina/registration/chain.hpp"
#include "lamina/registration/error_budget.hpp"
#include "lamina/registration/fiducials.hpp"
#include "lamina/registration/live_pivot.hpp"
#include "lamina/registration/rigid.hpp"
#include "lamina/registration/touch_registration.hpp"
#include "ndi_sim.hpp"

namespace lamina::bench {

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBurrRadiusMm = 1.5;
constexpr double kRateHz = 20.0;
constexpr std::int64_t kFrameNs = 50000000;
// scripts/lib/bench_scene.py: the bit as it is on the flange, and as its drawing gives it.
const Eigen::Vector3d kTrueBallCentreFlangeMm(0.2, -0.15, 180.4);
const Eigen::Vector3d kDrawingBallCentreFlangeMm(0.0, 0.0, 180.0);

Eigen::Isometry3d pose(const Eigen::Vector3d& t, const Eigen::Quaterniond& q) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = q.normalized().toRotationMatrix();
  T.translation() = t;
  return T;
}

// One marker as the tracker reports it in one frame: the NDI simulator's noise model itself.
struct Noise {
  std::mt19937_64 rng;
  double noise_mm, rot_deg;
  Noise(std::uint64_t seed, double noise, double rot) : rng(seed), noise_mm(noise), rot_deg(rot) {}
  Eigen::Isometry3d operator()(const Eigen::Isometry3d& truth) {
    std::normal_distribution<double> n(0, 1);
    return sim::ndi::noisy_pose(truth, noise_mm, rot_deg, rng, n);
  }
};

struct Stage {
  double sum_sq_observed = 0, sum_predicted = 0, sum_sq_up = 0;
  void add(double observed, double predicted, double along_up) {
    sum_sq_observed += observed * observed;
    sum_predicted += predicted;
    sum_sq_up += along_up * along_up;
  }
};

}  // namespace

int run_bench_registration_chain(const RegistrationChainBenchOptions& o, std::ostream& out,
                                 std::ostream& err) {
  if (o.runs < 10 || o.runs > 100000) throw core::Error("--runs must be 10-100000");
  for (double v : {o.tracker_noise_mm, o.rotation_noise_deg, o.touch_noise_mm})
    if (!(v >= 0 && v < 10)) throw core::Error("noise figures must be in [0, 10)");
  // The bench's world: the scripts/lib/bench_scene.py geometry (camera poses of M_B and M_R,
  // the probe's divot, the robot under the camera, the lamina 240 mm below the flange's home).
  const imaging::PhantomModel model{imaging::PhantomOptions{}};
  err << "registration-chain: the phantom and its block's fiducials...\n";
  const auto volume = imaging::generate_phantom(model);
  const auto balls = model.ball_centres_marker_mm();
  const registration::Points block(balls.begin(), balls.end());
  const auto located = registration::locate_block_fiducials(volume, block);
  const registration::Points image_fiducials = located.match.image_mm;
  const Eigen::Isometry3d T_image_MR(model.T_image_markerR());
  const Eigen::Isometry3d T_camera_MB =
      pose({-80.0, 40.0, -1450.0}, Eigen::Quaterniond(0.9659258, 0.0, 0.2588190, 0.0));
  const Eigen::Isometry3d T_camera_MR =
      pose({60.0, -30.0, -1380.0}, Eigen::Quaterniond(0.9238795, 0.3826834, 0.0, 0.0));
  const Eigen::Isometry3d T_N_I = T_camera_MB.inverse() * T_camera_MR * T_image_MR.inverse();
  // The robot as scripts/lib/bench_scene.py stands it: its +z (the lamina's N_d) at 45 degrees
  // to the camera's line of sight, (0, -0.707, 0.707) in the camera frame, the target under it;
  // or exactly as a bench scene's bench.json says.
  Eigen::Vector3d target_image =
      0.5 * (volume.physical_bounds().min_mm + volume.physical_bounds().max_mm);
  Eigen::Isometry3d T_R_N = Eigen::Isometry3d::Identity();
  std::vector<double> T_robot_image_true_row_major;
  if (o.scene_dir.empty()) {
    Eigen::Matrix3d R_camera_robot;
    R_camera_robot.col(0) = Eigen::Vector3d(1, 0, 0);
    R_camera_robot.col(2) = Eigen::Vector3d(0, -1, 1).normalized();
    R_camera_robot.col(1) = R_camera_robot.col(2).cross(R_camera_robot.col(0));
    T_R_N.linear() = R_camera_robot.transpose() * T_camera_MB.linear();
    const Eigen::Vector3d target_robot(-487.0, -109.0, 190.0);
    T_R_N.translation() = target_robot - T_R_N.linear() * (T_N_I * target_image);
  } else {
    nlohmann::json bench;
    try {
      std::ifstream in(o.scene_dir + "/bench.json");
      bench = nlohmann::json::parse(in);
      const auto& m = bench.at("T_robot_tracker");
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) T_R_N.matrix()(r, c) = m.at(r).at(c).get<double>();
      const auto& t = bench.at("box_centre_image_mm");
      target_image =
          Eigen::Vector3d(t.at(0).get<double>(), t.at(1).get<double>(), t.at(2).get<double>());
      T_robot_image_true_row_major =
          bench.at("T_robot_image_true_row_major").get<std::vector<double>>();
      // The scene's image placement must be this bench's (same markers, same phantom block).
      Eigen::Matrix4d T_NI_scene;
      const auto& n = bench.at("T_tracker_image_true");
      for (int r = 0; r < 4; ++r)
        for (int c = 0; c < 4; ++c) T_NI_scene(r, c) = n.at(r).at(c).get<double>();
      if ((T_NI_scene - T_N_I.matrix()).cwiseAbs().maxCoeff() > 1e-3)
        throw core::Error("--scene " + o.scene_dir +
                          ": its T_tracker_image_true is not this bench's (other marker poses or "
                          "another phantom); the margins would carry that difference");
    } catch (const std::exception& e) {
      throw core::Error("--scene " + o.scene_dir + ": bench.json unusable (" + e.what() + ")");
    }
  }
  const Eigen::Isometry3d T_camera_R = T_camera_MB * T_R_N.inverse();
  planner::RobotTourOptions tour_options;
  tour_options.centre_robot_mm = Eigen::Vector3d(-487.0, -109.0, 260.0);
  const auto tour =
      planner::make_robot_tour(tour_options, kDrawingBallCentreFlangeMm, kBurrRadiusMm);
  std::vector<Eigen::Matrix3d> tour_rotations;
  for (const auto& rv : tour.tool_rotvecs_rad)
    tour_rotations.push_back(registration::rotation_from_rotvec(rv));
  // The cut: the tool pointing down -up, the tour's base orientation (the mean of its tilts).
  const Eigen::Matrix3d R_cut = registration::mean_rotation(tour_rotations);
  sim::ndi::SceneTool probe;
  probe.motion = sim::ndi::SceneTool::Motion::Pivot;
  probe.pivot_mm = Eigen::Vector3d(-40.0, 60.0, -1420.0);
  probe.tip_in_tool_mm = Eigen::Vector3d(0.0, 0.0, -160.0);
  probe.cone_deg = 25;
  probe.twist_deg = 20;
  probe.period_s = 6;

  Stage image_tracker, tracker_robot, chain, touches_only, tip_part;
  std::vector<double> margins, margin_sds, up_errors;
  std::string margin_dir;
  if (o.margin_runs > 0) {
    if (o.scene_dir.empty())
      throw core::Error("--margin-runs needs --scene (a bench scene folder)");
    if (o.margin_runs > o.runs) throw core::Error("--margin-runs must be at most --runs");
    margin_dir = o.scene_dir + "/registration_chain";
    std::filesystem::create_directories(margin_dir);
  }
  double sum_probe_tip_sq = 0, sum_bit_sq = 0, sum_bit_sd = 0, sum_bit_true_tip_sq = 0;
  for (int run = 0; run < o.runs; ++run) {
    Noise noisy(o.seed * 1000003 + static_cast<std::uint64_t>(run), o.tracker_noise_mm,
                o.rotation_noise_deg);
    std::normal_distribution<double> touch_n(0, o.touch_noise_mm);
    // 1. Image to tracker: 20 frames of M_B and M_R, the block's balls in N averaged.
    registration::Points sums(block.size(), Eigen::Vector3d::Zero());
    const std::size_t frames = 20;
    for (std::size_t f = 0; f < frames; ++f) {
      const auto T_N_MR =
          registration::pose_relative_to_base(noisy(T_camera_MB), noisy(T_camera_MR));
      for (std::size_t k = 0; k < block.size(); ++k) sums[k] += T_N_MR * block[k];
    }
    for (auto& s : sums) s /= static_cast<double>(frames);
    const auto fit = registration::register_paired_points(image_fiducials, sums);
    // 2. The probe pivoted for 6 s (the demo's).
    registration::LivePivot pivot;
    for (int f = 0; f < 120; ++f) {
      const auto T_N_P = registration::pose_relative_to_base(
          noisy(T_camera_MB), noisy(sim::ndi::true_pose(probe, f / kRateHz)));
      pivot.add({T_N_P.linear(), T_N_P.translation()});
    }
    const auto cal = pivot.finish();
    if (!cal.accepted) {
      err << "run " << run << ": the probe's calibration was refused: " << cal.refusal << "\n";
      return 1;
    }
    sum_probe_tip_sq += (cal.calibration.t_tool_tip_mm - probe.tip_in_tool_mm).squaredNorm();
    // 3. The tour: 2 s between stations, 2.5 s at each; the probe lifted, then touching after
    // 0.8 s (the NDI simulator's settle_s), square on from the camera's side.
    registration::TouchRegistration touch, touch_true_tip;  // the latter: the probe's true tip
    std::int64_t t = 0;
    for (std::size_t i = 0; i < tour.stations_robot_mm.size(); ++i) {
      const Eigen::Vector3d& tip = tour.stations_robot_mm[i];
      const Eigen::Matrix3d& R_i = tour_rotations[i];
      // What RobotState says (the ball where the drawing's TCP puts it), and where it is.
      const Eigen::Vector3d ball_R = tip - kBurrRadiusMm * R_i.col(2);
      const Eigen::Vector3d flange_R = tip - R_i * tour.tcp_offset_mm;
      const Eigen::Vector3d true_ball_R = flange_R + R_i * kTrueBallCentreFlangeMm;
      for (int k = 0; k < 40; ++k, t += kFrameNs / 10) {
        touch.add_robot({t, ball_R + Eigen::Vector3d(5, 0, 0) * (40 - k), R_i, 50.0, true});
        touch_true_tip.add_robot(
            {t, ball_R + Eigen::Vector3d(5, 0, 0) * (40 - k), R_i, 50.0, true});
      }
      sim::ndi::BurrView view;
      view.centre_camera_mm = T_camera_R * true_ball_R;
      view.axis_camera = T_camera_R.linear() * R_i.col(2);
      view.radius_mm = kBurrRadiusMm;
      const Eigen::Vector2d touch_error(touch_n(noisy.rng), touch_n(noisy.rng));
      const Eigen::Isometry3d T_camera_P = sim::ndi::touch_pose(probe, view, touch_error);
      for (int f = 0; f < 50; ++f) {  // 2.5 s at 20 Hz
        for (int k = 0; k < 10; ++k) {
          touch.add_robot({t + k * kFrameNs / 10, ball_R, R_i, 0.0, true});
          touch_true_tip.add_robot({t + k * kFrameNs / 10, ball_R, R_i, 0.0, true});
        }
        if (f >= 16) {
          const auto T_N_P =
              registration::pose_relative_to_base(noisy(T_camera_MB), noisy(T_camera_P));
          touch.add_probe({t, registration::ball_centre_from_probe_mm(
                                  T_N_P, cal.calibration.t_tool_tip_mm, kBurrRadiusMm)});
          touch_true_tip.add_probe({t, registration::ball_centre_from_probe_mm(
                                           T_N_P, probe.tip_in_tool_mm, kBurrRadiusMm)});
        }
        t += kFrameNs;
      }
    }
    const auto robot = touch.finish();
    const auto robot_true_tip = touch_true_tip.finish();
    if (!robot.accepted || !robot.bit_calibrated) {
      err << "run " << run << ": the robot registration was refused: " << robot.refusal
          << robot.bit_refusal << "\n";
      return 1;
    }
    // The bit as calibrated, and the cut's error from it: the ball lands R_cut (t - t^) away
    // from where the system puts it.
    const Eigen::Vector3d bit_estimate = tour.tcp_offset_mm -
                                         kBurrRadiusMm * Eigen::Vector3d::UnitZ() +
                                         robot.bit_correction_flange_mm;
    const Eigen::Vector3d cut_shift_R = R_cut * (kTrueBallCentreFlangeMm - bit_estimate);
    sum_bit_sq += (bit_estimate - kTrueBallCentreFlangeMm).squaredNorm();
    sum_bit_sd += robot.bit_sd_mm;
    // The errors at the target, against the truth; the predictions as the component makes them.
    const Eigen::Vector3d target_N = fit.T_target_source * target_image;
    const auto in = registration::image_tracker_budget(image_fiducials, target_image, fit.fre_mm,
                                                       o.tracker_noise_mm, frames);
    double mean_frames = 0;
    registration::Points stations_N;
    for (const auto& s : robot.stations) {
      mean_frames += static_cast<double>(s.probe_frames) / robot.stations.size();
      stations_N.push_back(s.tracker_mm);
    }
    const auto nr = registration::touch_budget_with_bit(
        stations_N, tour_rotations, robot.T_robot_tracker, R_cut, target_N, o.tracker_noise_mm,
        mean_frames, std::sqrt(2.0) * o.touch_noise_mm, 0.0, cal.tip_sd_mm);
    const Eigen::Vector3d up_R = Eigen::Vector3d::UnitZ();
    const Eigen::Vector3d e_in = target_N - T_N_I * target_image;
    const Eigen::Vector3d e_nr = robot.T_robot_tracker * (T_N_I * target_image) + cut_shift_R -
                                 T_R_N * (T_N_I * target_image);
    const Eigen::Vector3d e_chain =
        robot.T_robot_tracker * target_N + cut_shift_R - T_R_N * (T_N_I * target_image);
    image_tracker.add(e_in.norm(), in.tre_mm, (T_R_N.linear() * e_in).dot(up_R));
    tracker_robot.add(e_nr.norm(), nr.tre_mm, e_nr.dot(up_R));
    if (robot_true_tip.accepted) {
      const Eigen::Vector3d bit_true_tip = tour.tcp_offset_mm -
                                           kBurrRadiusMm * Eigen::Vector3d::UnitZ() +
                                           robot_true_tip.bit_correction_flange_mm;
      sum_bit_true_tip_sq += (bit_true_tip - kTrueBallCentreFlangeMm).squaredNorm();
      const Eigen::Vector3d e = robot_true_tip.T_robot_tracker * (T_N_I * target_image) +
                                R_cut * (kTrueBallCentreFlangeMm - bit_true_tip) -
                                T_R_N * (T_N_I * target_image);
      touches_only.add(e.norm(), nr.stations_part_mm, e.dot(up_R));
    }
    tip_part.add(0, nr.probe_tip_part_mm, 0);
    chain.add(e_chain.norm(), registration::chain_tre_mm(in.tre_mm, nr.tre_mm), e_chain.dot(up_R));
    if (run < o.margin_runs) {
      // This registration's plan, ground on the simulator's model with the true placement; the
      // bit's calibration error moves the cut as a registration shifted by it would.
      const Eigen::Matrix4d T_RI =
          (Eigen::Translation3d(cut_shift_R) * robot.T_robot_tracker * fit.T_target_source)
              .matrix();
      nlohmann::json reg = {{"registration_id", "chain-" + std::to_string(run)},
                            {"valid", true},
                            {"stamp_unix_s", 1e-9 * static_cast<double>(core::realtime_ns())},
                            {"fre_image_tracker_mm", fit.fre_mm},
                            {"predicted_tre_mm", registration::chain_tre_mm(in.tre_mm, nr.tre_mm)}};
      for (int r = 0; r < 4; ++r)
        reg["T_robot_image"].push_back({T_RI(r, 0), T_RI(r, 1), T_RI(r, 2), T_RI(r, 3)});
      const std::string reg_path = margin_dir + "/registration_" + std::to_string(run) + ".json";
      std::ofstream(reg_path) << reg.dump() << "\n";
      GrindingSweepBenchOptions sweep;
      sweep.volume = o.scene_dir + "/phantom/phantom.nrrd";
      sweep.box = o.scene_dir + "/phantom/box.json";
      sweep.registration = reg_path;
      sweep.out = margin_dir + "/sweep_" + std::to_string(run) + ".json";
      sweep.T_robot_image = T_robot_image_true_row_major;
      sweep.c_m = {0.5};
      std::ostringstream quiet;
      if (run_bench_grinding_sweep(sweep, quiet, quiet) != 0) {
        err << "run " << run << ": the grinding sweep failed: " << quiet.str() << "\n";
        return 1;
      }
      std::ifstream in(sweep.out);
      const auto runs = nlohmann::json::parse(in).at("runs");
      for (const auto& x : runs)
        if (x.at("mode") == "image") {
          margins.push_back(x.at("margin_mean_mm").get<double>());
          margin_sds.push_back(x.at("margin_sd_mm").get<double>());
          up_errors.push_back(e_chain.dot(up_R));
        }
      err << "registration-chain: margin run " << run + 1 << " of " << o.margin_runs << ": "
          << margins.back() << " mm\n";
    }
    if ((run + 1) % 50 == 0)
      err << "registration-chain: " << run + 1 << " of " << o.runs << " runs\n";
  }
  const double n = o.runs;
  auto row = [&](const char* name, const Stage& s) {
    const double observed = std::sqrt(s.sum_sq_observed / n), predicted = s.sum_predicted / n;
    print(out,
          "  %-22s observed %.3f mm RMS, predicted %.3f mm (ratio %.2f); along N_d %.3f mm RMS\n",
          name, observed, predicted, predicted / observed, std::sqrt(s.sum_sq_up / n));
    return nlohmann::json{{"observed_rms_mm", observed},
                          {"predicted_mean_mm", predicted},
                          {"predicted_over_observed", predicted / observed},
                          {"along_up_rms_mm", std::sqrt(s.sum_sq_up / n)}};
  };
  print(out,
        "registration-chain: %d runs (seed %llu), tracker %.2f mm / %.3f deg per marker, touch "
        "%.2f mm per axis\n",
        o.runs, static_cast<unsigned long long>(o.seed), o.tracker_noise_mm, o.rotation_noise_deg,
        o.touch_noise_mm);
  nlohmann::json j = {{"runs", o.runs}, {"seed", o.seed}};
  j["image_tracker"] = row("image -> tracker", image_tracker);
  j["tracker_robot"] = row("tracker -> robot", tracker_robot);
  j["touches_with_the_true_tip"] = row("  touches, true tip", touches_only);
  j["chain"] = row("chain at the target", chain);
  j["probe_tip_rms_mm"] = std::sqrt(sum_probe_tip_sq / n);
  print(out,
        "  probe tip calibration  %.3f mm RMS error, predicted %.3f mm (sqrt 3 x its "
        "worst-direction sd)\n",
        std::sqrt(sum_probe_tip_sq / n), tip_part.sum_predicted / n);
  j["probe_tip_predicted_mm"] = tip_part.sum_predicted / n;
  print(out,
        "  bit ball centre        %.3f mm RMS error (%.3f with the probe's true tip), predicted "
        "1-sd %.3f mm (worst direction, from the touches' scatter; the drawing is %.3f mm off)\n",
        std::sqrt(sum_bit_sq / n), std::sqrt(sum_bit_true_tip_sq / n), sum_bit_sd / n,
        (kTrueBallCentreFlangeMm - kDrawingBallCentreFlangeMm).norm());
  j["bit_true_tip_rms_mm"] = std::sqrt(sum_bit_true_tip_sq / n);
  j["bit_rms_mm"] = std::sqrt(sum_bit_sq / n);
  j["bit_predicted_sd_mm"] = sum_bit_sd / n;
  if (!margins.empty()) {
    double mean = 0, sd = 0, within = 0;
    for (double m : margins) mean += m / margins.size();
    for (double m : margins)
      sd += (m - mean) * (m - mean) / std::max<std::size_t>(1, margins.size() - 1);
    for (double v : margin_sds) within += v / margin_sds.size();
    sd = std::sqrt(sd);
    print(out,
          "  achieved margin over %zu registrations (C_m 0.5, M = 1 mm): mean %.3f mm, sd %.3f mm "
          "across registrations, %.3f mm within a run (paper 1.108 +/- 0.136)\n",
          margins.size(), mean, sd, within);
    j["margin"] = {{"runs", margins.size()}, {"mean_mm", mean},
                   {"sd_across_mm", sd},     {"sd_within_mm", within},
                   {"per_run_mm", margins},  {"chain_error_along_up_mm", up_errors}};
  }
  if (!o.json_out.empty()) std::ofstream(o.json_out) << j.dump(1) << "\n";
  const double ratio = j["chain"]["predicted_over_observed"].get<double>();
  if (o.require_within > 0 && std::abs(ratio - 1.0) > o.require_within) {
    print(out,
          "registration-chain: the chain's predicted TRE is %.2f x the observed, outside 1 +/- "
          "%.2f\n",
          ratio, o.require_within);
    return 1;
  }
  return 0;
}

}  // namespace lamina::bench
