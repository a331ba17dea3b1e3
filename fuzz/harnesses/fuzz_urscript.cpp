// The UR5 simulator's script port: arbitrary bytes through the stream reader (def ... end and
// bare lines), each program through the URScript parser and the movel extraction. Documented
// outcome for bad programs: ScriptError.
#include <fuzzer/FuzzedDataProvider.h>

#include "lamina/urscript/script_stream.hpp"
#include "lamina/urscript/urscript.hpp"

#include <string>
#include <vector>

using namespace lamina::urscript;

namespace {
void parse(const std::string& text) {
  try {
    const Program p = parse_program(text);
    (void)movel_targets(p);
  } catch (const ScriptError&) {}
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  parse(std::string(reinterpret_cast<const char*>(data), size));
  FuzzedDataProvider in(data, size);
  ScriptStreamReader reader;
  std::vector<std::string> programs;
  while (in.remaining_bytes() > 0) {
    reader.append(in.ConsumeRandomLengthString(4096), programs);
    for (const auto& p : programs) parse(p);
    programs.clear();
  }
  return 0;
}
