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

void read_parameters(const ComponentSpec& c) {
  Parameters p(c.params, "component '" + c.name + "' (" + c.type + ")");
  if (!c.params.IsMap()) return;
  for (const auto& kv : c.params) {
    if (!kv.first.IsScalar()) continue;
    const std::string name = kv.first.Scalar();
    documented<ParameterError>([&] { (void)p.get_double(name, 0.0, -1e9, 1e9); });
    documented<ParameterError>([&] { (void)p.get_int(name, 0, -1000000, 1000000); });
    documented<ParameterError>([&] { (void)p.get_choice(name, "a", {"a", "b"}); });
    documented<ParameterError>([&] { (void)p.get<std::string>(name, ""); });
    documented<ParameterError>([&] { (void)p.get<bool>(name, false); });
    documented<ParameterError>([&] { (void)p.get<std::vector<std::string>>(name, {}); });
    documented<ParameterError>([&] { (void)p.get<std::vector<double>>(name, {}); });
  }
  (void)p.unread();
}
}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  FuzzedDataProvider in(data, size);
  // A few bytes for --only / --set, the rest is the file.
  const std::string only = in.ConsumeRandomLengthString(16);
  const std::string set = in.ConsumeRandomLengthString(48);
  const std::string text = in.ConsumeRemainingBytesAsString();
  try {
    CompositionSpec spec = parse_composition(text, "fuzz.yaml");
    for (const auto& c : spec.components) read_parameters(c);
    try {
      apply_overrides(spec, {set});
      for (const auto& c : spec.components) read_parameters(c);
    } catch (const CompositionError&) {
    }
    try {
      select_components(spec, {only});
    } catch (const CompositionError&) {
    }
  } catch (const CompositionError&) {
  }
  return 0;
}
