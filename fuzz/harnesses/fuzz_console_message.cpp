// The console's WebSocket messages from the browser (outside bytes: any page on the surgeon's
// machine could send them): parse_client_message, which never throws; an accepted box edit is a
// valid box. Also decode_frame on the same bytes (its documented error:
// lamina::core::InvalidArgument).
#include "lamina/core/errors.hpp"
#include "lamina/console/messages.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>
#include <variant>

using namespace lamina::console;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  const auto parsed = parse_client_message(text);
  if (const auto* message = std::get_if<ClientMessage>(&parsed)) {
    if (const auto* edit = std::get_if<BoxEdit>(message))
      edit->box.validate();  // throws if not: a crash here
  } else if (std::get<ParseError>(parsed).message.empty()) {
    std::abort();  // an error must say what was wrong
  }
  try {
    (void)decode_frame(text);
  } catch (const lamina::core::InvalidArgument&) {}
  return 0;
}
