#include "lamina/registration/offset_correction.hpp"

#include <cmath>
#include <cstdio>

namespace lamina::registration {

OffsetCorrection correct_offset(const Eigen::Vector3d& expected, const Eigen::Vector3d& up_robot,
                                bool found, const Eigen::Vector3d& contact,
                                const OffsetCorrectionOptions& o) {
  OffsetCorrection r;
  char why[256];
  const double up_norm = up_robot.norm();
  if (!expected.allFinite() || !contact.allFinite() || !std::isfinite(up_norm) ||
      std::abs(up_norm - 1.0) > 1e-3) {
    r.refusal =
        "offset correction: the approach's expected contact, its direction or the measured "
        "contact is not finite (or N_d not a unit vector)";
    return r;
  }
  const Eigen::Vector3d up = up_robot / up_norm;
  const double along = (contact - expected).dot(up);
  if (!found) {
    std::snprintf(why, sizeof why,
                  "offset correction: no contact down to %.2f mm below where the plan expected "
                  "the bone: the registration is not trusted; register again",
                  -along);
    r.refusal = why;
    return r;
  }
  r.delta_mm = along + o.detection_depth_mm;
  if (std::abs(r.delta_mm) > o.max_correction_mm) {
    std::snprintf(why, sizeof why,
                  "offset correction: the bone met the bit %.2f mm %s the expected contact "
                  "(limit %.2f mm): the registration is not trusted; register again",
                  std::abs(r.delta_mm), r.delta_mm > 0 ? "above" : "below", o.max_correction_mm);
    r.refusal = why;
    return r;
  }
  r.shift_robot_mm = r.delta_mm * up;
  r.accepted = true;
  return r;
}

}  // namespace lamina::registration
