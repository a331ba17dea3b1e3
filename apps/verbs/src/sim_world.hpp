// The simulated world the two simulators share (world.json; scripts/lib/bench_scene.py writes
// it): where the robot's base stands in the camera's frame and the true bit on the robot's
// flange. The UR5 simulator grinds with that bit; the NDI simulator sees the arm through
// RobotInView, which reads the UR5 simulator's real-time stream (30003) as a camera sees the
// real arm, and places a touching probe on the burr from it. Only the simulators (and the report,
// afterwards) read this file: it is the world's truth.
#pragma once

#include <atomic>
#include <cstdint>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include <Eigen/Geometry>

#include "ndi_sim.hpp"

namespace lamina::verbs {

// A tracked marker fixed to a body of the world: on the patient (the base marker M_B clamped to
// a spinous process, the block's M_R; pose in the image frame, so it moves with the patient) or
// on the robot's base (M_RB; pose in R).
struct WorldMarker {
  enum class Body { Patient, Robot };
  std::string tool_id;
  Body body = Body::Patient;
  Eigen::Isometry3d T_body_marker = Eigen::Isometry3d::Identity();  // mm
};

struct SimWorld {
  Eigen::Isometry3d T_camera_robot = Eigen::Isometry3d::Identity();  // mm
  // The patient's image in the camera frame (mm): the UR5 simulator grinds the volume there.
  Eigen::Isometry3d T_camera_image = Eigen::Isometry3d::Identity();
  Eigen::Vector3d ball_centre_flange_mm = Eigen::Vector3d(0, 0, 180);  // the true bit
  double burr_radius_mm = 1.5;
  std::vector<WorldMarker> markers;  // may be empty: the NDI scene then places every tool
  // The divot the probe is pivoted in (camera frame, mm); unset: the scene's pivot_mm.
  std::optional<Eigen::Vector3d> probe_divot_camera_mm;
};

// Throws core::Error naming the file and the field.
SimWorld load_sim_world(const std::string& path);

// Puts the world's markers and divot into the NDI simulator's scene: each world marker must be a
// tool of the scene (its behaviour: static on the patient, robot_mounted on the robot) that the
// scene does not place itself; a pivoting or touching probe without its own pivot_mm pivots in
// the world's divot. Throws core::Error naming the tool.
void place_in_world(const SimWorld& world, sim::ndi::Scene& scene);
// Every tool of the scene has a pose (from the scene or the world); throws core::Error naming
// the first that has none.
void require_placed(const sim::ndi::Scene& scene);

class RobotInView {
 public:
  // Connects (and reconnects) to the UR5 simulator's real-time port on host:port.
  RobotInView(SimWorld world, std::string host, std::uint16_t port);
  ~RobotInView();
  RobotInView(const RobotInView&) = delete;
  RobotInView& operator=(const RobotInView&) = delete;
  // The burr now; none before the first packet or when the stream is older than 0.5 s.
  std::optional<sim::ndi::BurrView> view() const;
  std::uint64_t packets() const { return packets_.load(); }

 private:
  void run();
  SimWorld world_;
  std::string host_;
  std::uint16_t port_;
  std::atomic<bool> stop_{false};
  std::atomic<std::uint64_t> packets_{0};
  mutable std::mutex m_;
  std::optional<Eigen::Vector3d> home_robot_mm_, anchor_robot_mm_;
  Eigen::Vector3d centre_robot_mm_ = Eigen::Vector3d::Zero(),
                  axis_robot_ = Eigen::Vector3d::UnitZ();
  std::int64_t anchor_ns_ = 0, last_ns_ = 0;
  std::thread thread_;
};

}  // namespace lamina::verbs
