// A step whose every failure means the input was bad (a file that does not load, a box that
// does not fit): its exceptions become core::Error (exit 2), with `context` (a path, a flag) in
// front of the reason. Lamina errors keep their own exit code.
#pragma once

#include <exception>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::core {

template <class Step>
auto as_bad_input(const std::string& context, Step&& step) -> decltype(step()) {
  try {
    return step();
  } catch (const Error&) {
    throw;
  } catch (const std::exception& e) {
    throw Error(context.empty() ? std::string(e.what()) : context + ": " + e.what());
  }
}

}  // namespace lamina::core
