// TCP plumbing for the UR interfaces: a client connection with timeouts on every call, a
// listener for the simulator and test servers, and the reconnect backoff. Setup that cannot
// succeed throws (TcpError); the calls used on hot paths return bool / byte counts instead.
// IPv4 literals only: the adapter talks to a controller at a fixed address, tests to 127.0.0.1.
#pragma once

#include <algorithm>
#include <chrono>
#include <cstddef>
#include <cstdint>
#include <stdexcept>
#include <string>

#include "lamina/ur5/comm/line_framer.hpp"

#include "lamina/core/errors.hpp"

namespace lamina::ur5::comm {

// A connection that failed or broke (a run-time failure, exit 1).
class TcpError : public core::RuntimeFailure {
 public:
  using core::RuntimeFailure::RuntimeFailure;
};

class TcpConnection {
 public:
  TcpConnection() = default;
  explicit TcpConnection(int fd) : fd_(fd) {}
  ~TcpConnection();
  TcpConnection(TcpConnection&& other) noexcept;
  TcpConnection& operator=(TcpConnection&& other) noexcept;
  TcpConnection(const TcpConnection&) = delete;
  TcpConnection& operator=(const TcpConnection&) = delete;

  // Throws TcpError naming host:port and the reason (refused, timeout, bad address).
  static TcpConnection connect(const std::string& host, std::uint16_t port,
                               std::chrono::milliseconds timeout);

  bool is_open() const { return fd_ >= 0; }
  int fd() const { return fd_; }
  // Writes everything within `timeout`; false (and the connection closed) on error or timeout.
  bool send_all(const void* data, std::size_t size, std::chrono::milliseconds timeout);
  bool send_all(const std::string& text, std::chrono::milliseconds timeout) {
    return send_all(text.data(), text.size(), timeout);
  }
  // > 0: bytes read; 0: nothing within `timeout`; -1: peer closed or error (connection closed).
  long receive_some(void* buffer, std::size_t capacity, std::chrono::milliseconds timeout);
  // One '\n'-terminated line (without "\n" or a trailing "\r"); false on timeout/close.
  // Bytes after the newline are kept for the next call.
  bool read_line(std::string& line, std::chrono::milliseconds timeout);
  void close() noexcept;
  // Wakes a thread blocked in receive_some() from another thread (shutdown, not close).
  void shutdown() noexcept;

 private:
  int fd_ = -1;
  LineFramer lines_;
};

class TcpListener {
 public:
  // Binds host:port (port 0 = an ephemeral port); throws TcpError.
  TcpListener(const std::string& host, std::uint16_t port);
  ~TcpListener();
  TcpListener(const TcpListener&) = delete;
  TcpListener& operator=(const TcpListener&) = delete;
  std::uint16_t port() const { return port_; }
  int fd() const { return fd_; }
  // A pending connection or an invalid one when none is waiting (non-blocking).
  TcpConnection accept_pending();

 private:
  int fd_ = -1;
  std::uint16_t port_ = 0;
};

// Exponential backoff for reconnects: initial, doubling, capped.
class Backoff {
 public:
  Backoff(std::chrono::milliseconds initial, std::chrono::milliseconds max)
      : initial_(initial), max_(max), next_(initial) {}
  std::chrono::milliseconds next() {
    const auto d = next_;
    next_ = std::min(max_, next_ * 2);
    return d;
  }
  void reset() { next_ = initial_; }

 private:
  std::chrono::milliseconds initial_, max_, next_;
};

// Disables Nagle and sets non-blocking mode; used for every stream the project opens.
void configure_stream_socket(int fd);

}  // namespace lamina::ur5::comm
