// `lamina info PATH`: a volume's geometry, intensity range and checksum (the volume library's
// run_info_command).
#include <iostream>

#include "commands.hpp"
#include "lamina/volume/commands.hpp"
#include "lamina/volume/phantom_files.hpp"

namespace lamina::app {

void add_info_command(CLI::App& app, Action& action) {
  auto path = std::make_shared<std::string>();
  auto series = std::make_shared<std::string>();
  auto* info =
      app.add_subcommand("info", "Geometry, intensity range and checksum of a volume, as JSON");
  info->add_option("path", *path, "NIfTI, NRRD, MetaImage file or DICOM folder")->required();
  info->add_option("--series", *series, "DICOM series UID, for a folder with several");
  info->callback([&action, path, series] {
    // Every failure of `info` is bad input: exit 2.
    action = [path, series] {
      return volume::run_info_command(*path, std::cout, std::cerr, *series) == 0 ? 0 : 2;
    };
  });
}

}  // namespace lamina::app
