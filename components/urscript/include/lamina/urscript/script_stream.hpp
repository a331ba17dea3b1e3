// The controller's side of the script port (30001-30003 accept URScript as text): bytes as they
// arrive are split into whole programs (`def name():` ... `end`) and bare statement lines, each
// handed on for parse_program(). Pure (no sockets): the UR5 simulator reads its clients through
// it, and it is fuzzed with the parser (fuzz/README.md).
#pragma once

#include <cstddef>
#include <string>
#include <string_view>
#include <vector>

namespace lamina::urscript {

class ScriptStreamReader {
 public:
  // More than this without a newline, or a def this long without its end, is garbage, not a
  // program: append() reports it and the caller closes the connection.
  static constexpr std::size_t kMaxLineBytes = 1u << 20;
  static constexpr std::size_t kMaxProgramBytes = 16u << 20;

  // Appends the whole programs / statement lines completed by `bytes` to `out` (each ending in
  // "\n", "\r\n" normalised). False when the stream is garbage (see above); the reader is then
  // cleared.
  bool append(std::string_view bytes, std::vector<std::string>& out);
  bool inside_def() const { return collecting_def_; }

 private:
  std::string pending_;   // bytes after the last newline
  std::string def_text_;  // the def being collected
  bool collecting_def_ = false;
};

}  // namespace lamina::urscript
