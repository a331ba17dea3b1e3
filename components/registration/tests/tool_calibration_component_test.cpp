// The registration component's live pivot calibration over real Fast DDS: an
// OPERATOR_CALIBRATE_TOOL command in, the tracker's poses of the base marker M_B and the probe
// M_P (pivoting in a divot, Vicra noise) in, one latched ToolCalibration out per command, with
// the probe's tip found, or a refusal that says why (a spin about the probe's own axis, a tool
// it does not calibrate, a second calibration while one runs).
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <mutex>
#include <random>
#include <thread>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lamina/core/host.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/registration/registration_component.hpp"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "trackerPubSubTypes.h"

using namespace std::chrono_literals;
using namespace lamina;

namespace {

constexpr double kPi = 3.14159265358979323846;
const Eigen::Vector3d kTipInProbe(0.0, 0.0, -160.0);  // the truth the calibration must find

class Surgeon : public core::Component {
 public:
  explicit Surgeon(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto p = params().require<std::string>("prefix");
    core::QosOverrides rate;
    rate.deadline = std::chrono::milliseconds(150);
    poses = &declare_output<lamina::ToolPosePubSubType>(p + "/tool_pose", "telemetry", rate);
    commands = &declare_output<lamina::OperatorCommandPubSubType>(p + "/command", "command");
    declare_input<lamina::ToolCalibrationPubSubType>(
        p + "/tool_calibration", "latched",
        [this](const lamina::ToolCalibration& c, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          calibrations.push_back(c);
          cv.notify_all();
        });
  }
  core::Output<lamina::ToolPose>* poses = nullptr;
  core::Output<lamina::OperatorCommand>* commands = nullptr;
  std::mutex m;
  std::condition_variable cv;
  std::vector<lamina::ToolCalibration> calibrations;
};

lamina::ToolPose tool_pose(const std::string& id, std::uint32_t frame,
                           const Eigen::Isometry3d& T_camera_tool) {
  lamina::ToolPose p;
  p.tool_id(id);
  p.status(lamina::TOOL_VALID);
  p.frame_number(frame);
  p.rms_error_mm(0.1);
  const Eigen::Quaterniond q(T_camera_tool.rotation());
  p.pose_camera().orientation().w(q.w());
  p.pose_camera().orientation().x(q.x());
  p.pose_camera().orientation().y(q.y());
  p.pose_camera().orientation().z(q.z());
  p.pose_camera().position_mm(imaging::vector_to_idl(T_camera_tool.translation()));
  return p;
}

// The tracker at 20 Hz: M_B still, M_P pivoting about a divot fixed to the patient (a cone of
// 25 degrees turned once in 4 s), or spinning about its own axis only.
class Tracker {
 public:
  Tracker(Surgeon& surgeon, bool spin_only) : surgeon_(surgeon), spin_only_(spin_only) {
    thread_ = std::thread([this] { run(); });
  }
  ~Tracker() {
    stop_ = true;
    thread_.join();
  }

 private:
  void run() {
    Eigen::Isometry3d T_camera_MB = Eigen::Isometry3d::Identity();
    T_camera_MB.linear() = Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitX()).toRotationMatrix();
    T_camera_MB.translation() = Eigen::Vector3d(-80, 40, -1450);
    const Eigen::Vector3d divot_camera(20, 10, -1400);
    std::mt19937_64 rng(3);
    std::normal_distribution<double> noise(0.0, 0.25 / std::sqrt(3.0));  // Vicra, 3-D RMS
    for (std::uint32_t frame = 1; !stop_; ++frame) {
      const double phase = 2 * kPi * frame / 80.0;
      Eigen::Matrix3d R;
      if (spin_only_) {
        R = Eigen::AngleAxisd(phase, Eigen::Vector3d::UnitZ()).toRotationMatrix();
      } else {
        const Eigen::Vector3d lean_axis(std::cos(phase), std::sin(phase), 0);
        R = Eigen::AngleAxisd(25 * kPi / 180, lean_axis).toRotationMatrix() *
            Eigen::AngleAxisd(0.3 * std::sin(phase), Eigen::Vector3d::UnitZ()).toRotationMatrix();
      }
      Eigen::Isometry3d T_camera_MP = Eigen::Isometry3d::Identity();
      T_camera_MP.linear() = R;
      T_camera_MP.translation() =
          divot_camera - R * kTipInProbe + Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      auto b = tool_pose("M_B", frame, T_camera_MB);
      auto p = tool_pose("M_P", frame, T_camera_MP);
      surgeon_.poses->publish(b);
      surgeon_.poses->publish(p);
      std::this_thread::sleep_for(50ms);
    }
  }
  Surgeon& surgeon_;
  bool spin_only_;
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

struct Rig {
  core::ComponentRegistry registry;
  std::unique_ptr<core::Host> host;
  Surgeon* surgeon = nullptr;
  explicit Rig(int salt) {
    const int domain = 1 + static_cast<int>((::getpid() * 19 + salt) % 200);
    const std::string prefix = "lamina/test/pivot_" + std::to_string(domain);
    registration::register_components(registry);
    registry.add<Surgeon>("surgeon", "");
    core::HostOptions ho;
    ho.domain_id = domain;
    ho.heartbeats = false;
    host = std::make_unique<core::Host>(ho);
    host->add(registry, {"registration", "registration",
                         core::make_params({{"volume_prefix", prefix + "/volume"},
                                            {"tool_pose_topic", prefix + "/tool_pose"},
                                            {"command_topic", prefix + "/command"},
                                            {"calibration_topic", prefix + "/tool_calibration"},
                                            {"fiducials_topic", prefix + "/fiducials"},
                                            {"result_topic", prefix + "/result"},
                                            {"box_topic", prefix + "/box"}})});
    surgeon = &dynamic_cast<Surgeon&>(
        host->add(registry, {"surgeon", "surgeon", core::make_params({{"prefix", prefix}})}));
    host->configure_all();
    host->start_all();
    const auto deadline = std::chrono::steady_clock::now() + 10s;
    while (surgeon->commands->matched_readers() < 1 && std::chrono::steady_clock::now() < deadline)
      std::this_thread::sleep_for(10ms);
  }
  ~Rig() { host->stop_all(); }

  void calibrate(const std::string& tool, const std::string& command_id, double duration_s) {
    lamina::OperatorCommand c;
    c.command_id(command_id);
    c.action(lamina::OPERATOR_CALIBRATE_TOOL);
    c.tool_id(tool);
    c.duration_s(duration_s);
    surgeon->commands->publish(c);
  }
  // The calibration answering `command_id`.
  std::optional<lamina::ToolCalibration> answer(const std::string& command_id,
                                                std::chrono::seconds timeout) {
    std::unique_lock<std::mutex> lock(surgeon->m);
    std::optional<lamina::ToolCalibration> found;
    surgeon->cv.wait_for(lock, timeout, [&] {
      for (const auto& c : surgeon->calibrations)
        if (c.command_id().to_string() == command_id) found = c;
      return found.has_value();
    });
    return found;
  }
  std::size_t answers(const std::string& command_id) {
    std::lock_guard<std::mutex> lock(surgeon->m);
    std::size_t n = 0;
    for (const auto& c : surgeon->calibrations) n += c.command_id().to_string() == command_id;
    return n;
  }
};

}  // namespace

TEST(ToolCalibrationComponent, APivotedProbeIsCalibratedLiveWithItsResidualAndPoseCount) {
  Rig rig(3);
  Tracker tracker(*rig.surgeon, /*spin_only=*/false);
  // The console re-sends until it sees the answer: the same id starts one calibration only.
  for (int i = 0; i < 3; ++i) rig.calibrate("M_P", "cal-1", 4.0);
  const auto c = rig.answer("cal-1", 20s);
  ASSERT_TRUE(c) << "no ToolCalibration for the command";
  ASSERT_TRUE(c->accepted()) << c->refusal();
  EXPECT_EQ(c->point().to_string(), "probe_tip");
  EXPECT_EQ(c->tool_id().to_string(), "M_P");
  EXPECT_EQ(c->reference_frame().to_string(), "N");
  EXPECT_TRUE(c->converged());
  // 0.25 mm marker noise on a 160 mm probe: the tip to well under a millimetre.
  EXPECT_LT((imaging::vector_from_idl(c->t_tool_tip_mm()) - kTipInProbe).norm(), 0.5)
      << imaging::vector_from_idl(c->t_tool_tip_mm()).transpose();
  EXPECT_GT(c->residual_rms_mm(), 0.05);  // the noise is seen, not hidden
  EXPECT_LT(c->residual_rms_mm(), 0.5);
  EXPECT_GE(c->pose_count(), 6u);
  EXPECT_GT(c->poses_seen(), c->pose_count());  // ~80 poses in 4 s, a diverse subset solved
  EXPECT_LT(c->max_jaccard(), 0.9);
  EXPECT_GE(c->min_pair_angle_deg(), 5.0);
  std::this_thread::sleep_for(500ms);
  EXPECT_EQ(rig.answers("cal-1"), 1u);
}

TEST(ToolCalibrationComponent, ASpinAboutTheProbesOwnAxisIsRefusedWithTheReason) {
  Rig rig(7);
  Tracker tracker(*rig.surgeon, /*spin_only=*/true);
  rig.calibrate("M_P", "cal-spin", 3.0);
  const auto c = rig.answer("cal-spin", 20s);
  ASSERT_TRUE(c);
  EXPECT_FALSE(c->accepted());
  EXPECT_FALSE(c->refusal().to_string().empty());
  EXPECT_TRUE(std::isnan(c->t_tool_tip_mm().x()));  // nothing a planner could use by mistake
}

TEST(ToolCalibrationComponent, AToolItDoesNotCalibrateAndASecondCalibrationAreRefused) {
  Rig rig(11);
  Tracker tracker(*rig.surgeon, /*spin_only=*/false);
  rig.calibrate("M_X", "cal-unknown", 3.0);
  const auto unknown = rig.answer("cal-unknown", 10s);
  ASSERT_TRUE(unknown);
  EXPECT_FALSE(unknown->accepted());
  EXPECT_NE(unknown->refusal().to_string().find("probe_tools: M_P"), std::string::npos)
      << unknown->refusal();

  rig.calibrate("M_P", "cal-first", 3.0);
  std::this_thread::sleep_for(300ms);
  rig.calibrate("M_P", "cal-second", 3.0);
  const auto second = rig.answer("cal-second", 10s);
  ASSERT_TRUE(second);
  EXPECT_FALSE(second->accepted());
  EXPECT_NE(second->refusal().to_string().find("still collecting"), std::string::npos)
      << second->refusal();
  const auto first = rig.answer("cal-first", 20s);
  ASSERT_TRUE(first);
  EXPECT_TRUE(first->accepted()) << first->refusal();
}
