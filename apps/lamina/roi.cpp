// `lamina roi VOLUME --box BOX.json --out mesh.(stl|ply|vtp)`: the roi component's verb.
#include <iostream>
#include <limits>
#include <memory>

#include "commands.hpp"
#include "lamina/roi/commands.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::app {

namespace {
struct RoiCli {
  std::string volume;
  std::string box;
  std::string out;
  std::vector<double> window;  // level, width
  double isoline = 170.0;      // on the window's 0..255 gray scale
  std::optional<int> fill;
};
}  // namespace

void add_roi_command(CLI::App& app, Action& action) {
  auto c = std::make_shared<RoiCli>();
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
  roi->callback([&action, c] {
    action = [c] {
      roi::RoiOptions o;
      if (c->window.size() == 2) o.window = {c->window[0], c->window[1]};
      o.isoline_gray = c->isoline / 255.0;
      if (c->fill) {
        o.fill_mode = roi::FillMode::kValue;
        o.fill_value = static_cast<std::int16_t>(*c->fill);
      }
      return roi::run_roi_command(
          c->volume, c->box, c->out, o, std::cout, std::cerr,
          [](const std::string& path) { return volume::load_volume(path); });
    };
  });
}

}  // namespace lamina::app
