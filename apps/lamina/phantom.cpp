// `lamina phantom --out DIR`: the CLI binding of verbs::run_phantom.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/phantom.hpp"

namespace lamina::app {

void add_phantom_command(CLI::App& app, Action& action) {
  auto p = std::make_shared<verbs::PhantomOptions>();
  auto* phantom =
      app.add_subcommand("phantom", "Write the lumbar phantom with ground truth and a default box");
  phantom->add_option("--out", p->out, "output folder")->required();
  phantom->add_option("--spacing", p->spacing, "voxel spacing in mm: one value or sx,sy,sz");
  phantom->add_option("--noise", p->noise_hu, "Gaussian noise sigma in HU")
      ->check(CLI::Range(0.0, 1000.0));
  phantom->add_option("--seed", p->seed, "noise seed");
  phantom->add_option("--blur", p->blur_mm, "scanner blur sigma in mm (0: none)")
      ->check(CLI::Range(0.0, 5.0));
  phantom->add_option("--rotate", p->rotate_deg, "oblique volume: axis x y z and angle in degrees")
      ->expected(4);
  phantom->add_flag("--streaks", p->streaks, "C-arm-like metal streaks around the steel balls");
  phantom->add_flag("--nifti", p->nifti, "write .nii.gz instead of .nrrd");
  phantom->callback(
      [&action, p] { action = [p] { return verbs::run_phantom(*p, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
