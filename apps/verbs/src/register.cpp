#include "lamina/verbs/register.hpp"

#include "lamina/registration/command.hpp"
#include "lamina/volume/volume_io.hpp"

namespace lamina::verbs {

int run_register(const RegisterOptions& options, std::ostream& out, std::ostream& err) {
  registration::RegisterCommand command;
  command.mode = options.mode;
  command.input = options.input;
  command.config = options.config;
  command.load_volume = [](const std::string& path) { return volume::load_volume(path); };
  return registration::run_register_command(command, out, err);
}

}  // namespace lamina::verbs
