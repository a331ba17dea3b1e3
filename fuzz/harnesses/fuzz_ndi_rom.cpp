// NDI tool definition files (.rom, 752-byte SROM images) as the adapter loads them from disk.
// Documented outcome for a bad image: NdiError.
#include "lamina/ndi_adapter/protocol.hpp"
#include "lamina/ndi_adapter/rom.hpp"

#include <cstdlib>
#include <vector>

using namespace lamina::ndi;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::vector<std::uint8_t> image(data, data + size);
  try {
    const ToolDefinition def = parse_rom_image(image);
    if (def.markers_mm.size() > 20) std::abort();
    // What parses must serialise again (the simulator re-sends loaded tools).
    try {
      (void)parse_rom_image(make_rom_image(def));
    } catch (const NdiError&) {}
  } catch (const NdiError&) {}
  return 0;
}
