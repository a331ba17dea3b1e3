// Composition files (apps/compositions/*.yaml) as `lamina run` reads them: the YAML reader,
// --only / --set, and every parameter read the way components read them. Documented outcomes:
// CompositionError and ParameterError (both core::Error), each naming the file or parameter.
#include <fuzzer/FuzzedDataProvider.h>

#include "documented.hpp"

#include "lamina/core/composition.hpp"
#include "lamina/core/errors.hpp"
#include "lamina/core/parameters.hpp"

#include <string>
#include <vector>

using namespace lamina::core;

namespace {
using lamina::fuzz::documented;

// Each parameter read once, as one of the types components ask for (which one varies with the
// key and its place, so every key meets every reader across inputs); a failed read throws, and
// exceptions are slow under ASan, so reading each key seven ways made this harness 10x slower.
void read_parameters(const ComponentSpec& c, std::uint8_t salt) {
  Parameters p(c.params, "component '" + c.name + "' (" + c.type + ")");
  if (!c.params.IsMap()) return;
  std::size_t i = salt;
  for (const auto& kv : c.params) {
    if (!kv.first.IsScalar()) continue;
    const std::string name = kv.first.Scalar();
    switch ((name.size() + i++) % 7) {
      case 0:
        documented<ParameterError>([&] { (void)p.get_double(name, 0.0, -1e9, 1e9); });
        break;
      case 1:
        documented<ParameterError>([&] { (void)p.get_int(name, 0, -1000000, 1000000); });
        break;
      case 2:
        documented<ParameterError>([&] { (void)p.get_choice(name, "a", {"a", "b"}); });
        break;
      case 3:
        documented<ParameterError>([&] { (void)p.get<std::string>(name, ""); });
        break;
      case 4:
        documented<ParameterError>([&] { (void)p.get<bool>(name, false); });
        break;
      case 5:
        documented<ParameterError>([&] { (void)p.get<std::vector<std::string>>(name, {}); });
        break;
      default:
        documented<ParameterError>([&] { (void)p.get<std::vector<double>>(name, {}); });
        break;
    }
  }
  (void)p.unread();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  // A few bytes for --only / --set, the rest is the file.
  const auto salt = in.ConsumeIntegral<std::uint8_t>();  // from the end of the input
  const std::string only = in.ConsumeRandomLengthString(16);
  const std::string set = in.ConsumeRandomLengthString(48);
  const std::string text = in.ConsumeRemainingBytesAsString();
  try {
    CompositionSpec spec = parse_composition(text, "fuzz.yaml");
    try {
      apply_overrides(spec, {set});
    } catch (const CompositionError&) {}
    for (const auto& c : spec.components) read_parameters(c, salt);
    try {
      select_components(spec, {only});
    } catch (const CompositionError&) {}
  } catch (const CompositionError&) {}
  return 0;
}
