// Tracker-to-robot registration by probe touches (paper Sec. III.A, Fig. 15; METHOD §4): the
// arm carries its burr to N >= 6 stations and stands still at each; the surgeon touches the
// burr's edge with the tracked probe. Each station pairs the burr ball's centre in the robot
// frame R (RobotState's TCP, which the tour sets to the ball's tip, minus r_b along the tool
// axis) with the same centre in the tracker frame N (the probe's calibrated tip, plus r_b along
// the probe's axis: the probe touches the ball square on, so its axis points at the centre).
// That is the one place where a point on the ball's surface is converted to its centre.
//
// Pairing is by time (the samples' stamps): a station is an interval where the robot stood
// still for at least min_dwell_s, and its tracker point the mean of the latest probe_window_s
// inside that interval where the probe was still too. Only stops inside a running program count.
// Paired-point registration (rigid.hpp) gives T_robot_tracker; a station far from the fit is
// refused (a touch off the burr), as are too few stations and a degenerate set.
//
// The bit (issue 22, step 1): the robot side is the ball's centre where the program's TCP puts
// it, p_i = flange_i + R_i t_assumed. When the stations tilt the tool (the planner's tour does),
// the true centre flange_i + R_i t differs from p_i by R_i delta, delta = t - t_assumed in the
// flange frame, and that difference turns with the tool while a registration error does not:
// the fit solves T_robot_tracker and delta together, T q_i = p_i + R_i delta (alternating the
// closed-form rigid fit and the linear least squares for delta to convergence), and reports
// delta's predicted uncertainty from the fit's Jacobian. Stations in one orientation cannot
// separate the two (delta is then absorbed into T's translation): the bit is not calibrated.
// Plain C++, no DDS.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include <Eigen/Core>
#include <Eigen/Geometry>

namespace lamina::registration {

struct TouchOptions {
  std::size_t min_stations = 6;         // the paper's six positions
  double robot_still_speed_mm_s = 0.5;  // TCP slower than this: standing still
  double robot_still_spread_mm = 0.2;   // ... and within this of where it stopped
  double min_dwell_s = 1.0;             // shorter stops are not stations
  double probe_window_s = 0.5;          // the probe still over this long is a touch
  // RMS distance of its points from their mean at most this: a Vicra's probe relative to M_B
  // scatters ~0.37 mm RMS per frame (0.25 mm on each marker, 0.03 deg over the shaft), a hand
  // carrying it to the burr moves tens of mm in the window.
  double probe_still_rms_mm = 0.6;
  std::size_t min_probe_frames = 5;         // in that window (0.25 s at 20 Hz)
  double min_station_separation_mm = 10.0;  // a station this close to an earlier one is the same
  // A station farther than this from where the fit of the others puts it was not a touch on
  // the burr (the probe rested elsewhere, or touched the shank): refused, naming the station.
  double max_station_residual_mm = 1.5;
  double max_fre_mm = 1.0;
  // The bit is calibrated only when the tool's axes at the stations spread at least this much
  // (the largest angle between two of them).
  double min_tilt_spread_deg = 10.0;
  // With tilted stations the transform is fitted with the bit's offset, so the registration is
  // refused unless the offset's predicted 1-sd (worst direction) is at most max_bit_sd_mm and
  // its correction of the offset the program assumed at most max_bit_correction_mm (more: the
  // bit is not the one the drawing describes, or it is bent).
  double max_bit_sd_mm = 0.3;
  double max_bit_correction_mm = 3.0;
  // Throws core::InvalidArgument naming the field.
  void validate() const;
};

struct RobotBurrSample {
  std::int64_t stamp_ns = 0;
  Eigen::Vector3d ball_centre_robot_mm = Eigen::Vector3d::Zero();
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();  // the TCP's (= flange's) in R
  double tcp_speed_mm_s = 0;
  // Stops count only inside a running program (the tour's dwell): the arm standing at home
  // before or after it is no station, whatever the probe does then.
  bool program_running = true;
};

struct ProbeBurrSample {
  std::int64_t stamp_ns = 0;
  Eigen::Vector3d ball_centre_tracker_mm = Eigen::Vector3d::Zero();  // frame N (rel. M_B)
};

// The ball's centre from a RobotState TCP (the ball's tip, as every Lamina program sets it):
// r_b back along the TCP's z axis. tcp_rotvec_rad is the UR rotation vector.
Eigen::Vector3d ball_centre_from_tcp_mm(const Eigen::Vector3d& tcp_position_mm,
                                        const Eigen::Vector3d& tcp_rotvec_rad,
                                        double burr_radius_mm);
// A UR rotation vector as a matrix.
Eigen::Matrix3d rotation_from_rotvec(const Eigen::Vector3d& rotvec_rad);
// The ball's centre from a probe touching its edge square on: the calibrated tip plus r_b along
// the probe's axis (the direction from the marker's origin to the tip, in the marker frame).
Eigen::Vector3d ball_centre_from_probe_mm(const Eigen::Isometry3d& T_tracker_probe,
                                          const Eigen::Vector3d& tip_in_probe_mm,
                                          double burr_radius_mm);

struct TouchStation {
  Eigen::Vector3d robot_mm = Eigen::Vector3d::Zero();           // ball centre in R (assumed offset)
  Eigen::Matrix3d tool_rotation = Eigen::Matrix3d::Identity();  // in R, while standing there
  Eigen::Vector3d tracker_mm = Eigen::Vector3d::Zero();         // ball centre in N
  double robot_still_s = 0;
  std::size_t probe_frames = 0;
  std::int64_t stamp_ns = 0;  // middle of the touch window
};

struct TouchResult {
  bool accepted = false;
  std::string refusal;  // what a surgeon can act on
  Eigen::Isometry3d T_robot_tracker = Eigen::Isometry3d::Identity();
  std::vector<double> residuals_mm;  // per station, after the fit
  double fre_mm = 0;
  std::vector<TouchStation> stations;  // paired, in time order
  // The bit: calibrated when the stations tilt (bit_refusal says why not, for one orientation).
  bool bit_calibrated = false;
  std::string bit_refusal;
  Eigen::Vector3d bit_correction_flange_mm = Eigen::Vector3d::Zero();  // delta = t - t_assumed
  double bit_sd_mm = 0;                 // delta's predicted 1-sd, worst direction
  double tilt_spread_deg = 0;           // largest angle between two stations' tool axes
  std::size_t stops_without_touch = 0;  // robot still long enough but no still probe
  std::size_t robot_samples = 0, probe_samples = 0;
};

// The joint fit of T_robot_tracker and the bit's correction delta (above) on paired stations:
// T q_i = p_i + R_i delta, least squares. Throws core::InvalidArgument for a degenerate set.
struct JointTouchFit {
  Eigen::Isometry3d T_robot_tracker = Eigen::Isometry3d::Identity();
  Eigen::Vector3d bit_correction_flange_mm = Eigen::Vector3d::Zero();
  std::vector<double> residuals_mm;
  double fre_mm = 0;
  bool converged = false;
  // (J^T J)^-1 of the nine parameters (rotation of T as a small rotation vector about R's
  // origin, translation of T, delta), per unit station noise along each axis.
  Eigen::Matrix<double, 9, 9> unit_covariance = Eigen::Matrix<double, 9, 9>::Zero();
};
// That (J^T J)^-1 for stations in N, their tool rotations and a transform; throws
// core::InvalidArgument when the stations cannot separate the bit from the transform.
Eigen::Matrix<double, 9, 9> joint_touch_unit_covariance(
    const std::vector<Eigen::Vector3d>& tracker_mm,
    const std::vector<Eigen::Matrix3d>& tool_rotations, const Eigen::Isometry3d& T_robot_tracker);
// The chordal mean of rotations (the orientation a tour's tilts are spread around).
Eigen::Matrix3d mean_rotation(const std::vector<Eigen::Matrix3d>& rotations);
JointTouchFit fit_touches_with_bit(const std::vector<Eigen::Vector3d>& tracker_mm,
                                   const std::vector<Eigen::Vector3d>& robot_mm,
                                   const std::vector<Eigen::Matrix3d>& tool_rotations);

class TouchRegistration {
 public:
  explicit TouchRegistration(TouchOptions options = {});
  void add_robot(const RobotBurrSample& s);
  void add_probe(const ProbeBurrSample& s);
  // Stations found so far (the console shows them while the tour runs).
  std::vector<TouchStation> stations(std::size_t* stops_without_touch = nullptr) const;
  // Never throws for bad data: a refusal says why.
  TouchResult finish() const;

 private:
  TouchOptions options_;
  std::vector<RobotBurrSample> robot_;
  std::vector<ProbeBurrSample> probe_;
};

}  // namespace lamina::registration
