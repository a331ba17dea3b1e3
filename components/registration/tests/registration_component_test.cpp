// The registration component over real Fast DDS: the phantom's volume and simulated tracker
// poses of M_B and M_R in, FiducialSet and Registration out, with the known T_NI recovered.
#include <unistd.h>

#include <condition_variable>
#include <mutex>

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include "lamina/core/host.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/registration/error_budget.hpp"
#include "lamina/imaging_dds/box_transport.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/registration/quality.hpp"
#include "lamina/registration/registration_component.hpp"
#include "imagingPubSubTypes.h"
#include "registrationPubSubTypes.h"
#include "trackerPubSubTypes.h"
#include "volumePubSubTypes.h"

using namespace std::chrono_literals;
using namespace lamina;

namespace {

class Bench : public core::Component {
 public:
  explicit Bench(core::ComponentContext ctx) : Component(std::move(ctx)) {
    const auto p = params().require<std::string>("prefix");
    info = &declare_output<lamina::VolumeInfoPubSubType>(p + "/volume/info", "latched");
    chunks = &declare_output<lamina::VolumeChunkPubSubType>(p + "/volume/chunks", "bulk");
    core::QosOverrides rate;
    rate.deadline = std::chrono::milliseconds(150);
    poses = &declare_output<lamina::ToolPosePubSubType>(p + "/tool_pose", "telemetry", rate);
    boxes = &declare_output<lamina::BoundingBoxPubSubType>(p + "/box", "command");
    declare_input<lamina::RegistrationPubSubType>(
        p + "/result", "latched", [this](const lamina::Registration& r, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          results.push_back(r);
          cv.notify_all();
        });
    declare_input<lamina::FiducialSetPubSubType>(
        p + "/fiducials", "latched", [this](const lamina::FiducialSet& f, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          fiducials.push_back(f);
          cv.notify_all();
        });
  }
  core::Output<lamina::VolumeInfo>* info = nullptr;
  core::Output<lamina::VolumeChunk>* chunks = nullptr;
  core::Output<lamina::ToolPose>* poses = nullptr;
  core::Output<lamina::BoundingBox>* boxes = nullptr;
  std::mutex m;
  std::condition_variable cv;
  std::vector<lamina::Registration> results;
  std::vector<lamina::FiducialSet> fiducials;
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
  p.pose_camera().position_mm().x(T_camera_tool.translation().x());
  p.pose_camera().position_mm().y(T_camera_tool.translation().y());
  p.pose_camera().position_mm().z(T_camera_tool.translation().z());
  return p;
}

Eigen::Isometry3d rigid(double angle, const Eigen::Vector3d& axis, const Eigen::Vector3d& t) {
  Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
  T.linear() = Eigen::AngleAxisd(angle, axis.normalized()).toRotationMatrix();
  T.translation() = t;
  return T;
}

}  // namespace

// Also: each ball's residual on the fiducials topic after registering, and the TRE predicted at
// the surgeon's box (the planned target) once there is one, for the same measurement (same id
// and stamp: the box moves the target, not the estimate's age).
TEST(RegistrationComponent, RecoversTheImageToTrackerTransform) {
  const int domain = 1 + static_cast<int>((::getpid() * 13 + 5) % 200);
  const std::string prefix = "lamina/test/reg_" + std::to_string(domain);
  core::ComponentRegistry registry;
  registration::register_components(registry);
  registry.add<Bench>("bench", "");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.heartbeats = false;
  core::Host host(ho);
  host.add(registry,
           {"registration", "registration",
            core::make_params({{"volume_prefix", prefix + "/volume"},
                               {"tool_pose_topic", prefix + "/tool_pose"},
                               {"fiducials_topic", prefix + "/fiducials"},
                               {"result_topic", prefix + "/result"},
                               {"box_topic", prefix + "/box"},
                               {"average_frames", 5},
                               {"T_robot_tracker",
                                std::vector<std::vector<double>>{
                                    {1, 0, 0, 100}, {0, 1, 0, 0}, {0, 0, 1, 0}, {0, 0, 0, 1}}}})});
  auto& bench = dynamic_cast<Bench&>(
      host.add(registry, {"bench", "bench", core::make_params({{"prefix", prefix}})}));
  host.configure_all();
  host.start_all();

  const imaging::PhantomModel model{imaging::PhantomOptions{}};
  const auto volume = imaging::generate_phantom(model);
  imaging::VolumeDescription d;
  d.volume_id = "phantom";
  const auto info = imaging::make_volume_info(volume, d);
  bench.info->publish(const_cast<lamina::VolumeInfo&>(info));
  lamina::VolumeChunk chunk;
  for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
    imaging::fill_volume_chunk(volume, info, i, chunk);
    bench.chunks->publish(chunk);
  }
  {
    std::unique_lock<std::mutex> lock(bench.m);
    ASSERT_TRUE(bench.cv.wait_for(lock, 30s, [&] { return !bench.fiducials.empty(); }))
        << "no FiducialSet";
    EXPECT_EQ(bench.fiducials.front().fiducials().size(), 6u);
  }

  // Ground truth: where the image sits in the tracker's base-marker frame N.
  const Eigen::Isometry3d T_N_I = rigid(0.7, {0.3, -1, 0.4}, {120, -40, 900});
  const Eigen::Isometry3d T_camera_MB = rigid(-0.4, {1, 0.2, 0}, {-50, 30, 1500});
  const Eigen::Isometry3d T_image_MR(model.T_image_markerR());
  const Eigen::Isometry3d T_camera_MR = T_camera_MB * T_N_I * T_image_MR;
  for (std::uint32_t frame = 1; frame <= 200; ++frame) {
    auto b = tool_pose("M_B", frame, T_camera_MB);
    auto r = tool_pose("M_R", frame, T_camera_MR);
    bench.poses->publish(b);
    bench.poses->publish(r);
    std::unique_lock<std::mutex> lock(bench.m);
    if (bench.cv.wait_for(lock, 20ms, [&] { return !bench.results.empty(); })) break;
  }
  std::unique_lock<std::mutex> lock(bench.m);
  ASSERT_TRUE(bench.cv.wait_for(lock, 10s, [&] { return !bench.results.empty(); }))
      << "no Registration";
  const auto& reg = bench.results.front();
  Eigen::Matrix4d T;
  for (int r = 0; r < 4; ++r)
    for (int c = 0; c < 4; ++c) T(r, c) = reg.T_tracker_image().m()[static_cast<size_t>(4 * r + c)];
  // The image fiducials are found to ~0.02 mm; over a ~20 mm block that bounds the transform.
  const Eigen::Vector3d probe = volume.index_to_physical(Eigen::Vector3d(100, 100, 80));
  EXPECT_LT((T.topLeftCorner<3, 3>() * probe + T.topRightCorner<3, 1>() - T_N_I * probe).norm(),
            0.2);
  EXPECT_LT(reg.fre_image_tracker_mm(), 0.05);
  EXPECT_GT(reg.predicted_tre_mm(), 0.0);
  EXPECT_TRUE(reg.valid());
  EXPECT_DOUBLE_EQ(reg.T_robot_image().m()[3],
                   T(0, 3) + 100.0);  // chained with T_RN (a pure shift)
}

TEST(RegistrationComponent, PublishesEachBallsResidualAndTheTreAtTheSurgeonsBox) {
  const int domain = 1 + static_cast<int>((::getpid() * 17 + 11) % 200);
  const std::string prefix = "lamina/test/reg_box_" + std::to_string(domain);
  core::ComponentRegistry registry;
  registration::register_components(registry);
  registry.add<Bench>("bench", "");
  core::HostOptions ho;
  ho.domain_id = domain;
  ho.heartbeats = false;
  core::Host host(ho);
  host.add(registry, {"registration", "registration",
                      core::make_params({{"volume_prefix", prefix + "/volume"},
                                         {"tool_pose_topic", prefix + "/tool_pose"},
                                         {"fiducials_topic", prefix + "/fiducials"},
                                         {"result_topic", prefix + "/result"},
                                         {"box_topic", prefix + "/box"},
                                         {"average_frames", 5}})});
  auto& bench = dynamic_cast<Bench&>(
      host.add(registry, {"bench", "bench", core::make_params({{"prefix", prefix}})}));
  host.configure_all();
  host.start_all();

  const imaging::PhantomModel model{imaging::PhantomOptions{}};
  const auto volume = imaging::generate_phantom(model);
  imaging::VolumeDescription d;
  d.volume_id = "phantom";
  const auto info = imaging::make_volume_info(volume, d);
  bench.info->publish(const_cast<lamina::VolumeInfo&>(info));
  lamina::VolumeChunk chunk;
  for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
    imaging::fill_volume_chunk(volume, info, i, chunk);
    bench.chunks->publish(chunk);
  }
  {
    std::unique_lock<std::mutex> lock(bench.m);
    ASSERT_TRUE(bench.cv.wait_for(lock, 30s, [&] { return !bench.fiducials.empty(); }));
  }
  // Each ball's residual is its share of the FRE: the image localises each ball with its own
  // small error.
  const Eigen::Isometry3d T_N_I = rigid(0.2, {0, 0, 1}, {10, 20, 800});
  const Eigen::Isometry3d T_camera_MB = rigid(0.1, {1, 0, 0}, {0, 0, 1400});
  const Eigen::Isometry3d T_camera_MR =
      T_camera_MB * T_N_I * Eigen::Isometry3d(model.T_image_markerR());
  for (std::uint32_t frame = 1; frame <= 200; ++frame) {
    auto b = tool_pose("M_B", frame, T_camera_MB);
    auto r = tool_pose("M_R", frame, T_camera_MR);
    bench.poses->publish(b);
    bench.poses->publish(r);
    std::unique_lock<std::mutex> lock(bench.m);
    if (bench.cv.wait_for(lock, 20ms, [&] { return !bench.results.empty(); })) break;
  }
  lamina::Registration at_volume_centre;
  lamina::FiducialSet registered_balls;
  {
    std::unique_lock<std::mutex> lock(bench.m);
    ASSERT_TRUE(bench.cv.wait_for(
        lock, 10s, [&] { return !bench.results.empty() && bench.fiducials.size() >= 2; }));
    at_volume_centre = bench.results.front();
    registered_balls = bench.fiducials.back();
  }
  EXPECT_NE(at_volume_centre.inputs().to_string().find("target=volume_centre"), std::string::npos)
      << at_volume_centre.inputs().to_string();
  ASSERT_EQ(registered_balls.fiducials().size(), 6u);
  EXPECT_EQ(registered_balls.set_id().to_string(),
            at_volume_centre.registration_id().to_string() + "/fiducials");
  double sum_sq = 0;
  registration::Points balls_I;
  for (const auto& f : registered_balls.fiducials()) {
    EXPECT_GE(f.residual_mm(), 0.0);
    sum_sq += f.residual_mm() * f.residual_mm();
    balls_I.push_back(imaging::vector_from_idl(f.position_mm()));
  }
  EXPECT_NEAR(std::sqrt(sum_sq / 6.0), at_volume_centre.fre_image_tracker_mm(), 1e-9);

  // The surgeon places a box 30 mm off the volume's centre: the TRE is predicted there.
  const auto bounds = volume.physical_bounds();
  const Eigen::Vector3d centre = 0.5 * (bounds.min_mm + bounds.max_mm);
  imaging::BoundingBox box;
  box.box_id = "lamina_l4";
  box.bounds_mm = {centre.x() + 25, centre.x() + 35, centre.y() - 5,
                   centre.y() + 5,  centre.z() - 3,  centre.z() + 3};
  auto box_sample = imaging::box_to_idl(box, 2);
  bench.boxes->publish(box_sample);
  std::unique_lock<std::mutex> lock(bench.m);
  ASSERT_TRUE(bench.cv.wait_for(lock, 10s, [&] { return bench.results.size() >= 2; }))
      << "no Registration for the box";
  const auto& at_box = bench.results.back();
  EXPECT_EQ(at_box.registration_id().to_string(), at_volume_centre.registration_id().to_string());
  EXPECT_EQ(at_box.header().stamp_ns(), at_volume_centre.header().stamp_ns());
  const Eigen::Vector3d target = imaging::vector_from_idl(at_box.target_image_mm());
  EXPECT_LT((target - (centre + Eigen::Vector3d(30, 0, 0))).norm(), 1e-9);
  EXPECT_NEAR(
      at_box.predicted_tre_mm(),
      registration::image_tracker_budget(balls_I, target, at_box.fre_image_tracker_mm(), 0.25, 5)
          .tre_mm,
      1e-12);
  EXPECT_NE(at_box.predicted_tre_mm(), at_volume_centre.predicted_tre_mm());
  EXPECT_NE(at_box.inputs().to_string().find("target=box:lamina_l4@2"), std::string::npos)
      << at_box.inputs().to_string();
}
