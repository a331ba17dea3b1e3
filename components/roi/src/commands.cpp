#include "lamina/roi/commands.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <cctype>
#include <cmath>
#include <filesystem>
#include <optional>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::roi {
namespace {

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

// Rounded to `decimals` places as the nearest double, so the JSON reads 18.397,
// not 18.397000000000002.
double round_to(double v, int decimals) {
  const double scale = std::pow(10.0, decimals);
  return std::round(v * scale) / scale;
}

bool known_mesh_extension(const std::string& path) {
  std::string ext = std::filesystem::path(path).extension().string();
  std::transform(ext.begin(), ext.end(), ext.begin(),
                 [](unsigned char c) { return std::tolower(c); });
  return ext == ".stl" || ext == ".ply" || ext == ".vtp";
}

}  // namespace

int run_roi_command(const std::string& volume_path, const std::string& box_path,
                    const std::string& out_path, const RoiOptions& options, std::ostream& out,
                    std::ostream& err, const VolumeLoader& load_volume) {
  std::optional<RoiResult> computed;
  imaging::BoundingBox box;
  try {
    // Cheap checks first: a typo in --out must not cost a volume load.
    if (!known_mesh_extension(out_path)) {
      throw core::InvalidArgument("--out '" + out_path +
                                  "': unknown mesh extension (use .stl, .ply or .vtp)");
    }
    options.validate();
    box = imaging::load_box_json(box_path);
    const imaging::Volume volume = load_volume(volume_path);
    computed.emplace(extract_roi(volume, box, options));
    if (computed->mesh.empty()) {
      throw core::InvalidArgument("no surface at isovalue " + std::to_string(computed->isovalue) +
                                  " inside box '" + box.box_id +
                                  "' (window or isoline outside the bone's range?)");
    }
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 2;
  }
  const RoiResult& result = *computed;
  try {
    save_mesh(result.mesh, out_path);
  } catch (const std::exception& e) {
    err << "error: " << e.what() << "\n";
    return 1;
  }
  const auto bounds = result.mesh.bounds();
  const auto& d = result.filtered.dims();
  nlohmann::json j;
  j["mesh"] = out_path;
  j["box_id"] = box.box_id;
  j["triangles"] = result.mesh.triangle_count();
  j["vertices"] = result.mesh.vertex_count();
  j["area_mm2"] = round_to(result.mesh.area_mm2(), 2);
  j["isovalue"] = result.isovalue;
  j["fill_value"] = result.fill_value;
  j["in_box_voxels"] = result.in_box_voxels;
  j["roi_dims"] = {d[0], d[1], d[2]};
  j["roi_offset_voxels"] = result.offset_voxels;
  j["median_isa"] = to_string(result.median_isa);
  j["timings_ms"] = {{"crop_fill", round_to(result.timings.crop_fill_ms, 3)},
                     {"median", round_to(result.timings.median_ms, 3)},
                     {"isosurface", round_to(result.timings.isosurface_ms, 3)},
                     {"total", round_to(result.timings.total_ms, 3)}};
  j["bounds_mm"] = {{"min", vec(bounds.min_mm)}, {"max", vec(bounds.max_mm)}, {"frame", "I (LPS)"}};
  out << j.dump(2) << "\n";
  return 0;
}

}  // namespace lamina::roi
