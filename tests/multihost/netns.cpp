#include "netns.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>

namespace lamina::testing {

bool NetnsLab::available(std::string* why) {
  if (::geteuid() != 0) {
    *why = "network namespaces need root";
    return false;
  }
  if (std::system("command -v ip >/dev/null 2>&1") != 0) {
    *why = "iproute2 (ip) is not installed";
    return false;
  }
  const std::string probe = "lamina-probe-" + std::to_string(::getpid());
  if (std::system(("ip netns add " + probe + " >/dev/null 2>&1").c_str()) != 0) {
    *why = "cannot create a network namespace here";
    return false;
  }
  std::system(("ip netns del " + probe + " >/dev/null 2>&1").c_str());
  return true;
}

bool NetnsLab::run(const std::string& cmd) {
  if (std::system((cmd + " >/dev/null 2>&1").c_str()) != 0) {
    ok_ = false;
    if (error_.empty()) error_ = "failed: " + cmd;
    return false;
  }
  return true;
}

NetnsLab::NetnsLab(const std::string& tag, int hosts) {
  const std::string base = "lam" + tag + std::to_string(::getpid() % 100000);
  for (int h = 0; h < hosts; ++h) {
    names_.push_back(base + "h" + std::to_string(h));
    run("ip netns add " + names_.back());
    run("ip -n " + names_.back() + " link set lo up");
  }
  for (int h = 1; h < hosts; ++h) {
    const std::string a = "va" + std::to_string(::getpid() % 100000) + "x" + std::to_string(h);
    const std::string b = "vb" + std::to_string(::getpid() % 100000) + "x" + std::to_string(h);
    const std::string net = "10.231." + std::to_string(h) + ".";
    run("ip link add " + a + " netns " + names_[0] + " type veth peer name " + b + " netns " + names_[h]);
    run("ip -n " + names_[0] + " addr add " + net + "1/24 dev " + a);
    run("ip -n " + names_[h] + " addr add " + net + "2/24 dev " + b);
    run("ip -n " + names_[0] + " link set " + a + " up multicast on");
    run("ip -n " + names_[h] + " link set " + b + " up multicast on");
    // Multicast discovery (SIMPLE) needs a route for 239.255.0.1 on the link.
    run("ip -n " + names_[h] + " route add 224.0.0.0/4 dev " + b);
    if (h == 1) run("ip -n " + names_[0] + " route add 224.0.0.0/4 dev " + a);
  }
}

NetnsLab::~NetnsLab() {
  for (const auto& n : names_) std::system(("ip netns del " + n + " >/dev/null 2>&1").c_str());
}

std::vector<std::string> NetnsLab::exec_in(int host) const { return {"/usr/sbin/ip", "netns", "exec", ns(host)}; }

void NetnsLab::set_link(int host, bool up) {
  const std::string b = "vb" + std::to_string(::getpid() % 100000) + "x" + std::to_string(host);
  run("ip -n " + ns(host) + " link set " + b + (up ? " up" : " down"));
}

long long NetnsLab::rx_bytes(int host) const {
  const std::string b = "vb" + std::to_string(::getpid() % 100000) + "x" + std::to_string(host);
  const std::string cmd = "ip netns exec " + ns(host) + " cat /sys/class/net/" + b + "/statistics/rx_bytes";
  FILE* f = ::popen(cmd.c_str(), "r");
  if (!f) return -1;
  long long v = -1;
  if (std::fscanf(f, "%lld", &v) != 1) v = -1;
  ::pclose(f);
  return v;
}

}  // namespace lamina::testing
