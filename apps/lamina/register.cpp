// `lamina register MODE INPUT [--config FILE]`: the CLI binding of verbs::run_register.
#include <iostream>
#include <memory>

#include "commands.hpp"
#include "lamina/verbs/register.hpp"

namespace lamina::app {

void add_register_command(CLI::App& app, Action& action) {
  auto o = std::make_shared<verbs::RegisterOptions>();
  auto* reg = app.add_subcommand(
      "register",
      "Tool/pivot calibration, automatic fiducials, paired-point registration and the "
      "image-tracker-robot chain, from files (JSON out)");
  reg->add_option("mode", o->mode, "pivot | fiducials | paired | chain")
      ->required()
      ->check(CLI::IsMember({"pivot", "fiducials", "paired", "chain"}));
  reg->add_option("input", o->input, "JSON input (the volume file or DICOM folder for fiducials)")
      ->required();
  reg->add_option("--config", o->config,
                  "fiducials: JSON with block_model_mm and detection options");
  reg->callback(
      [&action, o] { action = [o] { return verbs::run_register(*o, std::cout, std::cerr); }; });
}

}  // namespace lamina::app
