// `lamina roi VOLUME --box BOX.json --out MESH`: the CLI binding of verbs::run_roi.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/roi.hpp"

namespace lamina::app {

void add_roi_command(CLI::App& app, Action& action) {
  auto c = std::make_shared<verbs::RoiOptions>();
  auto* roi = app.add_subcommand(
      "roi", "Bone surface inside a bounding box (Algorithm 1), written as a mesh; JSON summary");
  roi->add_option("volume", c->volume, "NIfTI, NRRD, MetaImage file or DICOM folder")->required();
  roi->add_option("--box", c->box, "box.json (docs/BOX_FORMAT.md)")->required();
  roi->add_option("--out", c->out, "mesh file: .stl, .ply or .vtp (LPS mm)")->required();
  roi->add_option("--window", c->window, "window level and width (default 690 900)")->expected(2);
  roi->add_option("--isoline", c->isoline,
                  "isoline on the window's 0..255 gray scale (default 170)")
      ->check(CLI::Range(0.0, 255.0));
  roi->add_option("--fill", c->fill,
                  "intensity for voxels outside the box (default: the in-box minimum)")
      ->check(CLI::Range(-32768, 32767));
  roi->callback(
      [&action, c] { action = [c] { return verbs::run_roi(*c, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
