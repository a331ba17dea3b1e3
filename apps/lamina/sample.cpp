// `lamina sample VOLUME --box BOX.json --out pairs.json`: the CLI binding of verbs::run_sample.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/sample.hpp"

namespace lamina::app {

void add_sample_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::SampleOptions>();
  auto* cmd = app.add_subcommand(
      "sample", "Cast the light grid's rays to the lamina's upper and lower surfaces");
  cmd->add_option("volume", o->volume, "volume file or DICOM folder")->required();
  cmd->add_option("--box", o->box, "bounding box (docs/BOX_FORMAT.md)")->required();
  cmd->add_option("--out", o->out, "pairs.json to write")->required();
  cmd->add_option("--picture", o->picture, "PNG of the rays and hits (default: beside --out)");
  cmd->add_option("--max-points", o->max_points, "the surgeon's maximum point count N (Eq. 2)");
  cmd->add_option("--window", o->window, "window level and width for the isoline")->expected(2);
  cmd->add_option("--isoline", o->isoline_gray, "isoline as a gray level in (0, 1)");
  cmd->add_flag("--no-filter", o->no_filter,
                "sample the volume as loaded, without the ROI's fill and median");
  cmd->callback(
      [&action, o] { action = [o] { return verbs::run_sample(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
