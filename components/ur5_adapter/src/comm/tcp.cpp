#include "lamina/ur5/comm/tcp.hpp"

#include <arpa/inet.h>
#include <fcntl.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>

namespace lamina::ur5::comm {

namespace {

sockaddr_in make_address(const std::string& host, std::uint16_t port) {
  sockaddr_in addr{};
  addr.sin_family = AF_INET;
  addr.sin_port = htons(port);
  if (inet_pton(AF_INET, host.c_str(), &addr.sin_addr) != 1) {
    throw TcpError("'" + host + "' is not an IPv4 address");
  }
  return addr;
}

using Clock = std::chrono::steady_clock;

int remaining_ms(Clock::time_point deadline) {
  const auto left =
      std::chrono::duration_cast<std::chrono::milliseconds>(deadline - Clock::now()).count();
  return left < 0 ? 0 : static_cast<int>(left);
}

}  // namespace

void configure_stream_socket(int fd) {
  const int one = 1;
  ::setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  ::fcntl(fd, F_SETFL, ::fcntl(fd, F_GETFL, 0) | O_NONBLOCK);
}

TcpConnection::~TcpConnection() { close(); }

TcpConnection::TcpConnection(TcpConnection&& other) noexcept
    : fd_(other.fd_), lines_(std::move(other.lines_)) {
  other.fd_ = -1;
}

TcpConnection& TcpConnection::operator=(TcpConnection&& other) noexcept {
  if (this != &other) {
    close();
    fd_ = other.fd_;
    lines_ = std::move(other.lines_);
    other.fd_ = -1;
  }
  return *this;
}

TcpConnection TcpConnection::connect(const std::string& host, std::uint16_t port,
                                     std::chrono::milliseconds timeout) {
  const sockaddr_in addr = make_address(host, port);
  const std::string where = host + ":" + std::to_string(port);
  const int fd = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd < 0) throw TcpError("socket() for " + where + ": " + std::strerror(errno));
  TcpConnection conn(fd);
  configure_stream_socket(fd);
  if (::connect(fd, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0) {
    if (errno != EINPROGRESS) throw TcpError("connect to " + where + ": " + std::strerror(errno));
    pollfd pfd{fd, POLLOUT, 0};
    const int rc = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
    if (rc == 0)
      throw TcpError("connect to " + where + ": timed out after " +
                     std::to_string(timeout.count()) + " ms");
    int err = 0;
    socklen_t len = sizeof err;
    ::getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
    if (rc < 0 || err != 0)
      throw TcpError("connect to " + where + ": " + std::strerror(rc < 0 ? errno : err));
  }
  return conn;
}

bool TcpConnection::send_all(const void* data, std::size_t size,
                             std::chrono::milliseconds timeout) {
  if (fd_ < 0) return false;
  const auto deadline = Clock::now() + timeout;
  const auto* p = static_cast<const char*>(data);
  while (size > 0) {
    const ssize_t n = ::send(fd_, p, size, MSG_NOSIGNAL);
    if (n > 0) {
      p += n;
      size -= static_cast<std::size_t>(n);
      continue;
    }
    if (n < 0 && errno == EINTR) continue;
    if (n < 0 && (errno == EAGAIN || errno == EWOULDBLOCK)) {
      pollfd pfd{fd_, POLLOUT, 0};
      const int left = remaining_ms(deadline);
      if (left == 0 || ::poll(&pfd, 1, left) <= 0) {
        close();
        return false;
      }
      continue;
    }
    close();
    return false;
  }
  return true;
}

long TcpConnection::receive_some(void* buffer, std::size_t capacity,
                                 std::chrono::milliseconds timeout) {
  if (fd_ < 0) return -1;
  for (;;) {
    const ssize_t n = ::recv(fd_, buffer, capacity, 0);
    if (n > 0) return static_cast<long>(n);
    if (n == 0) {
      close();
      return -1;
    }
    if (errno == EINTR) continue;
    if (errno != EAGAIN && errno != EWOULDBLOCK) {
      close();
      return -1;
    }
    pollfd pfd{fd_, POLLIN, 0};
    const int rc = ::poll(&pfd, 1, static_cast<int>(timeout.count()));
    if (rc == 0) return 0;
    if (rc < 0 && errno == EINTR) continue;
    if (rc < 0) {
      close();
      return -1;
    }
    if ((pfd.revents & POLLIN) == 0) {
      close();
      return -1;
    }
    timeout = std::chrono::milliseconds(0);  // data is there now; one more recv
  }
}

bool TcpConnection::read_line(std::string& line, std::chrono::milliseconds timeout) {
  const auto deadline = Clock::now() + timeout;
  for (;;) {
    if (auto next = lines_.next()) {
      line = std::move(*next);
      return true;
    }
    char buf[1024];
    const int left = remaining_ms(deadline);
    const long n = receive_some(buf, sizeof buf, std::chrono::milliseconds(left));
    if (n <= 0) return false;
    if (!lines_.append(std::string_view(buf, static_cast<std::size_t>(n)))) {  // garbage
      close();
      return false;
    }
  }
}

void TcpConnection::close() noexcept {
  if (fd_ >= 0) ::close(fd_);
  fd_ = -1;
  lines_.clear();
}

void TcpConnection::shutdown() noexcept {
  if (fd_ >= 0) ::shutdown(fd_, SHUT_RDWR);
}

TcpListener::TcpListener(const std::string& host, std::uint16_t port) {
  const sockaddr_in addr = make_address(host, port);
  fd_ = ::socket(AF_INET, SOCK_STREAM | SOCK_CLOEXEC, 0);
  if (fd_ < 0) throw TcpError(std::string("socket(): ") + std::strerror(errno));
  const int one = 1;
  ::setsockopt(fd_, SOL_SOCKET, SO_REUSEADDR, &one, sizeof one);
  if (::bind(fd_, reinterpret_cast<const sockaddr*>(&addr), sizeof addr) != 0 ||
      ::listen(fd_, 8) != 0) {
    const std::string why = std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    throw TcpError("cannot listen on " + host + ":" + std::to_string(port) + ": " + why);
  }
  ::fcntl(fd_, F_SETFL, ::fcntl(fd_, F_GETFL, 0) | O_NONBLOCK);
  sockaddr_in bound{};
  socklen_t len = sizeof bound;
  ::getsockname(fd_, reinterpret_cast<sockaddr*>(&bound), &len);
  port_ = ntohs(bound.sin_port);
}

TcpListener::~TcpListener() {
  if (fd_ >= 0) ::close(fd_);
}

TcpConnection TcpListener::accept_pending() {
  const int fd = ::accept4(fd_, nullptr, nullptr, SOCK_CLOEXEC);
  if (fd < 0) return TcpConnection();
  configure_stream_socket(fd);
  return TcpConnection(fd);
}

}  // namespace lamina::ur5::comm
