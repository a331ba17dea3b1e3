// A capture of the UDP datagrams one DDS domain sends over the loopback interface, taken with
// a raw packet socket (AF_PACKET on lo; needs CAP_NET_RAW, i.e. root as in CI) so that a test
// can look at exactly the bytes on the wire. Only the domain's RTPS ports are kept (7400 +
// 250 * domain, 250 ports), so other tests' traffic on lo neither pollutes nor bloats it.
#pragma once

#include <atomic>
#include <cstddef>
#include <mutex>
#include <string>
#include <thread>

namespace lamina::testing {

class LoopbackCapture {
 public:
  explicit LoopbackCapture(int domain);  // starts capturing at once
  ~LoopbackCapture();
  LoopbackCapture(const LoopbackCapture&) = delete;
  LoopbackCapture& operator=(const LoopbackCapture&) = delete;

  // Empty when capturing; else why the socket could not be opened.
  const std::string& error() const { return error_; }
  // Stops the capture (idempotent); the UDP payloads seen, concatenated.
  std::string stop();
  std::size_t datagrams() const { return datagrams_; }

 private:
  void run();

  int port_min_ = 0, port_max_ = 0;
  int fd_ = -1;
  std::string error_;
  std::atomic<bool> stopping_{false};
  std::atomic<std::size_t> datagrams_{0};
  std::mutex mutex_;
  std::string payloads_;
  std::thread thread_;
};

}  // namespace lamina::testing
