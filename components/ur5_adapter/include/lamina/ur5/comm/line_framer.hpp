// Splits a byte stream into '\n'-terminated lines (the dashboard server's framing, both ways).
// Pure: no sockets, so the framing of outside bytes is unit-tested and fuzzed alone.
#pragma once

#include <cstddef>
#include <optional>
#include <string>
#include <string_view>

namespace lamina::ur5::comm {

class LineFramer {
 public:
  // A partial line longer than this is garbage (no dashboard line comes close); append() then
  // reports overflow and the caller drops the connection.
  static constexpr std::size_t kMaxLineBytes = 65536;

  // False when the partial line is now longer than kMaxLineBytes (the buffer is cleared).
  bool append(std::string_view bytes);
  // The next complete line without "\n" and without one trailing "\r".
  std::optional<std::string> next();
  std::size_t buffered() const { return buffer_.size() - read_pos_; }
  void clear() {
    buffer_.clear();
    read_pos_ = 0;
  }

 private:
  std::string buffer_;
  std::size_t read_pos_ = 0;
};

}  // namespace lamina::ur5::comm
