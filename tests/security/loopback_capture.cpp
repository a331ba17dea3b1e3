#include "loopback_capture.hpp"

#include <arpa/inet.h>
#include <linux/if_ether.h>
#include <linux/if_packet.h>
#include <net/if.h>
#include <poll.h>
#include <sys/socket.h>
#include <unistd.h>

#include <cerrno>
#include <cstring>
#include <vector>

namespace lamina::testing {

LoopbackCapture::LoopbackCapture(int domain)
    : port_min_(7400 + 250 * domain), port_max_(7400 + 250 * domain + 249) {
  fd_ = ::socket(AF_PACKET, SOCK_RAW, htons(ETH_P_ALL));
  if (fd_ < 0) {
    error_ = std::string("cannot open a raw packet socket (needs root / CAP_NET_RAW): ") +
             std::strerror(errno);
    return;
  }
  // Room for a burst of discovery and data while the test thread is busy.
  const int buffer = 16 << 20;
  if (::setsockopt(fd_, SOL_SOCKET, SO_RCVBUFFORCE, &buffer, sizeof buffer) != 0) {
    ::setsockopt(fd_, SOL_SOCKET, SO_RCVBUF, &buffer, sizeof buffer);
  }
  sockaddr_ll where{};
  where.sll_family = AF_PACKET;
  where.sll_protocol = htons(ETH_P_ALL);
  where.sll_ifindex = static_cast<int>(::if_nametoindex("lo"));
  if (where.sll_ifindex == 0 ||
      ::bind(fd_, reinterpret_cast<sockaddr*>(&where), sizeof where) != 0) {
    error_ = std::string("cannot bind the packet socket to lo: ") + std::strerror(errno);
    ::close(fd_);
    fd_ = -1;
    return;
  }
  thread_ = std::thread([this] { run(); });
}

LoopbackCapture::~LoopbackCapture() {
  stop();
  if (fd_ >= 0) ::close(fd_);
}

std::string LoopbackCapture::stop() {
  stopping_ = true;
  if (thread_.joinable()) thread_.join();
  std::lock_guard<std::mutex> lock(mutex_);
  return payloads_;
}

void LoopbackCapture::run() {
  std::vector<unsigned char> frame(1 << 17);
  while (!stopping_) {
    pollfd p{fd_, POLLIN, 0};
    if (::poll(&p, 1, 50) <= 0) continue;
    sockaddr_ll from{};
    socklen_t from_len = sizeof from;
    const ssize_t n = ::recvfrom(fd_, frame.data(), frame.size(), 0,
                                 reinterpret_cast<sockaddr*>(&from), &from_len);
    // lo shows every datagram twice (sent and received): keep the received copy only.
    if (n <= 0 || from.sll_pkttype == PACKET_OUTGOING) continue;
    // Ethernet (14 bytes, zero addresses on lo) + IPv4 + UDP.
    constexpr std::size_t kEth = 14;
    if (static_cast<std::size_t>(n) < kEth + 20 + 8) continue;
    if (frame[12] != 0x08 || frame[13] != 0x00) continue;  // IPv4
    const unsigned char* ip = frame.data() + kEth;
    const std::size_t ip_header = static_cast<std::size_t>(ip[0] & 0x0f) * 4;
    if (ip[9] != IPPROTO_UDP || kEth + ip_header + 8 > static_cast<std::size_t>(n)) continue;
    const unsigned char* udp = ip + ip_header;
    const int dst_port = (udp[2] << 8) | udp[3];
    if (dst_port < port_min_ || dst_port > port_max_) continue;
    const auto* payload = reinterpret_cast<const char*>(udp + 8);
    const std::size_t payload_size = static_cast<std::size_t>(n) - kEth - ip_header - 8;
    ++datagrams_;
    std::lock_guard<std::mutex> lock(mutex_);
    payloads_.append(payload, payload_size);
  }
}

}  // namespace lamina::testing
