// `lamina sample VOLUME --box BOX.json --out pairs.json`: the light grid and its rays on the
// filtered ROI (Algorithm 1's crop, fill and median, as the roi component makes it), with a
// picture of what the rays found.
#pragma once

#include <cstdint>
#include <ostream>
#include <string>
#include <vector>

#include "lamina/imaging/window.hpp"

namespace lamina::verbs {

struct SampleOptions {
  std::string volume, box, out;   // volume file or folder, box.json, pairs.json to write
  std::string picture;            // PNG of the rays and hits; empty: beside `out`
  std::uint32_t max_points = 48;  // the surgeon's maximum point count N (Eq. 2)
  std::vector<double> window;     // level, width; empty: the reconstruction preset
  double isoline_gray = imaging::window_presets::kReconstructionIsolineGray;  // in (0, 1)
  bool no_filter = false;  // sample the volume as loaded, without the ROI's fill and median
};

// 0 written, a JSON summary on `out`; bad input throws core::Error.
int run_sample(const SampleOptions& options, std::ostream& out, std::ostream& err);

}  // namespace lamina::verbs
