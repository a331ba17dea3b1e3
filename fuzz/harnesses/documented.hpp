// Runs f; its documented error type is an expected outcome for bad input, anything else thrown
// escapes and is a crash for libFuzzer.
#pragma once

namespace lamina::fuzz {

template <class DocumentedError, class F>
void documented(F&& f) {
  try {
    f();
  } catch (const DocumentedError&) {}
}

}  // namespace lamina::fuzz
