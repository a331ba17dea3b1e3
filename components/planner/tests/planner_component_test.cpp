// The planner component over real Fast DDS on loopback: pairs, registration, tool calibration
// and the volume in; a verified GrindingPath and its MotionProgram (same hash, the same path as
// make_plan gives) out; an invalid registration gives a refused path and no program.
#include <unistd.h>

#include <condition_variable>
#include <mutex>
#include <thread>

#include <gtest/gtest.h>

#include "imagingPubSubTypes.h"
#include "lamina/core/clock.hpp"
#include "lamina/core/host.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/imaging_dds/geometry.hpp"
#include "lamina/imaging_dds/volume_transport.hpp"
#include "lamina/planner/plan.hpp"
#include "lamina/planner/planner_component.hpp"
#include "lamina/urscript/urscript.hpp"
#include "planningPubSubTypes.h"
#include "registrationPubSubTypes.h"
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
    pairs = &declare_output<lamina::SurfacePairsPubSubType>(p + "/pairs", "latched");
    registration = &declare_output<lamina::RegistrationPubSubType>(p + "/registration", "latched");
    calibration = &declare_output<lamina::ToolCalibrationPubSubType>(p + "/calibration", "latched");
    declare_input<lamina::GrindingPathPubSubType>(
        p + "/path", "latched", [this](const lamina::GrindingPath& s, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          paths.push_back(s);
          cv.notify_all();
        });
    declare_input<lamina::MotionProgramPubSubType>(
        p + "/program", "command", [this](const lamina::MotionProgram& s, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          programs.push_back(s);
          cv.notify_all();
        });
  }
  core::Output<lamina::VolumeInfo>* info = nullptr;
  core::Output<lamina::VolumeChunk>* chunks = nullptr;
  core::Output<lamina::SurfacePairs>* pairs = nullptr;
  core::Output<lamina::Registration>* registration = nullptr;
  core::Output<lamina::ToolCalibration>* calibration = nullptr;
  std::mutex m;
  std::condition_variable cv;
  std::vector<lamina::GrindingPath> paths;
  std::vector<lamina::MotionProgram> programs;
};

struct Scene {
  imaging::PhantomModel model{[] {
    imaging::PhantomOptions o;
    o.noise_sigma_hu = 0;
    o.fov_mm = Eigen::Vector3d(44, 44, 34);
    return o;
  }()};
  imaging::Volume volume = imaging::generate_phantom(model);
  planner::SurfaceGrid grid;
  Scene() {
    const auto box = model.default_box();
    grid.volume_id = "phantom-test";
    grid.box_id = box.box_id;
    grid.rows = 5;
    grid.cols = 7;
    grid.up_image = model.up_direction_image();
    const auto& b = box.bounds_mm;
    for (std::uint32_t r = 0; r < grid.rows; ++r) {
      for (std::uint32_t c = 0; c < grid.cols; ++c) {
        const double xb = b[0] + 0.6 + (b[1] - b[0] - 1.2) * c / (grid.cols - 1);
        const double yb = b[2] + 0.6 + (b[3] - b[2] - 1.2) * r / (grid.rows - 1);
        const Eigen::Vector3d a =
            model.image_to_anat((box.T_image_box * Eigen::Vector4d(xb, yb, b[5], 1)).head<3>());
        planner::SurfaceCell cell;
        cell.row = r;
        cell.col = c;
        cell.upper_hit = cell.lower_hit = true;
        cell.upper_image_mm =
            model.anat_to_image({a.x(), a.y(), model.upper_surface_z(a.x(), a.y())});
        cell.lower_image_mm =
            model.anat_to_image({a.x(), a.y(), model.lower_surface_z(a.x(), a.y())});
        grid.cells.push_back(cell);
      }
    }
  }
};

lamina::SurfacePairs pairs_to_idl(const planner::SurfaceGrid& g) {
  lamina::SurfacePairs s;
  s.volume_id(g.volume_id);
  s.box_id(g.box_id);
  s.rows(g.rows);
  s.cols(g.cols);
  s.up_direction(imaging::vector_to_idl(g.up_image));
  for (const auto& c : g.cells) {
    lamina::SurfacePair p;
    p.row(c.row);
    p.col(c.col);
    p.upper_hit(c.upper_hit);
    p.lower_hit(c.lower_hit);
    p.upper_mm(imaging::vector_to_idl(c.upper_image_mm));
    p.lower_mm(imaging::vector_to_idl(c.lower_image_mm));
    s.pairs().push_back(p);
  }
  return s;
}

Eigen::Matrix4d T_robot_image() {
  Eigen::Matrix4d T = Eigen::Matrix4d::Identity();
  T.topLeftCorner<3, 3>() = imaging::rotation_about_axis(Eigen::Vector3d(0, 0, 1), 180.0);
  T.topRightCorner<3, 1>() = Eigen::Vector3d(420, -30, 140);
  return T;
}

struct Rig {
  int domain = 1 + static_cast<int>((::getpid() * 11 + 5) % 200);
  std::string prefix = "lamina/test/planner_" + std::to_string(domain);
  core::ComponentRegistry registry;
  std::unique_ptr<core::Host> host;
  Bench* bench = nullptr;
  Rig() {
    planner::register_components(registry);
    registry.add<Bench>("bench", "");
    core::HostOptions ho;
    ho.domain_id = domain;
    ho.heartbeats = false;
    host = std::make_unique<core::Host>(ho);
    host->add(registry, {"planner", "planner",
                         core::make_params({{"volume_prefix", prefix + "/volume"},
                                            {"pairs_topic", prefix + "/pairs"},
                                            {"registration_topic", prefix + "/registration"},
                                            {"calibration_topic", prefix + "/calibration"},
                                            {"path_topic", prefix + "/path"},
                                            {"program_topic", prefix + "/program"},
                                            {"tool_id", "bit"}})});
    bench = &dynamic_cast<Bench&>(
        host->add(registry, {"bench", "bench", core::make_params({{"prefix", prefix}})}));
    host->configure_all();
    host->start_all();
  }
  // The bit calibrated at the ball's centre (0, 0, 182.5) unless told otherwise.
  void send_all(const Scene& s, bool registration_valid,
                const Eigen::Vector3d& calibrated_mm = Eigen::Vector3d(0, 0, 182.5),
                const std::string& point = "ball_centre") {
    imaging::VolumeDescription d;
    d.volume_id = s.grid.volume_id;
    auto info = imaging::make_volume_info(s.volume, d);
    bench->info->publish(info);
    lamina::VolumeChunk chunk;
    for (std::uint32_t i = 0; i < info.chunk_count(); ++i) {
      imaging::fill_volume_chunk(s.volume, info, i, chunk);
      ASSERT_TRUE(bench->chunks->publish(chunk));
    }
    lamina::ToolCalibration cal;
    cal.tool_id("bit");
    cal.t_tool_tip_mm(imaging::vector_to_idl(calibrated_mm));
    cal.point(point);
    cal.converged(true);
    cal.accepted(true);
    bench->calibration->publish(cal);
    lamina::Registration reg;
    reg.header().stamp_ns(core::realtime_ns());
    reg.registration_id("reg-test");
    imaging::transform_to_idl(T_robot_image(), reg.T_robot_image());
    reg.valid(registration_valid);
    bench->registration->publish(reg);
    auto pairs = pairs_to_idl(s.grid);
    bench->pairs->publish(pairs);
  }
};

const Scene& scene() {
  static const Scene s;
  return s;
}

// What make_plan gives for the scene with the rig's registration and the bit's ball centre at
// (0, 0, 182.5) mm in the flange frame.
planner::Plan direct_plan() {
  planner::RegistrationInput reg;
  reg.registration_id = "reg-test";
  reg.T_robot_image = T_robot_image();
  reg.valid = true;
  reg.stamp_ns = core::realtime_ns();
  planner::PlanOptions o;
  o.tcp_offset_mm = Eigen::Vector3d(0, 0, 182.5);
  return planner::make_plan(scene().grid, scene().volume, reg, o, core::realtime_ns());
}

}  // namespace

TEST(PlannerComponent, PublishesAVerifiedPathAndItsProgram) {
  Rig rig;
  rig.send_all(scene(), true);
  std::unique_lock<std::mutex> lock(rig.bench->m);
  ASSERT_TRUE(rig.bench->cv.wait_for(
      lock, 30s, [&] { return !rig.bench->paths.empty() && !rig.bench->programs.empty(); }))
      << "paths " << rig.bench->paths.size() << ", programs " << rig.bench->programs.size();
  const auto path = rig.bench->paths.back();
  const auto program = rig.bench->programs.back();
  lock.unlock();
  EXPECT_TRUE(path.verified());
  EXPECT_EQ(path.plan_hash().to_string().rfind("xxh3_128:", 0), 0u);
  EXPECT_EQ(program.plan_hash(), path.plan_hash());
  EXPECT_EQ(program.waypoint_count(), path.waypoints().size());
  // The same plan as the algorithm gives directly (apart from the registration's time stamp,
  // which the hash does not cover).
  const auto want = direct_plan();
  ASSERT_TRUE(want.verified());
  EXPECT_EQ(path.plan_hash().to_string(), want.plan_hash);
  EXPECT_EQ(program.script(), want.urscript);
  const auto parsed = urscript::parse_program(program.script());
  ASSERT_FALSE(parsed.statements.empty());
  const auto* tcp = std::get_if<urscript::SetTcp>(&parsed.statements.front());
  ASSERT_NE(tcp, nullptr);
  EXPECT_NEAR(tcp->tcp.position_m.z(), 0.1825 + 0.0015, 1e-9);  // the ball's centre + r_b: its tip
  // Up in the robot frame is the registration's rotation applied to N_d.
  const Eigen::Vector3d up =
      T_robot_image().topLeftCorner<3, 3>() * scene().model.up_direction_image();
  EXPECT_NEAR(path.up_direction_robot().x(), up.x(), 1e-9);
  EXPECT_NEAR(path.up_direction_robot().z(), up.z(), 1e-9);
}

// The one quantity: a calibration at the bit's edge (r_b = 1.5 mm beyond the centre along
// flange +z) plans the same path as one at the ball's centre.
TEST(PlannerComponent, ACalibrationAtTheBallsEdgeGivesTheSamePathAsOneAtItsCentre) {
  const auto centre = direct_plan();
  ASSERT_TRUE(centre.verified());
  Rig rig;
  rig.send_all(scene(), true, Eigen::Vector3d(0, 0, 184.0), "ball_edge");
  std::unique_lock<std::mutex> lock(rig.bench->m);
  ASSERT_TRUE(rig.bench->cv.wait_for(lock, 30s, [&] { return !rig.bench->paths.empty(); }));
  EXPECT_EQ(rig.bench->paths.back().plan_hash().to_string(), centre.plan_hash);
}

// A probe's tip is not a point of the burr: the planner does not plan with it.
TEST(PlannerComponent, AProbeTipCalibrationIsNotTakenForTheBit) {
  Rig rig;
  rig.send_all(scene(), true, Eigen::Vector3d(0, 0, 182.5), "probe_tip");
  std::unique_lock<std::mutex> lock(rig.bench->m);
  rig.bench->cv.wait_for(lock, 3s, [&] { return !rig.bench->paths.empty(); });
  EXPECT_TRUE(rig.bench->paths.empty()) << "planned with a probe tip as the bit's offset";
  // The same rig plans once the bit's own calibration arrives: one path, from that one.
  lock.unlock();
  lamina::ToolCalibration cal;
  cal.tool_id("bit");
  cal.t_tool_tip_mm(imaging::vector_to_idl(Eigen::Vector3d(0, 0, 182.5)));
  cal.point("ball_centre");
  cal.converged(true);
  cal.accepted(true);
  rig.bench->calibration->publish(cal);
  lock.lock();
  ASSERT_TRUE(rig.bench->cv.wait_for(lock, 30s, [&] { return !rig.bench->paths.empty(); }));
  EXPECT_EQ(rig.bench->paths.size(), 1u);
  EXPECT_TRUE(rig.bench->paths.back().verified());
}

TEST(PlannerComponent, AnInvalidRegistrationGivesARefusedPathAndNoProgram) {
  Rig rig;
  rig.send_all(scene(), false);
  std::unique_lock<std::mutex> lock(rig.bench->m);
  ASSERT_TRUE(rig.bench->cv.wait_for(lock, 30s, [&] { return !rig.bench->paths.empty(); }));
  EXPECT_FALSE(rig.bench->paths.back().verified());
  EXPECT_TRUE(rig.bench->paths.back().plan_hash().to_string().empty());
  rig.bench->cv.wait_for(lock, 1s, [&] { return !rig.bench->programs.empty(); });
  EXPECT_TRUE(rig.bench->programs.empty()) << "a refused plan was sent as a program";
}

namespace {
// A UR5 adapter's program port, joining late.
class LateReader : public core::Component {
 public:
  explicit LateReader(core::ComponentContext ctx) : Component(std::move(ctx)) {
    declare_input<lamina::MotionProgramPubSubType>(
        params().require<std::string>("topic"), "command",
        [this](const lamina::MotionProgram& p, const core::SampleMeta&) {
          std::lock_guard<std::mutex> lock(m);
          programs.push_back(p);
          cv.notify_all();
        });
  }
  std::mutex m;
  std::condition_variable cv;
  std::vector<lamina::MotionProgram> programs;
};
}  // namespace

TEST(PlannerComponent, AnAdapterThatJoinsLateStillGetsTheProgram) {
  Rig rig;
  rig.send_all(scene(), true);
  std::string hash;
  {
    std::unique_lock<std::mutex> lock(rig.bench->m);
    ASSERT_TRUE(rig.bench->cv.wait_for(lock, 30s, [&] { return !rig.bench->programs.empty(); }));
    hash = rig.bench->programs.front().plan_hash().to_string();
  }
  core::ComponentRegistry registry;
  registry.add<LateReader>("late", "");
  core::HostOptions ho;
  ho.domain_id = rig.domain;
  ho.heartbeats = false;
  core::Host late_host(ho);
  auto& late = dynamic_cast<LateReader&>(late_host.add(
      registry, {"late", "late", core::make_params({{"topic", rig.prefix + "/program"}})}));
  late_host.configure_all();
  late_host.start_all();
  std::unique_lock<std::mutex> lock(late.m);
  ASSERT_TRUE(late.cv.wait_for(lock, 10s, [&] { return !late.programs.empty(); }))
      << "the late reader never got the program";
  EXPECT_EQ(late.programs.front().plan_hash().to_string(), hash);
  lock.unlock();
  late_host.stop_all();
}
