#include "lamina/volume/phantom_files.hpp"

#include <filesystem>
#include <fstream>

#include "lamina/volume/volume_io.hpp"

namespace lamina::volume {

PhantomFiles write_phantom(const PhantomOptions& options, const std::string& out_dir,
                           PhantomFormat format) {
  namespace fs = std::filesystem;
  const imaging::PhantomModel model(options);
  std::error_code ec;
  fs::create_directories(out_dir, ec);
  if (ec) throw VolumeError("'" + out_dir + "': cannot create folder (" + ec.message() + ")");
  PhantomFiles files;
  const fs::path dir(out_dir);
  files.volume_path =
      (dir / (format == PhantomFormat::kNrrd ? "phantom.nrrd" : "phantom.nii.gz")).string();
  files.ground_truth_path = (dir / "ground_truth.json").string();
  files.box_path = (dir / "box.json").string();
  save_volume(imaging::generate_phantom(model), files.volume_path);
  {
    std::ofstream gt(files.ground_truth_path, std::ios::binary | std::ios::trunc);
    gt << model.ground_truth_json();
    if (!gt) throw VolumeError("'" + files.ground_truth_path + "': cannot write");
  }
  try {
    imaging::save_box_json(model.default_box(), files.box_path);
  } catch (const std::exception& e) {
    throw VolumeError(e.what());
  }
  return files;
}

}  // namespace lamina::volume
