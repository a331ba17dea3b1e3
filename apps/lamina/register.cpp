// `lamina register MODE INPUT [--config FILE]`: the registration component's verb (JSON in,
// JSON out; formats in components/registration/README.md). The app supplies the volume loader
// because the registration library must not include the volume component.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/registration/command.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::app {

void add_register_command(CLI::App& app, Action& action) {
  auto cmd = std::make_shared<registration::RegisterCommand>();
  auto* reg = app.add_subcommand(
      "register",
      "Tool/pivot calibration, automatic fiducials, paired-point registration and the "
      "image-tracker-robot chain, from files (JSON out)");
  reg->add_option("mode", cmd->mode, "pivot | fiducials | paired | chain")
      ->required()
      ->check(CLI::IsMember({"pivot", "fiducials", "paired", "chain"}));
  reg->add_option("input", cmd->input, "JSON input (the volume file or DICOM folder for fiducials)")
      ->required();
  reg->add_option("--config", cmd->config,
                  "fiducials: JSON with block_model_mm and detection options");
  reg->callback([&action, cmd] {
    action = [cmd] {
      cmd->load_volume = [](const std::string& path) { return volume::load_volume(path); };
      return registration::run_register_command(*cmd, std::cout, std::cerr);
    };
  });
}

}  // namespace lamina::app
