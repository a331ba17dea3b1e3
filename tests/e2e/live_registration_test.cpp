// The tracker-to-robot registration live over the whole bench (issue 22): the simulators share
// one world (the NDI simulator watches the UR5 simulator's arm on its real-time port, its probe
// touches the burr at each stop of the tour), bench.yaml runs with no T_robot_tracker, and the
// operator's tools do what a lab does: calibrate the probe, register the robot (the planner's
// tour, run with the monitors armed). A second bench whose simulated surgeon rests the probe
// 4 mm beside the burr at the third touch must be refused, naming that station.
#include <gtest/gtest.h>

#include <cmath>
#include <csignal>
#include <fstream>

#include <Eigen/Core>
#include <nlohmann/json.hpp>

#include "bench_run.hpp"
#include "process.hpp"

using namespace std::chrono_literals;
using namespace lamina::testing;

namespace {

BenchScene noisy_scene() {
  BenchSceneOptions o;
  o.tracker_noise_mm = 0.25;  // the Vicra's, as shipped
  return make_bench_scene(temp_dir("live-registration"), o);
}

nlohmann::json registration_of(const BenchRun& run) {
  return nlohmann::json::parse(read_file(run.dir() + "/robot_registration.json"));
}

}  // namespace

// The base marker M_B knocked 2 mm on its clamp after the robot registration (the NDI
// simulator moves it on SIGUSR1): the robot's base marker M_RB, recorded in R right after the
// touches, now disagrees with T_RN, and the registration is withdrawn over the whole bench.
TEST(LiveRegistration, AMovedBaseMarkerWithdrawsTheRegistration) {
  const BenchScene scene = noisy_scene();
  BenchDeployment dep;
  dep.tag = "moved_base";
  dep.robot_registration = BenchDeployment::RobotRegistration::Touches;
  dep.ndi_sim_args = {"--usr1-shift-mm", "M_B", "2", "0", "0"};
  BenchRun run(scene, dep);
  ASSERT_TRUE(run.start_simulators());
  run.start_components();
  ASSERT_EQ(run.register_robot_live(), 0)
      << read_file(run.dir() + "/robot_registration.log") << run.logs_tail();
  ASSERT_TRUE(registration_of(run).at("valid").get<bool>());
  run.signal("sim_ndi", SIGUSR1);
  // The registration component's check every 20 frames (1 s at 20 Hz) sees it; latched.
  std::string why;
  const auto until = std::chrono::steady_clock::now() + 30s;
  while (why.empty() && std::chrono::steady_clock::now() < until) {
    auto echo = run.start_tool(
        {"echo", "lamina/registration/result", "--count", "1", "--timeout", "5"}, "echo.log");
    echo.wait(30s);
    if (const auto r = first_json_with(echo.log(), "registration_id"))
      if (!r->at("valid").get<bool>()) why = r->at("refusal").get<std::string>();
  }
  ASSERT_FALSE(why.empty()) << "the registration still stands after M_B moved 2 mm"
                            << run.logs_tail();
  EXPECT_NE(why.find("moved"), std::string::npos) << why;
  EXPECT_NE(why.find("M_RB"), std::string::npos) << why;
}

// Offset correction by contact, refused (issue 22, step 4): the block's marker M_R sits 3 mm off
// where the volume has it (knocked on the patient after the scan), along the robot's +z, so the
// chain puts the bone 3 mm above where it is. The approach then meets nothing down to 1 mm below
// the expected contact: the registration is withdrawn as not trusted, and nothing is ground.
TEST(LiveRegistration, AnOffsetCorrectionBeyondItsLimitWithdrawsTheRegistration) {
  const BenchScene scene = noisy_scene();
  {
    // The world's M_R is on the patient (its pose in the image frame): +z_R seen from there.
    auto world = nlohmann::json::parse(read_file(scene.world));
    const auto rotation = [&](const char* field) {
      Eigen::Matrix3d R;
      for (int r = 0; r < 3; ++r)
        for (int c = 0; c < 3; ++c) R(r, c) = world.at(field).at(r).at(c).get<double>();
      return R;
    };
    const Eigen::Vector3d up_image =
        rotation("T_camera_image").transpose() * rotation("T_camera_robot").col(2);
    bool moved = false;
    for (auto& marker : world.at("markers"))
      if (marker.at("tool_id") == "M_R") {
        for (int k = 0; k < 3; ++k)
          marker["T_image_marker"][k][3] =
              marker["T_image_marker"][k][3].get<double>() + 3.0 * up_image[k];
        moved = true;
      }
    ASSERT_TRUE(moved) << "no M_R in " << scene.world;
    std::ofstream(scene.world) << world.dump(1);
  }
  BenchDeployment dep;
  dep.tag = "offset_far";
  dep.robot_registration = BenchDeployment::RobotRegistration::Touches;
  BenchRun run(scene, dep);
  ASSERT_TRUE(run.start_simulators());
  run.start_components();
  ASSERT_EQ(run.register_robot_live(), 0)
      << read_file(run.dir() + "/robot_registration.log") << run.logs_tail();
  ASSERT_EQ(run.send_box(1, 60), 0) << read_file(run.dir() + "/operator_box.log");
  auto offset = run.start_tool({"operator", "correct-offset", "--rearm", "2", "--timeout", "60"},
                               "offset_correction.log");
  EXPECT_EQ(offset.wait(240s).value_or(-1), 1) << offset.log() << run.logs_tail();
  const auto answer = first_json_with(offset.log(), "registration_id");
  ASSERT_TRUE(answer.has_value()) << offset.log();
  EXPECT_FALSE(answer->at("valid").get<bool>());
  const std::string why = answer->at("refusal").get<std::string>();
  EXPECT_NE(why.find("no contact down to 1.00 mm"), std::string::npos) << why;
  EXPECT_NE(why.find("not trusted"), std::string::npos) << why;
}

TEST(LiveRegistration, TheWholeBenchRegistersTheTrackerToTheRobotAndRefusesATouchOffTheBurr) {
  const BenchScene scene = noisy_scene();
  {
    BenchDeployment dep;
    dep.tag = "touches";
    dep.robot_registration = BenchDeployment::RobotRegistration::Touches;
    BenchRun run(scene, dep);
    ASSERT_TRUE(run.start_simulators());
    run.start_components();
    for (const auto& s : run.overrides()) {
      EXPECT_EQ(s.find("registration.T_robot_tracker"), std::string::npos) << "truth handed in";
      EXPECT_EQ(s.find("planner.tcp_offset_mm"), std::string::npos) << "bit handed in";
    }
    ASSERT_EQ(run.register_robot_live(), 0)
        << read_file(run.dir() + "/robot_registration.log") << run.logs_tail();
    const auto r = registration_of(run);
    EXPECT_TRUE(r.at("valid").get<bool>());
    EXPECT_EQ(r.at("tracker_robot_method").get<std::string>(), "probe_touch");
    EXPECT_EQ(r.at("tracker_robot_residuals_mm").size(), 8u);
    EXPECT_LT(r.at("fre_tracker_robot_mm").get<double>(), 0.5);
    EXPECT_GT(r.at("tre_tracker_robot_mm").get<double>(), 0.0);
    EXPECT_LT(r.at("predicted_tre_mm").get<double>(), 1.0) << "beyond the planner's allowance";
    // The bit, calibrated by the same touches on the tilted tour, against the world's bit
    // (0.47 mm off its drawing): within three of its predicted sd along each of three axes.
    ASSERT_TRUE(r.contains("bit_calibration")) << r.dump(1);
    const auto& bit = r.at("bit_calibration");
    EXPECT_TRUE(bit.at("accepted").get<bool>()) << bit.dump(1);
    EXPECT_EQ(bit.at("method").get<std::string>(), "probe_touch_joint");
    EXPECT_EQ(bit.at("point").get<std::string>(), "ball_centre");
    const auto truth = nlohmann::json::parse(read_file(scene.truth));
    const auto t = bit.at("t_tool_tip_mm").get<std::vector<double>>();
    const auto b = truth.at("bit_ball_centre_flange_mm").get<std::vector<double>>();
    const double error = std::hypot(t[0] - b[0], t[1] - b[1], t[2] - b[2]);
    const double sd = bit.at("predicted_sd_mm").get<double>();
    EXPECT_GT(sd, 0.0);
    EXPECT_LT(error, 3.0 * std::sqrt(3.0) * sd) << "bit error " << error << " mm, sd " << sd;
  }
  {
    BenchDeployment dep;
    dep.tag = "off_burr";
    dep.robot_registration = BenchDeployment::RobotRegistration::Touches;
    dep.ndi_sim_args = {"--touch-off", "3", "4"};
    BenchRun run(scene, dep);
    ASSERT_TRUE(run.start_simulators());
    run.start_components();
    EXPECT_EQ(run.register_robot_live(), 1) << read_file(run.dir() + "/robot_registration.log");
    const auto r = registration_of(run);
    EXPECT_FALSE(r.at("valid").get<bool>());
    const std::string why = r.at("refusal").get<std::string>();
    EXPECT_NE(why.find("station 3"), std::string::npos) << why;
    EXPECT_NE(why.find("not on the burr"), std::string::npos) << why;
  }
}
