#include "lamina/core/bad_input.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/verbs/sample.hpp"

#include <filesystem>
#include <fstream>
#include <optional>

#include "lamina/imaging/bounding_box.hpp"
#include "lamina/roi/roi.hpp"
#include "lamina/sampler/picture.hpp"
#include "lamina/sampler/sampler.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::verbs {

// Composes the volume loader, roi and the sampler (verbs may use several components; components
// never use each other).
int run_sample(const SampleOptions& o, std::ostream& out, std::ostream& /*err*/) {
  const imaging::BoundingBox box =
      core::as_bad_input("", [&] { return imaging::load_box_json(o.box); });
  imaging::Volume volume = core::as_bad_input("", [&] { return volume::load_volume(o.volume); });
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
      volume = roi::extract_roi(volume, box, ro).filtered;
    }
    samples = sampler::sample_surfaces(volume, box, options);
  } catch (const core::InvalidArgument& e) {
    throw core::Error(o.box + ": " + e.what());
  }
  std::ofstream(o.out) << sampler::samples_to_json(samples);
  if (!std::ofstream(o.out, std::ios::app)) throw core::Error("cannot write '" + o.out + "'");
  const std::string picture = o.picture.empty()
                                  ? std::filesystem::path(o.out).replace_extension(".png").string()
                                  : o.picture;
  sampler::save_samples_picture(volume, box, samples, options.window, picture);
  out << "{\"lights\": " << samples.cells.size() << ", \"grid\": [" << samples.rows << ", "
      << samples.cols << "], \"hits_upper\": " << samples.hits_upper()
      << ", \"hits_lower\": " << samples.hits_lower()
      << ", \"filtered\": " << (o.no_filter ? "false" : "true")
      << ", \"isovalue\": " << samples.isovalue << ", \"compute_ms\": " << samples.compute_ms
      << ", \"pairs\": \"" << o.out << "\", \"picture\": \"" << picture << "\"}\n";
  return 0;
}

}  // namespace lamina::verbs
