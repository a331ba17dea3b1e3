#include "lamina/verbs/phantom.hpp"

#include "lamina/core/errors.hpp"
#include "lamina/volume/commands.hpp"
#include "lamina/volume/phantom_files.hpp"

namespace lamina::verbs {

int run_phantom(const PhantomOptions& p, std::ostream& out, std::ostream& err) {
  volume::PhantomOptions o;
  try {
    o.spacing_mm = volume::parse_spacing_mm(p.spacing);
    if (!p.rotate_deg.empty()) {
      if (p.rotate_deg.size() != 4) throw core::Error("--rotate takes an axis x y z and an angle");
      o.direction = volume::rotation_about_axis(
          Eigen::Vector3d(p.rotate_deg[0], p.rotate_deg[1], p.rotate_deg[2]), p.rotate_deg[3]);
    }
  } catch (const core::Error&) {
    throw;
  } catch (const std::exception& e) {
    throw core::Error(e.what());  // a spacing or axis the phantom cannot have: bad input
  }
  o.noise_sigma_hu = p.noise_hu;
  o.seed = p.seed;
  o.blur_sigma_mm = p.blur_mm;
  o.metal_streaks = p.streaks;
  const auto format = p.nifti ? volume::PhantomFormat::kNiftiGz : volume::PhantomFormat::kNrrd;
  return volume::run_phantom_command(o, p.out, out, err, format) == 0 ? 0 : 2;
}

}  // namespace lamina::verbs
