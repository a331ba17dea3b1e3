// `lamina phantom --out DIR`: the lumbar phantom with its ground truth and a default box (the
// volume library's run_phantom_command).
#include <iostream>

#include "commands.hpp"
#include "lamina/volume/commands.hpp"
#include "lamina/volume/phantom_files.hpp"

namespace lamina::app {

namespace {
struct PhantomCli {
  std::string out;
  std::string spacing = "0.3";
  double noise = 20.0;
  uint64_t seed = 1;
  double blur = 0.2;
  std::vector<double> rotate;  // axis x, y, z, angle in degrees
  bool streaks = false;
  bool nifti = false;
};
}  // namespace

void add_phantom_command(CLI::App& app, Action& action) {
  auto p = std::make_shared<PhantomCli>();
  auto* phantom =
      app.add_subcommand("phantom", "Write the lumbar phantom with ground truth and a default box");
  phantom->add_option("--out", p->out, "output folder")->required();
  phantom->add_option("--spacing", p->spacing, "voxel spacing in mm: one value or sx,sy,sz");
  phantom->add_option("--noise", p->noise, "Gaussian noise sigma in HU")
      ->check(CLI::Range(0.0, 1000.0));
  phantom->add_option("--seed", p->seed, "noise seed");
  phantom->add_option("--blur", p->blur, "scanner blur sigma in mm (0: none)")
      ->check(CLI::Range(0.0, 5.0));
  phantom->add_option("--rotate", p->rotate, "oblique volume: axis x y z and angle in degrees")
      ->expected(4);
  phantom->add_flag("--streaks", p->streaks, "C-arm-like metal streaks around the steel balls");
  phantom->add_flag("--nifti", p->nifti, "write .nii.gz instead of .nrrd");
  phantom->callback([&action, p] {
    action = [p] {
      volume::PhantomOptions o;
      try {
        o.spacing_mm = volume::parse_spacing_mm(p->spacing);
        if (p->rotate.size() == 4) {
          o.direction = volume::rotation_about_axis(
              Eigen::Vector3d(p->rotate[0], p->rotate[1], p->rotate[2]), p->rotate[3]);
        }
      } catch (const std::exception& e) {
        std::cerr << "error: " << e.what() << "\n";
        return 2;
      }
      o.noise_sigma_hu = p->noise;
      o.seed = p->seed;
      o.blur_sigma_mm = p->blur;
      o.metal_streaks = p->streaks;
      const auto format = p->nifti ? volume::PhantomFormat::kNiftiGz : volume::PhantomFormat::kNrrd;
      return volume::run_phantom_command(o, p->out, std::cout, std::cerr, format) == 0 ? 0 : 2;
    };
  });
}

}  // namespace lamina::app
