// Reassembles length-prefixed big-endian messages from a TCP byte stream (TCP keeps no message
// boundaries: one read may hold half a message or several). The length is read from each
// message, never assumed. Garbage is survived: a size outside the accepted range, or a message
// the caller rejects (reject_last), makes the framer skip forward byte by byte until a
// plausible header appears again (the last good size once one was seen), counting the bytes
// it skipped so the caller can report the corruption.
#pragma once

#include <cstddef>
#include <cstdint>
#include <vector>

namespace lamina::ur5::comm {

class StreamFramer {
 public:
  StreamFramer(std::size_t min_size, std::size_t max_size);

  void feed(const std::uint8_t* data, std::size_t size);
  // The next complete message (size field included) or false when more bytes are needed. The
  // pointer stays valid until the next feed()/next()/reset().
  bool next(const std::uint8_t*& message, std::size_t& size);
  // The last message returned by next() was corrupt: resume the search one byte after its start.
  void reject_last();
  // The last message decoded fine: its size becomes the resynchronisation target.
  void accept_last();
  void reset();

  std::size_t buffered() const { return buffer_.size() - read_pos_; }
  std::uint64_t skipped_bytes() const { return skipped_bytes_; }
  std::uint64_t resync_events() const { return resync_events_; }

 private:
  bool plausible(std::size_t size) const;
  void skip_byte();

  std::size_t min_size_;
  std::size_t max_size_;
  std::vector<std::uint8_t> buffer_;
  std::size_t read_pos_ = 0;
  std::size_t last_start_ = 0;
  std::size_t last_size_ = 0;
  std::size_t good_size_ = 0;  // 0 until a message decoded fine
  bool resyncing_ = false;
  std::uint64_t skipped_bytes_ = 0;
  std::uint64_t resync_events_ = 0;
};

}  // namespace lamina::ur5::comm
