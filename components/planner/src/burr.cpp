#include "lamina/planner/burr.hpp"

#include <cmath>

#include "lamina/core/errors.hpp"

namespace lamina::planner {

CalibratedPoint parse_calibrated_point(const std::string& name) {
  if (name.empty() || name == "ball_centre") return CalibratedPoint::kBallCentre;
  if (name == "ball_edge") return CalibratedPoint::kBallEdge;
  throw core::InvalidArgument("calibrated point '" + name +
                              "' is not a point of the burr (ball_centre or ball_edge)");
}

const char* calibrated_point_name(CalibratedPoint point) {
  return point == CalibratedPoint::kBallEdge ? "ball_edge" : "ball_centre";
}

Eigen::Vector3d ball_centre_in_flange_mm(const Eigen::Vector3d& calibrated_point_flange_mm,
                                         CalibratedPoint point, double burr_radius_mm,
                                         const Eigen::Vector3d& bit_axis_flange) {
  if (!calibrated_point_flange_mm.allFinite())
    throw core::InvalidArgument("calibrated burr point is not finite");
  if (!(burr_radius_mm > 0) || !std::isfinite(burr_radius_mm))
    throw core::InvalidArgument("burr radius must be > 0");
  if (!bit_axis_flange.allFinite() || !(bit_axis_flange.norm() > 1e-9))
    throw core::InvalidArgument("bit axis must be a finite non-zero vector");
  if (point == CalibratedPoint::kBallCentre) return calibrated_point_flange_mm;
  return calibrated_point_flange_mm - burr_radius_mm * bit_axis_flange.normalized();
}

}  // namespace lamina::planner
