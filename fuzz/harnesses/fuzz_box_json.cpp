// Bounding-box JSON (`--box BOX.json`, the console's box) through box_from_json. Documented
// outcome: lamina::core::InvalidArgument naming the field; an accepted box is valid.
#include "lamina/core/errors.hpp"
#include "lamina/imaging/bounding_box.hpp"

#include <cstdlib>
#include <stdexcept>
#include <string>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string text(reinterpret_cast<const char*>(data), size);
  try {
    const auto box = lamina::imaging::box_from_json(text, "fuzz.json");
    box.validate();  // throws if box_from_json let an invalid box through: not documented here
    // Round trip: what was accepted is written and read back the same.
    const auto again =
        lamina::imaging::box_from_json(lamina::imaging::box_to_json(box), "again.json");
    if (again.box_id != box.box_id) std::abort();
  } catch (const lamina::core::InvalidArgument&) {}
  return 0;
}
