#include "lamina/verbs/roi.hpp"

#include "lamina/roi/commands.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::verbs {

int run_roi(const RoiOptions& c, std::ostream& out, std::ostream& err) {
  roi::RoiOptions o;
  if (c.window.size() == 2) o.window = {c.window[0], c.window[1]};
  o.isoline_gray = c.isoline / 255.0;
  if (c.fill) {
    o.fill_mode = roi::FillMode::kValue;
    o.fill_value = static_cast<std::int16_t>(*c.fill);
  }
  return roi::run_roi_command(c.volume, c.box, c.out, o, out, err,
                              [](const std::string& path) { return volume::load_volume(path); });
}

}  // namespace lamina::verbs
