// `lamina roi VOLUME --box BOX.json --out MESH`: the bone surface inside a bounding box
// (Algorithm 1) written as a mesh, with a JSON summary (the roi library's run_roi_command).
#pragma once

#include <optional>
#include <ostream>
#include <string>
#include <vector>

namespace lamina::verbs {

struct RoiOptions {
  std::string volume, box, out;  // volume file or folder, box.json, mesh (.stl, .ply, .vtp)
  std::vector<double> window;    // level, width; empty: the reconstruction preset (690 900)
  double isoline = 170.0;        // on the window's 0..255 gray scale
  std::optional<int> fill;       // intensity outside the box; none: the in-box minimum
};

int run_roi(const RoiOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
