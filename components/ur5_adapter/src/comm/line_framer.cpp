#include "lamina/ur5/comm/line_framer.hpp"

namespace lamina::ur5::comm {

bool LineFramer::append(std::string_view bytes) {
  // Compact before growing so a long-lived connection does not keep every line it ever read.
  if (read_pos_ > 0 && read_pos_ >= buffer_.size() / 2) {
    buffer_.erase(0, read_pos_);
    read_pos_ = 0;
  }
  buffer_.append(bytes.data(), bytes.size());
  const std::size_t last_nl = buffer_.rfind('\n');
  const std::size_t partial_start =
      last_nl == std::string::npos || last_nl < read_pos_ ? read_pos_ : last_nl + 1;
  if (buffer_.size() - partial_start > kMaxLineBytes) {
    clear();
    return false;
  }
  return true;
}

std::optional<std::string> LineFramer::next() {
  const std::size_t nl = buffer_.find('\n', read_pos_);
  if (nl == std::string::npos) return std::nullopt;
  std::string line = buffer_.substr(read_pos_, nl - read_pos_);
  read_pos_ = nl + 1;
  if (read_pos_ == buffer_.size()) clear();
  if (!line.empty() && line.back() == '\r') line.pop_back();
  return line;
}

}  // namespace lamina::ur5::comm
