// The one quantity the planner takes from a tool calibration: the burr ball's centre in the
// flange frame E (mm). A calibration may have pivoted a different point of the bit: the ball in
// a divot keeps its centre fixed, while the paper touches the bit's edge, the ball's far point
// on the bit axis. Both name what they measured, and this converts to the centre.
#pragma once

#include <string>

#include <Eigen/Core>

namespace lamina::planner {

enum class CalibratedPoint {
  kBallCentre,  // "ball_centre": the ball pivoted in a divot (its centre stayed fixed)
  kBallEdge,    // "ball_edge": the bit's end, r_b beyond the centre along the bit axis
};

// "ball_centre" or "ball_edge" (an empty name is the centre, as files written before the point
// was named mean); anything else, a probe's "probe_tip" included, throws core::InvalidArgument
// naming what is accepted.
CalibratedPoint parse_calibrated_point(const std::string& name);
const char* calibrated_point_name(CalibratedPoint point);

// The ball's centre in E from the calibrated point. bit_axis_flange is the bit's axis in E,
// pointing from the flange towards the bit's end (flange +z on the UR5 tool holder); the edge
// lies r_b along it from the centre. Throws core::InvalidArgument for a non-finite point, r_b
// <= 0 or a zero axis.
Eigen::Vector3d ball_centre_in_flange_mm(
    const Eigen::Vector3d& calibrated_point_flange_mm, CalibratedPoint point, double burr_radius_mm,
    const Eigen::Vector3d& bit_axis_flange = Eigen::Vector3d::UnitZ());

}  // namespace lamina::planner
