// The simulator's bone-removal and force model (README "Grinding model"): the burr is a ball of
// radius r_b centred on the TCP. Every control cycle the ball swept from the previous to the
// current TCP position (the capsule of radius r_b around that segment) removes the bone voxels
// (HU > bone_threshold_hu) whose centres it covers, setting them to removed_value_hu. The removal
// rate is the mass removed per mm of travel, averaged over the last voxel size of travel (at most
// 1 s back), times this cycle's feed speed, so that voxel bursts do not turn into force spikes:
//     Q_m = (M_w / L_w) * |dp| / dt,   M_w = sum_removed rho(HU_v) * V_voxel over the window,
//     L_w = travel in the window (>= max spacing),   rho(HU) = clamp(1 + HU/1000, 0, 3) mg/mm^3;
// Q_m drives the force magnitude through a first-order lag (the burr's cutting is not
// instantaneous)
//     tau dF/dt = k_f * Q_m - F,
// directed from the centroid of the removed voxels towards the burr centre (the bone pushes the
// tool back), expressed in the robot base frame R. A burr that does not move, or has moved a voxel
// size through nothing but soft tissue, has a target force of zero.
#pragma once

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <memory>

#include "lamina/imaging/volume.hpp"

namespace lamina::sim::ur5 {

struct GrindingParams {
  double burr_radius_mm = 1.5;
  double bone_threshold_hu = 150.0;
  std::int16_t removed_value_hu = -1000;
  double force_gain_n_per_mg_s = 1.0;   // k_f
  double force_time_constant_s = 0.02;  // tau
};

class GrindingModel {
 public:
  // T_robot_image maps image mm into robot-base mm (a rigid 4x4).
  GrindingModel(std::shared_ptr<imaging::Volume> volume, const Eigen::Matrix4d& T_robot_image_mm,
                GrindingParams params);

  // Advances one cycle of dt seconds with the burr centre moving from prev to now (metres, R).
  void step(const Eigen::Vector3d& prev_tcp_m, const Eigen::Vector3d& tcp_m, double dt);

  const Eigen::Vector3d& force_robot_n() const { return force_robot_n_; }
  double last_removal_rate_mg_s() const { return last_rate_mg_s_; }
  std::uint64_t removed_voxels() const { return removed_voxels_; }
  double removed_mass_mg() const { return removed_mass_mg_; }
  const imaging::Volume& volume() const { return *volume_; }
  // The bone back as `original` (the same geometry; a soak grinds the same plan again): the
  // voxels, the force and its history; the removed counters keep counting.
  void restore(const imaging::Volume& original);
  const GrindingParams& params() const { return params_; }

 private:
  void remove_capsule(const Eigen::Vector3d& a_image_mm, const Eigen::Vector3d& b_image_mm,
                      double& mass_mg, Eigen::Vector3d& weighted_sum_image_mm);

  static constexpr double kMaxRateWindowS = 1.0;
  struct Cycle {
    double travel_mm = 0, mass_mg = 0, dt = 0;
  };
  std::array<Cycle, 2048> history_{};  // 1 s at up to 2 kHz
  std::size_t history_next_ = 0, history_count_ = 0;
  std::shared_ptr<imaging::Volume> volume_;
  Eigen::Matrix3d R_robot_image_;
  Eigen::Vector3d t_robot_image_mm_;
  GrindingParams params_;
  double voxel_volume_mm3_ = 0;
  Eigen::Vector3d force_robot_n_ = Eigen::Vector3d::Zero();
  Eigen::Vector3d direction_robot_ = Eigen::Vector3d::UnitZ();
  double force_magnitude_n_ = 0;
  double last_rate_mg_s_ = 0;
  std::uint64_t removed_voxels_ = 0;
  double removed_mass_mg_ = 0;
};

}  // namespace lamina::sim::ur5
