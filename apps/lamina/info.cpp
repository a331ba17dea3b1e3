// `lamina info PATH`: the CLI binding of verbs::run_info.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/info.hpp"

namespace lamina::app {

void add_info_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::InfoOptions>();
  auto* info =
      app.add_subcommand("info", "Geometry, intensity range and checksum of a volume, as JSON");
  info->add_option("path", o->path, "NIfTI, NRRD, MetaImage file or DICOM folder")->required();
  info->add_option("--series", o->series_uid, "DICOM series UID, for a folder with several");
  info->callback(
      [&action, o] { action = [o] { return verbs::run_info(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
