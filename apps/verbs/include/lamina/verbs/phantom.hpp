// `lamina phantom --out DIR`: the lumbar phantom with its ground truth and a default box (the
// volume library's run_phantom_command).
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct PhantomOptions {
  std::string out;              // output folder
  std::string spacing = "0.3";  // voxel spacing in mm: one value or sx,sy,sz
  double noise_hu = 20.0;       // Gaussian noise sigma
  std::uint64_t seed = 1;
  double blur_mm = 0.2;            // scanner blur sigma (0: none)
  std::vector<double> rotate_deg;  // oblique volume: axis x, y, z and the angle in degrees
  bool streaks = false;            // C-arm-like metal streaks around the steel balls
  bool nifti = false;              // .nii.gz instead of .nrrd
};

// 0 written; bad spacing or rotation throws core::Error; 2 when the files cannot be written.
int run_phantom(const PhantomOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
