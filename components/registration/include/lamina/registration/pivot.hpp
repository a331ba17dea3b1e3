// Tool offset and pivot calibration (METHOD §4, paper Fig. 5, Eq. 3-6).
//
// Input: n >= 4 poses (R_i, p_i) of a tool frame in a reference frame, recorded while the tool
// tip rests on one fixed point: the robot flange E in the robot base (tip = grinding-bit edge
// G, reference R) or the probe marker M_P in the tracker (tip = probe tip, reference N). The
// unknowns are the tip in the tool frame, t (= t_EG for the bit), and the fixed point c in the
// reference frame:  R_i t + p_i = c  for every i.
//
// Two solvers, both reporting the RMS of |R_i t + p_i - c|:
//   least_squares (default): the 3n x 6 linear system [R_i  -I] [t; c] = -p_i solved by SVD;
//     its condition number is reported and bounded.
//   sphere_iteration (the paper's Eq. 4-5 as METHOD restates them): the flange positions lie
//     on a sphere about c, so c is found by the fixed-point iteration
//       c_{k+1} = mean(p_i) + mean_i |c_k - p_i| * mean_i (c_k - p_i) / |c_k - p_i|
//     from c_0 = mean(p_i), to a tolerance or an iteration cap (converged says which), then
//     t = mean_i R_i^T (c - p_i) (Eq. 6). It converges linearly, slowly when the poses cover a
//     narrow cone; the cap is generous so that stopping early shows as converged = false.
//     It uses the positions only: if they are (nearly) coplanar, e.g. every pose tilted by the
//     same angle so that the flange positions lie on one circle, every point on the circle's
//     axis is a fixed point and c is undetermined. Such sets are refused for this method
//     (smallest over largest principal spread of the positions < min_position_spread_ratio =
//     0.05); the least-squares method, which also uses the orientations, still works on them.
//
// Pose diversity (Eq. 3): the generalised Jaccard coefficient of two rotation vectors,
// J(u, v) = u.v / (|u|^2 + |v|^2 - u.v) = u.v / (|u - v|^2 + u.v), is 1 for identical vectors
// and <= 0 for orthogonal or opposite ones. Taken literally on the flange's rotation vectors
// in the robot base, J depends on where the base frame happens to point: with the tool
// pointing down every rotation vector has a magnitude near pi, and two poses tilted 15 degrees
// apart still give J ~ 0.99. We therefore evaluate J on the rotation vectors relative to the
// set's mean orientation (jaccard_relative_to_mean = true, the default), where J compares the
// tilts themselves, and refuse a set whose most similar pair has J > max_jaccard = 0.9 (two
// tilts whose difference is under about a quarter of their size). Because J is scale-free
// (two nearly identical poses close to the mean can still have a small J) we also refuse any
// pair closer than min_pair_angle_deg = 5 degrees, and a least-squares system whose condition
// number exceeds max_condition_number = 100 (all rotations about one axis leave t unobservable
// along it; the condition number is what turns 0.05 mm of position noise into tip error).
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <cstddef>
#include <string>
#include <vector>

namespace lamina::registration {

struct ToolPoseSample {
  Eigen::Matrix3d R_ref_tool =
      Eigen::Matrix3d::Identity();  // orientation of the tool in the reference
  Eigen::Vector3d p_tool_in_ref_mm = Eigen::Vector3d::Zero();  // tool origin in the reference
};

enum class PivotMethod { kLeastSquares, kSphereIteration };
const char* to_string(PivotMethod method);  // "least_squares", "sphere_iteration"
PivotMethod pivot_method_from_string(
    const std::string& name);  // throws RegistrationError("method", ...)

struct PivotOptions {
  std::size_t min_poses = 4;
  double max_jaccard = 0.9;
  bool jaccard_relative_to_mean = true;
  double min_pair_angle_deg = 5.0;
  double max_condition_number = 100.0;
  double min_position_spread_ratio = 0.05;  // sphere iteration only (see above)
  double tolerance_mm = 1e-7;   // sphere iteration: stop when |c_{k+1} - c_k| is below this
  int max_iterations = 200000;  // sphere iteration cap
};

struct PoseDiversity {
  double max_jaccard = 0.0;  // most similar pair (Eq. 3)
  std::size_t jaccard_pair[2] = {0, 0};
  double min_pair_angle_deg = 0.0;  // closest pair, geodesic angle between orientations
  std::size_t angle_pair[2] = {0, 0};
  double condition_number = 0.0;  // of the least-squares matrix [R_i -I]
};

// Measures the set without refusing anything (beyond too few poses or non-finite values).
PoseDiversity assess_pose_diversity(const std::vector<ToolPoseSample>& poses,
                                    const PivotOptions& options = {});

struct PivotCalibration {
  PivotMethod method = PivotMethod::kLeastSquares;
  Eigen::Vector3d t_tool_tip_mm = Eigen::Vector3d::Zero();    // tip in the tool frame (t_EG)
  Eigen::Vector3d pivot_in_ref_mm = Eigen::Vector3d::Zero();  // fixed point c
  std::vector<double> residuals_mm;                           // |R_i t + p_i - c|
  double residual_rms_mm = 0.0;
  PoseDiversity diversity;
  int iterations = 0;     // sphere iteration only
  bool converged = true;  // sphere iteration: false when the cap was reached first
};

// Checks the poses (count, finiteness, rotation matrices orthonormal with det +1, diversity as
// above) and calibrates. Every refusal is a RegistrationError naming "poses" and the reason.
PivotCalibration calibrate_pivot(const std::vector<ToolPoseSample>& poses,
                                 PivotMethod method = PivotMethod::kLeastSquares,
                                 const PivotOptions& options = {});

// The generalised Jaccard coefficient of Eq. 3 (0 when both vectors are zero).
double generalised_jaccard(const Eigen::Vector3d& u, const Eigen::Vector3d& v);

}  // namespace lamina::registration
