// `lamina sample VOLUME --box BOX.json --out pairs.json`: the light grid and its rays on the
// filtered ROI (Algorithm 1's crop, fill and median, as the roi component makes it), with a
// picture of what the rays found. Composes the volume loader, roi and the sampler (apps may
// use several components; components never use each other).
#include <filesystem>
#include <fstream>
#include <iostream>

#include "commands.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/roi/roi.hpp"
#include "lamina/sampler/picture.hpp"
#include "lamina/sampler/sampler.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::app {

namespace {
struct SampleCli {
  std::string volume;
  std::string box;
  std::string out;
  std::string picture;
  std::uint32_t max_points = 48;
  std::vector<double> window;  // level width
  double isoline_gray = imaging::window_presets::kReconstructionIsolineGray;
  bool no_filter = false;
};

int sample(const SampleCli& o) {
  imaging::BoundingBox box;
  try {
    box = imaging::load_box_json(o.box);
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  std::optional<imaging::Volume> volume;
  try {
    volume.emplace(volume::load_volume(o.volume));
  } catch (const std::exception& e) {
    std::cerr << "error: " << e.what() << "\n";
    return 2;
  }
  sampler::SamplerOptions options;
  options.max_points = o.max_points;
  if (o.window.size() == 2) options.window = imaging::Window{o.window[0], o.window[1]};
  options.isoline_gray = o.isoline_gray;
  sampler::SurfaceSamples samples;
  try {
    if (!o.no_filter) {
      roi::RoiOptions ro;
      ro.window = options.window;
      ro.isoline_gray = options.isoline_gray;
      volume.emplace(roi::extract_roi(*volume, box, ro).filtered);
    }
    samples = sampler::sample_surfaces(*volume, box, options);
  } catch (const std::invalid_argument& e) {
    std::cerr << "error: " << o.box << ": " << e.what() << "\n";
    return 2;
  }
  std::ofstream(o.out) << sampler::samples_to_json(samples);
  if (!std::ofstream(o.out, std::ios::app)) {
    std::cerr << "error: cannot write '" << o.out << "'\n";
    return 2;
  }
  const std::string picture = o.picture.empty()
                                  ? std::filesystem::path(o.out).replace_extension(".png").string()
                                  : o.picture;
  sampler::save_samples_picture(*volume, box, samples, options.window, picture);
  std::cout << "{\"lights\": " << samples.cells.size() << ", \"grid\": [" << samples.rows << ", "
            << samples.cols << "], \"hits_upper\": " << samples.hits_upper()
            << ", \"hits_lower\": " << samples.hits_lower()
            << ", \"filtered\": " << (o.no_filter ? "false" : "true")
            << ", \"isovalue\": " << samples.isovalue << ", \"compute_ms\": " << samples.compute_ms
            << ", \"pairs\": \"" << o.out << "\", \"picture\": \"" << picture << "\"}\n";
  return 0;
}
}  // namespace

void add_sample_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<SampleCli>();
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
  cmd->callback([&action, o] { action = [o] { return sample(*o); }; });
}

}  // namespace lamina::app
