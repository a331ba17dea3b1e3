#include "lamina/volume/commands.hpp"

#include "lamina/volume/volume_io.hpp"

#include <nlohmann/json.hpp>
#include <unistd.h>

#include <chrono>
#include <cmath>
#include <iostream>

namespace lamina::volume {
namespace {

nlohmann::json vec(const Eigen::Vector3d& v) { return {v.x(), v.y(), v.z()}; }

bool err_is_terminal(const std::ostream& err) {
  return &err == &std::cerr && ::isatty(STDERR_FILENO) == 1;
}

// A single self-overwriting line; only ever used on a terminal.
ProgressFn terminal_progress(std::ostream& err) {
  return [&err, last = -1](double fraction, const std::string& stage) mutable {
    const int pct = static_cast<int>(std::lround(fraction * 100.0));
    if (pct == last) return;
    last = pct;
    err << "\r" << stage << " " << pct << "%   " << (pct >= 100 ? "\n" : "") << std::flush;
  };
}

}  // namespace

int run_info_command(const std::string& path, std::ostream& out, std::ostream& err,
                     const std::string& dicom_series_uid) {
  LoadOptions options;
  options.dicom_series_uid = dicom_series_uid;
  options.warning = [&err](const std::string& w) { err << "warning: " << w << "\n"; };
  if (err_is_terminal(err)) options.progress = terminal_progress(err);
  try {
    LoadReport report;
    const imaging::Volume v = load_volume(path, options, &report);
    const auto range = v.intensity_range();
    const auto b = v.physical_bounds();
    const auto e = v.physical_bounds_of_voxel_edges();
    nlohmann::json j;
    j["path"] = path;
    j["format"] = to_string(report.format);
    j["dims"] = {v.dims()[0], v.dims()[1], v.dims()[2]};
    j["spacing_mm"] = vec(v.spacing_mm());
    j["origin_mm"] = vec(v.origin_mm());
    nlohmann::json dir = nlohmann::json::array();
    for (int r = 0; r < 3; ++r) dir.push_back(vec(v.direction().row(r).transpose()));
    j["direction"] = dir;  // rows; columns are the voxel axes
    j["pixel_type"] = "int16";
    j["source_pixel_type"] = report.source_pixel_type;
    j["intensity_range"] = {{"min", range.min}, {"max", range.max}};
    j["physical_bounds_mm"] = {
        {"min", vec(b.min_mm)}, {"max", vec(b.max_mm)}, {"of", "voxel centres"}};
    j["voxel_edge_bounds_mm"] = {{"min", vec(e.min_mm)}, {"max", vec(e.max_mm)}};
    j["checksum"] = v.checksum();
    if (report.format == VolumeFormat::kDicomSeries) {
      j["dicom_series_uid"] = report.dicom_series_uid;
      j["file_count"] = report.file_count;
    }
    if (!report.warnings.empty()) j["warnings"] = report.warnings;
    out << j.dump(2) << "\n";
    return 0;
  } catch (const std::exception& ex) {
    err << "error: " << ex.what() << "\n";
    return 1;
  }
}

int run_phantom_command(const PhantomOptions& options, const std::string& out_dir,
                        std::ostream& out, std::ostream& err, PhantomFormat format) {
  try {
    const auto t0 = std::chrono::steady_clock::now();
    const PhantomFiles files = write_phantom(options, out_dir, format);
    const double ms =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const PhantomModel model(options);
    nlohmann::json j;
    j["volume"] = files.volume_path;
    j["ground_truth"] = files.ground_truth_path;
    j["box"] = files.box_path;
    j["dims"] = {model.dims()[0], model.dims()[1], model.dims()[2]};
    j["spacing_mm"] = vec(options.spacing_mm);
    j["seed"] = options.seed;
    j["elapsed_ms"] = std::round(ms);
    out << j.dump(2) << "\n";
    return 0;
  } catch (const std::exception& ex) {
    err << "error: " << ex.what() << "\n";
    return 1;
  }
}

}  // namespace lamina::volume
