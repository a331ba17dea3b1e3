#include "dashboard_stop.hpp"

#include <arpa/inet.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <chrono>
#include <cstring>

namespace lamina::safety_monitor {

namespace {

// Reads one '\n'-terminated line within the deadline.
bool read_line(int fd, std::string& line, std::chrono::steady_clock::time_point deadline) {
  line.clear();
  for (;;) {
    const auto left = std::chrono::duration_cast<std::chrono::milliseconds>(
                          deadline - std::chrono::steady_clock::now())
                          .count();
    if (left <= 0) return false;
    pollfd p{fd, POLLIN, 0};
    if (::poll(&p, 1, static_cast<int>(left)) <= 0) return false;
    char c = 0;
    const ssize_t n = ::recv(fd, &c, 1, 0);
    if (n <= 0) return false;
    if (c == '\n') return true;
    if (c != '\r' && line.size() < 512) line += c;
  }
}

}  // namespace

DashboardStop::DashboardStop(std::string host, int port, int timeout_ms, LogFn log)
    : host_(std::move(host)), port_(port), timeout_ms_(timeout_ms), log_(std::move(log)) {
  thread_ = std::thread([this] { run(); });
}

DashboardStop::~DashboardStop() {
  {
    std::lock_guard<std::mutex> lock(m_);
    stop_ = true;
  }
  cv_.notify_all();
  thread_.join();
}

void DashboardStop::request(bool power_off, const std::string& why) {
  {
    std::lock_guard<std::mutex> lock(m_);
    pending_ = true;
    pending_power_off_ = pending_power_off_ || power_off;
    pending_why_ = why;
  }
  cv_.notify_all();
}

std::string DashboardStop::send(const std::string& command, std::string& reply) const {
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC | SOCK_NONBLOCK, 0);
  if (fd < 0) return std::string("socket: ") + std::strerror(errno);
  sockaddr_in a{};
  a.sin_family = AF_INET;
  a.sin_port = htons(static_cast<std::uint16_t>(port_));
  if (::inet_pton(AF_INET, host_.c_str(), &a.sin_addr) != 1) {
    ::close(fd);
    return "bad address '" + host_ + "'";
  }
  const auto deadline = std::chrono::steady_clock::now() + std::chrono::milliseconds(timeout_ms_);
  std::string error;
  if (::connect(fd, reinterpret_cast<sockaddr*>(&a), sizeof a) != 0 && errno != EINPROGRESS) {
    error = std::string("connect: ") + std::strerror(errno);
  } else {
    pollfd p{fd, POLLOUT, 0};
    int so_error = 0;
    socklen_t len = sizeof so_error;
    if (::poll(&p, 1, timeout_ms_) <= 0 ||
        ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &so_error, &len) != 0 || so_error != 0) {
      error = std::string("connect: ") + (so_error ? std::strerror(so_error) : "timed out");
    }
  }
  std::string welcome;
  if (error.empty() && !read_line(fd, welcome, deadline)) error = "no welcome line";
  if (error.empty()) {
    const std::string line = command + "\n";
    if (::send(fd, line.data(), line.size(), MSG_NOSIGNAL) != static_cast<ssize_t>(line.size()))
      error = "send failed";
  }
  if (error.empty() && !read_line(fd, reply, deadline)) error = "no reply to '" + command + "'";
  ::close(fd);
  return error;
}

void DashboardStop::run() {
  for (;;) {
    bool power_off = false;
    std::string why;
    {
      std::unique_lock<std::mutex> lock(m_);
      cv_.wait(lock, [&] { return stop_ || pending_; });
      if (stop_) return;
      power_off = pending_power_off_;
      why = pending_why_;
      pending_ = pending_power_off_ = false;
    }
    // `stop` first (it also aborts the program), then `power off` where asked. The exact reply
    // strings of a UR controller are "Stopped" and "Powering off".
    std::string reply;
    std::string error = send("stop", reply);
    log_(error.empty() && reply == "Stopped",
         "dashboard stop (" + why + "): " + (error.empty() ? "'" + reply + "'" : error));
    if (power_off) {
      error = send("power off", reply);
      log_(error.empty() && reply == "Powering off",
           "dashboard power off (" + why + "): " + (error.empty() ? "'" + reply + "'" : error));
    }
  }
}

}  // namespace lamina::safety_monitor
