#include "lamina/ur5/comm/stream_framer.hpp"

#include <stdexcept>
#include <string>

#include "lamina/core/errors.hpp"

namespace lamina::ur5::comm {

StreamFramer::StreamFramer(std::size_t min_size, std::size_t max_size)
    : min_size_(min_size), max_size_(max_size) {
  if (min_size < 4 || max_size < min_size) {
    throw core::InvalidArgument("StreamFramer: bad size range [" + std::to_string(min_size) + ", " +
                                std::to_string(max_size) + "]");
  }
  buffer_.reserve(4 * max_size);
}

void StreamFramer::feed(const std::uint8_t* data, std::size_t size) {
  // Compact before growing so the buffer stays near a few messages long.
  if (read_pos_ > 0 &&
      (read_pos_ >= buffer_.size() / 2 || buffer_.size() + size > buffer_.capacity())) {
    buffer_.erase(buffer_.begin(), buffer_.begin() + static_cast<std::ptrdiff_t>(read_pos_));
    last_start_ = last_start_ >= read_pos_ ? last_start_ - read_pos_ : 0;
    read_pos_ = 0;
  }
  buffer_.insert(buffer_.end(), data, data + size);
}

bool StreamFramer::plausible(std::size_t size) const {
  if (resyncing_ && good_size_ != 0) return size == good_size_;
  return size >= min_size_ && size <= max_size_;
}

void StreamFramer::skip_byte() {
  if (!resyncing_) ++resync_events_;
  resyncing_ = true;
  ++read_pos_;
  ++skipped_bytes_;
}

bool StreamFramer::next(const std::uint8_t*& message, std::size_t& size) {
  while (buffered() >= 4) {
    const std::uint8_t* p = buffer_.data() + read_pos_;
    const std::size_t declared =
        (std::size_t{p[0]} << 24) | (std::size_t{p[1]} << 16) | (std::size_t{p[2]} << 8) | p[3];
    if (!plausible(declared)) {
      skip_byte();
      continue;
    }
    if (buffered() < declared) return false;
    message = p;
    size = declared;
    last_start_ = read_pos_;
    last_size_ = declared;
    read_pos_ += declared;
    return true;
  }
  return false;
}

void StreamFramer::reject_last() {
  if (last_size_ == 0) return;
  read_pos_ = last_start_;
  last_size_ = 0;
  skip_byte();
}

void StreamFramer::accept_last() {
  if (last_size_ == 0) return;
  good_size_ = last_size_;
  resyncing_ = false;
  last_size_ = 0;
}

void StreamFramer::reset() {
  buffer_.clear();
  read_pos_ = last_start_ = last_size_ = 0;
  good_size_ = 0;
  resyncing_ = false;
}

}  // namespace lamina::ur5::comm
