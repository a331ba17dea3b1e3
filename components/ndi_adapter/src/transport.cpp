#include "lamina/ndi_adapter/transport.hpp"

#include <arpa/inet.h>
#include <errno.h>
#include <fcntl.h>
#include <netdb.h>
#include <netinet/in.h>
#include <netinet/tcp.h>
#include <poll.h>
#include <sys/socket.h>
#include <termios.h>
#include <time.h>
#include <unistd.h>

#include <cstring>

namespace lamina::ndi {

unsigned int termios_speed_or_zero(int baud) {
  switch (baud) {
    case 9600:
      return B9600;
    case 19200:
      return B19200;
    case 38400:
      return B38400;
    case 57600:
      return B57600;
    case 115200:
      return B115200;
    case 230400:
      return B230400;
    case 921600:
      return B921600;
    default:
      return B0;
  }
}

namespace {

std::string errno_text() { return std::strerror(errno); }

speed_t termios_speed(int baud) {
  const speed_t s = static_cast<speed_t>(termios_speed_or_zero(baud));
  if (s == B0) {
    throw NdiError("baud " + std::to_string(baud) +
                   " is not supported by this serial driver (9600, 19200, 38400, 57600, 115200, "
                   "230400, 921600)");
  }
  return s;
}

// Shared by both transports: poll() + read/write on a non-blocking descriptor.
class FdTransport : public Transport {
 public:
  FdTransport(int fd, std::string name) : fd_(fd), name_(std::move(name)) {}
  ~FdTransport() override {
    if (fd_ >= 0) ::close(fd_);
  }
  void write_all(std::string_view bytes) override {
    std::size_t done = 0;
    const int64_t deadline = monotonic_ns() + 2'000'000'000;
    while (done < bytes.size()) {
      const ssize_t n = ::write(fd_, bytes.data() + done, bytes.size() - done);
      if (n > 0) {
        done += static_cast<std::size_t>(n);
        continue;
      }
      if (n < 0 && (errno == EAGAIN || errno == EINTR)) {
        if (monotonic_ns() > deadline) throw LinkError(name_ + ": write timed out");
        pollfd p{fd_, POLLOUT, 0};
        ::poll(&p, 1, 50);
        continue;
      }
      throw LinkError(name_ + ": write failed: " + errno_text());
    }
  }
  std::size_t read_some(uint8_t* buffer, std::size_t capacity,
                        std::chrono::milliseconds timeout) override {
    pollfd p{fd_, POLLIN, 0};
    const int r = ::poll(&p, 1, static_cast<int>(timeout.count()));
    if (r < 0) {
      if (errno == EINTR) return 0;
      throw LinkError(name_ + ": poll failed: " + errno_text());
    }
    if (r == 0) return 0;
    const ssize_t n = ::read(fd_, buffer, capacity);
    if (n > 0) return static_cast<std::size_t>(n);
    if (n == 0) throw LinkError(name_ + ": the other end closed the link");
    if (errno == EAGAIN || errno == EINTR) return 0;
    throw LinkError(name_ + ": read failed: " + errno_text());
  }
  std::string describe() const override { return name_; }

 protected:
  int fd_;
  std::string name_;
};

class SerialTransport : public FdTransport {
 public:
  using FdTransport::FdTransport;
  bool is_serial() const override { return true; }
  void set_baud(int baud) override {
    termios t{};
    if (tcgetattr(fd_, &t) != 0) throw LinkError(name_ + ": tcgetattr failed: " + errno_text());
    cfmakeraw(&t);
    t.c_cflag &= ~static_cast<tcflag_t>(CSIZE | PARENB | CSTOPB | CRTSCTS);
    t.c_cflag |= CS8 | CLOCAL | CREAD;
    t.c_iflag &= ~static_cast<tcflag_t>(IXON | IXOFF | IXANY);
    t.c_cc[VMIN] = 0;
    t.c_cc[VTIME] = 0;
    const speed_t s = termios_speed(baud);
    cfsetispeed(&t, s);
    cfsetospeed(&t, s);
    if (tcsetattr(fd_, TCSANOW, &t) != 0)
      throw LinkError(name_ + ": tcsetattr failed: " + errno_text());
  }
  // The flush of both queues comes first, as ndicapi does; a pseudo-terminal ignores the break
  // itself (reference §3.4), so the caller must cope with no RESET reply.
  void send_break() override {
    tcflush(fd_, TCIOFLUSH);
    tcsendbreak(fd_, 0);
  }
  void flush_input() override { tcflush(fd_, TCIFLUSH); }
};

class TcpTransport : public FdTransport {
 public:
  using FdTransport::FdTransport;
  bool is_serial() const override { return false; }
};

}  // namespace

std::unique_ptr<Transport> open_serial(const std::string& device, int baud) {
  const int fd = ::open(device.c_str(), O_RDWR | O_NOCTTY | O_NONBLOCK | O_CLOEXEC);
  if (fd < 0) throw LinkError("cannot open serial device '" + device + "': " + errno_text());
  auto t = std::make_unique<SerialTransport>(fd, "serial " + device);
  t->set_baud(baud);
  t->flush_input();
  return t;
}

std::unique_ptr<Transport> open_tcp(const std::string& host, int port,
                                    std::chrono::milliseconds timeout) {
  addrinfo hints{};
  hints.ai_family = AF_INET;
  hints.ai_socktype = SOCK_STREAM;
  addrinfo* res = nullptr;
  const std::string name = "tcp " + host + ":" + std::to_string(port);
  if (getaddrinfo(host.c_str(), std::to_string(port).c_str(), &hints, &res) != 0 || !res) {
    throw LinkError(name + ": cannot resolve host");
  }
  const int fd = ::socket(res->ai_family, SOCK_STREAM | SOCK_NONBLOCK | SOCK_CLOEXEC, 0);
  if (fd < 0) {
    freeaddrinfo(res);
    throw LinkError(name + ": socket failed: " + errno_text());
  }
  int rc = ::connect(fd, res->ai_addr, res->ai_addrlen);
  freeaddrinfo(res);
  if (rc != 0 && errno != EINPROGRESS) {
    const std::string why = errno_text();
    ::close(fd);
    throw LinkError(name + ": connect failed: " + why);
  }
  if (rc != 0) {
    pollfd p{fd, POLLOUT, 0};
    if (::poll(&p, 1, static_cast<int>(timeout.count())) != 1) {
      ::close(fd);
      throw LinkError(name + ": connect timed out");
    }
    int err = 0;
    socklen_t len = sizeof err;
    getsockopt(fd, SOL_SOCKET, SO_ERROR, &err, &len);
    if (err != 0) {
      ::close(fd);
      throw LinkError(name + ": connect failed: " + std::strerror(err));
    }
  }
  const int one = 1;
  setsockopt(fd, IPPROTO_TCP, TCP_NODELAY, &one, sizeof one);
  return std::make_unique<TcpTransport>(fd, name);
}

}  // namespace lamina::ndi
