#include "lamina/verbs/info.hpp"

#include "lamina/volume/commands.hpp"

namespace lamina::verbs {

int run_info(const InfoOptions& options, std::ostream& out, std::ostream& err) {
  // Every failure of `info` is bad input: exit 2.
  return volume::run_info_command(options.path, out, err, options.series_uid) == 0 ? 0 : 2;
}

}  // namespace lamina::verbs
