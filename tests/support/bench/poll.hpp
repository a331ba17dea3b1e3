// Waiting on a condition another process or thread makes true (a log line, a file, a sample):
// checked every 5 ms until the timeout, then once more.
#pragma once

#include <chrono>
#include <functional>
#include <thread>

namespace lamina::testing {

inline bool poll_until(const std::function<bool()>& pred, std::chrono::milliseconds timeout) {
  const auto until = std::chrono::steady_clock::now() + timeout;
  while (std::chrono::steady_clock::now() < until) {
    if (pred()) return true;
    std::this_thread::sleep_for(std::chrono::milliseconds(5));
  }
  return pred();
}

}  // namespace lamina::testing
