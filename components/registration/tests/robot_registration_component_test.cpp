// The registration component's tracker-to-robot registration over real Fast DDS, the procedure
// as a lab runs it: the block registered from the volume and the markers, the probe M_P
// pivot-calibrated live, then OPERATOR_REGISTER_ROBOT, the planner's tour (a GrindingPath of
// purpose PATH_ROBOT_REGISTRATION, sent here by the test), the arm's RobotState while it stops
// at six stations, and the probe touching the burr at each stop with a Vicra's noise. The
// Registration answering the command must be valid with T_RN close to the truth, and the
// refusals must say why: a probe not calibrated, a touch off the burr.
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <condition_variable>
#include <cstdio>
#include <fstream>
#include <mutex>
#include <random>
#include <thread>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/registration/registration_component.hpp"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "robotPubSubTypes.h"
#include "trackerPubSubTypes.h"
#include "volumePubSubTypes.h"

using namespace std::chrono_literals;
using namespace lamina;

namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kBurrRadiusMm = 1.5;
const Eigen::Vector3d kTipInProbe(0.0, 0.0, -160.0);

Eigen::Isometry3d rigid(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

class Lab : public core::Component {
 public:
  explicit Lab(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto p = params().require<std::string>("prefix");
    info = &declare_output<lamina::VolumeInfoPubSubType>(p + "/volume/info", "latched");
    chunks = &declare_output<lamina::VolumeChunkPubSubType>(p + "/volume/chunks", "bulk");
    core::QosOverrides tracker_rate;
    tracker_rate.deadline = std::chrono::milliseconds(150);
    poses =
        &declare_output<lamina::ToolPosePubSubType>(p + "/tool_pose", "telemetry", tracker_rate);
    core::QosOverrides robot_rate;
    robot_rate.deadline = std::chrono::milliseconds(24);
    states =
        &declare_output<lamina::RobotStatePubSubType>(p + "/robot_state", "telemetry", robot_rate);
    paths = &declare_output<lamina::GrindingPathPubSubType>(p + "/path", "latched");
    commands = &declare_output<lamina::OperatorCommandPubSubType>(p + "/command", "command");
    declare_input<lamina::RegistrationPubSubType>(
        p + "/result", "latched", [this](const lamina::Registration& r, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          results.push_back(r);
          cv.notify_all();
        });
    declare_input<lamina::ToolCalibrationPubSubType>(
        p + "/tool_calibration", "latched",
        [this](const lamina::ToolCalibration& c, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          calibrations.push_back(c);
          cv.notify_all();
        });
  }
  core::Output<lamina::VolumeInfo>* info = nullptr;
  core::Output<lamina::VolumeChunk>* chunks = nullptr;
  core::Output<lamina::ToolPose>* poses = nullptr;
  core::Output<lamina::RobotState>* states = nullptr;
  core::Output<lamina::GrindingPath>* paths = nullptr;
  core::Output<lamina::OperatorCommand>* commands = nullptr;
  std::mutex m;
  std::condition_variable cv;
  std::vector<lamina::Registration> results;
  std::vector<lamina::ToolCalibration> calibrations;

  std::optional<lamina::Registration> answer_to(const std::string& id, std::chrono::seconds t) {
    std::unique_lock<std::mutex> lock(m);
    std::optional<lamina::Registration> found;
    cv.wait_for(lock, t, [&] {
      for (const auto& r : results)
        if (r.command_id().to_string() == id) found = r;
      return found.has_value();
    });
    return found;
  }
};

lamina::ToolPose tool_pose(const std::string& id, std::uint32_t frame, const Eigen::Isometry3d& T) {
  lamina::ToolPose p;
  p.tool_id(id);
  p.header().stamp_ns(core::realtime_ns());
  p.status(lamina::TOOL_VALID);
  p.frame_number(frame);
  p.rms_error_mm(0.1);
  const Eigen::Quaterniond q(T.rotation());
  p.pose_camera().orientation().w(q.w());
  p.pose_camera().orientation().x(q.x());
  p.pose_camera().orientation().y(q.y());
  p.pose_camera().orientation().z(q.z());
  p.pose_camera().position_mm(imaging::vector_to_idl(T.translation()));
  return p;
}

// The world: the camera sees M_B, the block's M_R and the probe; the robot's base stands at
// T_camera_robot. Only this test knows it.
struct World {
  Eigen::Isometry3d T_camera_MB = rigid(-0.4, {1, 0.2, 0}, {-50, 30, 1500});
  Eigen::Isometry3d T_N_I = rigid(0.7, {0.3, -1, 0.4}, {120, -40, 900});
  Eigen::Isometry3d T_robot_N = rigid(2.1, {0.2, 0.9, -0.3}, {-400, 1300, 500});
  Eigen::Vector3d divot_camera{20, 10, 1400};
  Eigen::Isometry3d T_robot_MRB = rigid(0.5, {0, 0, 1}, {150, -200, 60});  // on the base
};

class Tracker {
 public:
  enum class Probe { Pivot, Touch };
  Tracker(Lab& lab, const World& w, const Eigen::Isometry3d& T_image_MR)
      : lab_(lab), w_(w), T_camera_MR_(w.T_camera_MB * w.T_N_I * T_image_MR) {
    thread_ = std::thread([this] { run(); });
  }
  ~Tracker() {
    stop_ = true;
    thread_.join();
  }
  // The probe touches the burr ball (centre in R) from its side, off by `error_mm` in N.
  void touch(const Eigen::Vector3d& ball_centre_robot_mm, const Eigen::Vector3d& error_mm) {
    std::lock_guard<std::mutex> lock(m_);
    probe_ = Probe::Touch;
    ball_robot_ = ball_centre_robot_mm;
    error_ = error_mm;
  }
  void lift() {
    std::lock_guard<std::mutex> lock(m_);
    probe_ = Probe::Pivot;
  }
  // M_B knocked on its clamp: its true pose moves by `offset_mm` (camera frame) from now on.
  void bump_base(const Eigen::Vector3d& offset_mm) {
    std::lock_guard<std::mutex> lock(m_);
    base_offset_ += offset_mm;
  }

 private:
  void run() {
    std::mt19937_64 rng(11);
    std::normal_distribution<double> noise(0.0, 0.25 / std::sqrt(3.0));  // Vicra, 3-D RMS
    auto noisy = [&](Eigen::Isometry3d T) {
      T.translation() += Eigen::Vector3d(noise(rng), noise(rng), noise(rng));
      return T;
    };
    for (std::uint32_t frame = 1; !stop_; ++frame) {
      Eigen::Isometry3d T_camera_MP = Eigen::Isometry3d::Identity();
      Eigen::Isometry3d T_camera_MB = w_.T_camera_MB;
      {
        std::lock_guard<std::mutex> lock(m_);
        T_camera_MB.translation() += base_offset_;
        if (probe_ == Probe::Pivot) {
          const double phase = 2 * kPi * frame / 80.0;
          const Eigen::Vector3d lean(std::cos(phase), std::sin(phase), 0);
          T_camera_MP.linear() =
              Eigen::AngleAxisd(25 * kPi / 180, lean).toRotationMatrix() *
              Eigen::AngleAxisd(0.3 * std::sin(phase), Eigen::Vector3d::UnitZ()).toRotationMatrix();
          T_camera_MP.translation() = w_.divot_camera - T_camera_MP.linear() * kTipInProbe;
        } else {
          // Square on: the probe's axis through the ball's centre, its tip on the surface.
          const Eigen::Isometry3d T_camera_robot = w_.T_camera_MB * w_.T_robot_N.inverse();
          const Eigen::Vector3d c = T_camera_robot * ball_robot_ + w_.T_camera_MB.linear() * error_;
          const Eigen::Vector3d d = Eigen::Vector3d(0.3, 0.2, -1).normalized();  // towards camera
          T_camera_MP.linear() =
              Eigen::Quaterniond::FromTwoVectors(kTipInProbe.normalized(), -d).toRotationMatrix();
          T_camera_MP.translation() = c + kBurrRadiusMm * d - T_camera_MP.linear() * kTipInProbe;
        }
      }
      auto b = tool_pose("M_B", frame, noisy(T_camera_MB));
      auto r = tool_pose("M_R", frame, noisy(T_camera_MR_));
      auto p = tool_pose("M_P", frame, noisy(T_camera_MP));
      // The marker on the robot's base, where the robot stands.
      auto rb =
          tool_pose("M_RB", frame, noisy(w_.T_camera_MB * w_.T_robot_N.inverse() * w_.T_robot_MRB));
      lab_.poses->publish(b);
      lab_.poses->publish(r);
      lab_.poses->publish(p);
      lab_.poses->publish(rb);
      std::this_thread::sleep_for(50ms);
    }
  }
  Lab& lab_;
  World w_;
  Eigen::Isometry3d T_camera_MR_;
  std::mutex m_;
  Probe probe_ = Probe::Pivot;
  Eigen::Vector3d ball_robot_ = Eigen::Vector3d::Zero(), error_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d base_offset_ = Eigen::Vector3d::Zero();
  std::atomic<bool> stop_{false};
  std::thread thread_;
};

// The tool pointing down, tilted `tilt_deg` about a horizontal axis turned 135 degrees per station.
Eigen::Matrix3d tool_rotation(double tilt_deg, std::size_t station) {
  const double phi = 135.0 * static_cast<double>(station) * kPi / 180.0;
  return Eigen::AngleAxisd(tilt_deg * kPi / 180.0, Eigen::Vector3d(std::cos(phi), std::sin(phi), 0))
             .toRotationMatrix() *
         Eigen::AngleAxisd(kPi, Eigen::Vector3d::UnitY()).toRotationMatrix();
}

lamina::RobotState robot_state(const Eigen::Vector3d& tip_mm, double speed_mm_s, bool running,
                               const Eigen::Matrix3d& R = tool_rotation(0, 0)) {
  lamina::RobotState s;
  s.header().stamp_ns(core::realtime_ns());
  s.tcp_position_m({tip_mm.x() / 1e3, tip_mm.y() / 1e3, tip_mm.z() / 1e3});
  const Eigen::AngleAxisd aa(R);
  const Eigen::Vector3d rv = aa.axis() * aa.angle();
  s.tcp_rotvec_rad({rv.x(), rv.y(), rv.z()});  // the ball's centre r_b behind the tip
  s.tcp_speed_m_s({speed_mm_s / 1e3, 0, 0, 0, 0, 0});
  s.program_running(running);
  s.connected(true);
  s.robot_mode(7);
  s.safety_mode(1);
  return s;
}

struct Rig {
  core::ComponentRegistry registry;
  std::unique_ptr<core::Host> host;
  Lab* lab = nullptr;
  imaging::PhantomModel model{imaging::PhantomOptions{}};
  World world;
  std::unique_ptr<Tracker> tracker;
  // The tour's tilt, and the true bit's ball centre against the one its program assumes
  // (flange frame): the touches on a tilted tour must find it.
  double tilt_deg = 0;
  Eigen::Vector3d bit_error_flange_mm = Eigen::Vector3d::Zero();
  const Eigen::Vector3d tour_tcp_flange_mm{0.0, 0.0, 181.5};

  explicit Rig(int salt, const std::string& base_marker_file = "") {
    const int domain = 1 + static_cast<int>((::getpid() * 23 + salt) % 200);
    const std::string p = "lamina/test/robotreg_" + std::to_string(domain);
    registration::register_components(registry);
    registry.add<Lab>("lab", "");
    core::HostOptions ho;
    ho.domain_id = domain;
    ho.heartbeats = false;
    host = std::make_unique<core::Host>(ho);
    host->add(registry, {"registration", "registration",
                         core::make_params({{"volume_prefix", p + "/volume"},
                                            {"tool_pose_topic", p + "/tool_pose"},
                                            {"robot_state_topic", p + "/robot_state"},
                                            {"path_topic", p + "/path"},
                                            {"command_topic", p + "/command"},
                                            {"calibration_topic", p + "/tool_calibration"},
                                            {"fiducials_topic", p + "/fiducials"},
                                            {"result_topic", p + "/result"},
                                            {"box_topic", p + "/box"},
                                            {"average_frames", 5},
                                            {"robot_base_tool", std::string("M_RB")},
                                            {"robot_base_file", base_marker_file}})});
    lab = &dynamic_cast<Lab&>(
        host->add(registry, {"lab", "lab", core::make_params({{"prefix", p}})}));
    host->configure_all();
    host->start_all();
    const auto volume = imaging::generate_phantom(model);
    imaging::VolumeDescription d;
    d.volume_id = "phantom";
    const auto info = imaging::make_volume_info(volume, d);
    lab->info->publish(const_cast<lamina::VolumeInfo&>(info));
    lamina::VolumeChunk chunk;
    for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
      imaging::fill_volume_chunk(volume, info, i, chunk);
      lab->chunks->publish(chunk);
    }
    tracker = std::make_unique<Tracker>(*lab, world, Eigen::Isometry3d(model.T_image_markerR()));
  }
  ~Rig() {
    tracker.reset();
    host->stop_all();
  }

  void command(lamina::OperatorAction action, const std::string& id, double duration_s,
               const std::string& tool = "") {
    lamina::OperatorCommand c;
    c.command_id(id);
    c.action(action);
    c.duration_s(duration_s);
    c.tool_id(tool);
    lab->commands->publish(c);
  }

  bool calibrate_probe() {
    command(lamina::OPERATOR_CALIBRATE_TOOL, "cal-1", 4.0, "M_P");
    std::unique_lock<std::mutex> lock(lab->m);
    return lab->cv.wait_for(lock, 20s, [&] {
      for (const auto& c : lab->calibrations)
        if (c.command_id().to_string() == "cal-1") return c.accepted();
      return false;
    });
  }

  // The tour: six stations, the arm moving 0.4 s between them and standing 1.6 s at each, the
  // probe lifted while it moves and touching after 0.4 s of each stop.
  void run_tour(const std::vector<Eigen::Vector3d>& tips_robot_mm, int off_burr_station = -1) {
    lamina::GrindingPath tour;
    tour.plan_hash("xxh3_128:tour");
    tour.purpose(lamina::PATH_ROBOT_REGISTRATION);
    tour.burr_radius_mm(kBurrRadiusMm);
    tour.tcp_flange_mm(imaging::vector_to_idl(tour_tcp_flange_mm));
    tour.max_tool_tilt_deg(tilt_deg);
    tour.verified(true);
    lab->paths->publish(tour);
    std::this_thread::sleep_for(200ms);
    Eigen::Vector3d at = tips_robot_mm.front() + Eigen::Vector3d(0, 0, 50);
    for (std::size_t s = 0; s < tips_robot_mm.size(); ++s) {
      const Eigen::Vector3d from = at, to = tips_robot_mm[s];
      const Eigen::Matrix3d R = tool_rotation(tilt_deg, s);
      tracker->lift();
      for (int k = 1; k <= 50; ++k) {  // 125 Hz
        auto st = robot_state(from + (to - from) * (k / 50.0), (to - from).norm() / 0.4, true, R);
        lab->states->publish(st);
        std::this_thread::sleep_for(8ms);
      }
      at = to;
      for (int k = 0; k < 200; ++k) {
        if (k == 50) {
          const Eigen::Vector3d ball =
              to - kBurrRadiusMm * R.col(2) + R * bit_error_flange_mm;  // where it truly is
          tracker->touch(ball, static_cast<int>(s) == off_burr_station ? Eigen::Vector3d(5, 0, 0)
                                                                       : Eigen::Vector3d::Zero());
        }
        auto st = robot_state(to, 0.0, true, R);
        lab->states->publish(st);
        std::this_thread::sleep_for(8ms);
      }
    }
    tracker->lift();
    for (int k = 0; k < 125; ++k) {  // the program has ended: the component solves
      auto st = robot_state(at, 0.0, false);
      lab->states->publish(st);
      std::this_thread::sleep_for(8ms);
    }
  }
};

const std::vector<Eigen::Vector3d> kStations = {{-445, -140, 228}, {-531, -127, 222},
                                                {-544, -65, 279},  {-506, -115, 275},
                                                {-455, -72, 221},  {-480, -149, 260}};

}  // namespace

TEST(RobotRegistrationComponent, TouchesOnTheBurrGiveTrackerToRobotAndCloseTheChain) {
  Rig rig(1);
  // A tilted tour with a bit 1.27 mm off the TCP its program assumes: a fit that left the bit
  // out would put T_RN that far off at the stations.
  rig.tilt_deg = 20;
  rig.bit_error_flange_mm = Eigen::Vector3d(0.6, -0.5, 1.0);
  ASSERT_TRUE(rig.calibrate_probe()) << "the probe's pivot calibration was not accepted";
  rig.command(lamina::OPERATOR_REGISTER_ROBOT, "reg-robot-1", 60.0);
  rig.run_tour(kStations);
  const auto r = rig.lab->answer_to("reg-robot-1", 10s);
  ASSERT_TRUE(r.has_value()) << "no Registration answered the command";
  ASSERT_TRUE(r->valid()) << r->refusal();
  EXPECT_EQ(r->tracker_robot_method().to_string(), "probe_touch");
  EXPECT_EQ(r->tracker_robot_residuals_mm().size(), kStations.size());
  // At the stations' centre, T_RN within a few tenths of a millimetre of the truth.
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& s : kStations) centre += s / static_cast<double>(kStations.size());
  const Eigen::Matrix4d T_RN = imaging::transform_from_idl(r->T_robot_tracker());
  const Eigen::Vector3d c_N = rig.world.T_robot_N.inverse() * centre;
  EXPECT_LT((T_RN.topLeftCorner<3, 3>() * c_N + T_RN.topRightCorner<3, 1>() - centre).norm(), 0.5);
  // The chain: T_RI = T_RN T_NI, and the budget of both stages at the target.
  const Eigen::Matrix4d T_RI = imaging::transform_from_idl(r->T_robot_image());
  const Eigen::Matrix4d T_NI = imaging::transform_from_idl(r->T_tracker_image());
  EXPECT_LT((T_RI - T_RN * T_NI).norm(), 1e-9);
  EXPECT_GT(r->tre_image_tracker_mm(), 0.0);
  EXPECT_GT(r->tre_tracker_robot_mm(), 0.0);
  EXPECT_NEAR(r->predicted_tre_mm(),
              std::hypot(r->tre_image_tracker_mm(), r->tre_tracker_robot_mm()), 1e-9);
  EXPECT_GT(r->probe_calibration_residual_mm(), 0.0);
  // The bit, calibrated by the same touches: its ball centre in the flange frame, published.
  std::optional<lamina::ToolCalibration> bit;
  {
    std::lock_guard<std::mutex> lock(rig.lab->m);
    for (const auto& c : rig.lab->calibrations)
      if (c.tool_id().to_string() == "bit") bit = c;
  }
  ASSERT_TRUE(bit.has_value()) << "no ToolCalibration of the bit";
  EXPECT_TRUE(bit->accepted()) << bit->refusal();
  EXPECT_EQ(bit->point().to_string(), "ball_centre");
  EXPECT_EQ(bit->method().to_string(), "probe_touch_joint");
  EXPECT_EQ(bit->command_id().to_string(), "reg-robot-1");
  const Eigen::Vector3d truth =
      rig.tour_tcp_flange_mm - kBurrRadiusMm * Eigen::Vector3d::UnitZ() + rig.bit_error_flange_mm;
  const Eigen::Vector3d found(bit->t_tool_tip_mm().x(), bit->t_tool_tip_mm().y(),
                              bit->t_tool_tip_mm().z());
  EXPECT_LT((found - truth).norm(), std::max(0.5, 3 * bit->predicted_sd_mm()))
      << found.transpose() << " against " << truth.transpose();
  EXPECT_GT(bit->predicted_sd_mm(), 0.0);
  EXPECT_LT(bit->predicted_sd_mm(), 0.3);
}

TEST(RobotRegistrationComponent, RefusesWithoutACalibratedProbeAndATouchOffTheBurr) {
  Rig rig(2);
  // No probe calibration yet: refused at once, with what to do.
  rig.command(lamina::OPERATOR_REGISTER_ROBOT, "reg-robot-early", 60.0);
  const auto early = rig.lab->answer_to("reg-robot-early", 10s);
  ASSERT_TRUE(early.has_value());
  EXPECT_FALSE(early->valid());
  EXPECT_NE(early->refusal().to_string().find("calibrate it first"), std::string::npos)
      << early->refusal();
  // Calibrated, but the probe rests 5 mm beside the burr at the fourth station.
  ASSERT_TRUE(rig.calibrate_probe());
  rig.command(lamina::OPERATOR_REGISTER_ROBOT, "reg-robot-off", 60.0);
  rig.run_tour(kStations, 3);
  const auto off = rig.lab->answer_to("reg-robot-off", 10s);
  ASSERT_TRUE(off.has_value());
  EXPECT_FALSE(off->valid());
  EXPECT_NE(off->refusal().to_string().find("station 4"), std::string::npos) << off->refusal();
  EXPECT_NE(off->refusal().to_string().find("not on the burr"), std::string::npos)
      << off->refusal();
}

TEST(RobotRegistrationComponent, TheBaseMarkerIsRecordedReusedLaterAndCatchesAMovedBaseMarker) {
  const std::string file = "/tmp/lamina-test-base-marker-" + std::to_string(::getpid()) + ".json";
  std::remove(file.c_str());
  std::int64_t registered_ns = 0;
  {
    Rig rig(3, file);
    rig.tilt_deg = 20;  // the touches calibrate the bit too: the record keeps it
    ASSERT_TRUE(rig.calibrate_probe());
    rig.command(lamina::OPERATOR_REGISTER_ROBOT, "reg-robot-day1", 60.0);
    rig.run_tour(kStations);
    const auto r = rig.lab->answer_to("reg-robot-day1", 10s);
    ASSERT_TRUE(r.has_value() && r->valid()) << (r ? r->refusal().to_string() : "no answer");
    registered_ns = static_cast<std::int64_t>(r->tracker_robot_stamp_ns());
    ASSERT_TRUE(std::ifstream(file).good()) << "the base marker was not recorded";
    // M_B knocked 2 mm on its clamp: the registration no longer holds, and says why.
    const std::size_t before = rig.lab->results.size();
    rig.tracker->bump_base({2.0, 0.0, 0.0});
    std::unique_lock<std::mutex> lock(rig.lab->m);
    ASSERT_TRUE(rig.lab->cv.wait_for(lock, 10s, [&] {
      return rig.lab->results.size() > before && !rig.lab->results.back().valid();
    })) << "a moved base marker went unnoticed";
    EXPECT_NE(rig.lab->results.back().refusal().to_string().find("moved"), std::string::npos)
        << rig.lab->results.back().refusal();
  }
  // A later day: no probe, no tour; the record and the marker give T_RN, as old as day 1.
  Rig later(4, file);
  std::unique_lock<std::mutex> lock(later.lab->m);
  ASSERT_TRUE(later.lab->cv.wait_for(lock, 20s, [&] {
    return !later.lab->results.empty() && later.lab->results.back().valid();
  })) << "no registration from the base marker";
  const lamina::Registration r = later.lab->results.back();  // a copy: the list grows
  EXPECT_EQ(r.tracker_robot_method().to_string(), "base_marker");
  EXPECT_EQ(static_cast<std::int64_t>(r.tracker_robot_stamp_ns()), registered_ns);
  // ... and the bit as day 1's touches calibrated it (the same bit, mounted the same way).
  // (Another topic: it may arrive after the Registration.)
  const bool bit_from_record = later.lab->cv.wait_for(lock, 10s, [&] {
    for (const auto& c : later.lab->calibrations)
      if (c.tool_id().to_string() == "bit" && c.accepted() &&
          c.method().to_string() == "base_marker_record")
        return std::abs(c.t_tool_tip_mm().z() - 180.0) < 0.5;
    return false;
  });
  EXPECT_TRUE(bit_from_record) << "no bit calibration from the base marker record";
  EXPECT_GT(r.tre_tracker_robot_mm(), 0.0);
  Eigen::Vector3d centre = Eigen::Vector3d::Zero();
  for (const auto& s : kStations) centre += s / static_cast<double>(kStations.size());
  const Eigen::Matrix4d T_RN = imaging::transform_from_idl(r.T_robot_tracker());
  const Eigen::Vector3d c_N = later.world.T_robot_N.inverse() * centre;
  EXPECT_LT((T_RN.topLeftCorner<3, 3>() * c_N + T_RN.topRightCorner<3, 1>() - centre).norm(), 0.6);
  std::remove(file.c_str());
}
