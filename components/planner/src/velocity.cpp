#include "lamina/planner/velocity.hpp"

#include <algorithm>
#include <cmath>
#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::planner {

void VelocityOptions::validate() const {
  for (double v : {v_min_mm_s, v_max_mm_s, c_m, constant_speed_mm_s}) {
    if (!std::isfinite(v)) throw core::InvalidArgument("velocity options must be finite");
  }
  if (c_m <= 0)
    throw core::InvalidArgument("C_m must be > 0, got " + std::to_string(c_m) +
                                " (Eq. 20 divides by C_m + ...)");
  if (v_min_mm_s <= 0)
    throw core::InvalidArgument("v_min must be > 0 mm/s, got " + std::to_string(v_min_mm_s));
  if (v_min_mm_s > v_max_mm_s) {
    throw core::InvalidArgument("v_min " + std::to_string(v_min_mm_s) + " mm/s is above v_max " +
                                std::to_string(v_max_mm_s) + " mm/s");
  }
  if (mode == VelocityMode::Constant &&
      (constant_speed_mm_s < v_min_mm_s || constant_speed_mm_s > v_max_mm_s)) {
    throw core::InvalidArgument("constant speed " + std::to_string(constant_speed_mm_s) +
                                " mm/s is outside [v_min, v_max]");
  }
}

double phi_of_depth(double depth, double r_b) {
  if (!(r_b > 0)) throw core::InvalidArgument("burr radius must be > 0");
  if (!(depth >= 0) || depth > r_b * (1 + 1e-12)) {
    throw core::InvalidArgument("cut depth " + std::to_string(depth) +
                                " mm is outside [0, r_b = " + std::to_string(r_b) + " mm]");
  }
  return std::clamp(1.0 - depth / r_b, 0.0, 1.0);
}

double grinding_speed_mm_s(double fv, double phi, const VelocityOptions& o) {
  if (o.mode == VelocityMode::Constant) return o.constant_speed_mm_s;
  fv = std::clamp(fv, 0.0, 1.0);
  phi = std::clamp(phi, 0.0, 1.0);
  // Eq. 17's removal term: arccos(phi) - sqrt(phi^2 - phi^4) grows with the cut depth.
  const double removal =
      std::acos(phi) - std::sqrt(std::max(0.0, phi * phi - phi * phi * phi * phi));
  const double v =
      o.c_m * (o.v_max_mm_s - o.v_min_mm_s) * (1.0 - fv) / (o.c_m + removal) + o.v_min_mm_s;
  return std::clamp(v, o.v_min_mm_s, o.v_max_mm_s);
}

}  // namespace lamina::planner
