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
  const std::string id = std::to_string(::getpid() % 100000);
  const std::string base = "lam" + tag + id;
  switch_ = base + "sw";
  run("ip netns add " + switch_);
  // Snooping off: without an IGMP querier on the segment the bridge could prune the SPDP
  // multicast group; a plain switch floods it.
  run("ip -n " + switch_ + " link add br0 type bridge mcast_snooping 0");
  run("ip -n " + switch_ + " link set br0 up");
  for (int h = 0; h < hosts; ++h) {
    names_.push_back(base + "h" + std::to_string(h));
    const std::string& n = names_.back();
    run("ip netns add " + n);
    run("ip -n " + n + " link set lo up");
    const std::string port = "sp" + id + "x" + std::to_string(h);
    const std::string nic = "vb" + id + "x" + std::to_string(h);
    run("ip link add " + port + " netns " + switch_ + " type veth peer name " + nic + " netns " +
        n);
    run("ip -n " + switch_ + " link set " + port + " master br0");
    run("ip -n " + switch_ + " link set " + port + " up");
    run("ip -n " + n + " addr add " + address(h) + "/24 dev " + nic);
    run("ip -n " + n + " link set " + nic + " up multicast on");
    // Multicast discovery (SIMPLE) needs a route for 239.255.0.1 on the link.
    run("ip -n " + n + " route add 224.0.0.0/4 dev " + nic);
  }
}

NetnsLab::~NetnsLab() {
  for (const auto& n : names_) std::system(("ip netns del " + n + " >/dev/null 2>&1").c_str());
  if (!switch_.empty()) std::system(("ip netns del " + switch_ + " >/dev/null 2>&1").c_str());
}

std::string NetnsLab::address(int host) const { return "10.231.0." + std::to_string(host + 1); }

std::vector<std::string> NetnsLab::exec_in(int host) const {
  return {"/usr/sbin/ip", "netns", "exec", ns(host)};
}

void NetnsLab::set_link(int host, bool up) {
  // At the switch's end, as when a cable is pulled: the host keeps its address and routes
  // (its NIC just loses carrier), so plugging back in restores the link as it was.
  const std::string port = "sp" + std::to_string(::getpid() % 100000) + "x" + std::to_string(host);
  run("ip -n " + switch_ + " link set " + port + (up ? " up" : " down"));
}

long long NetnsLab::rx_bytes(int host) const {
  const std::string b = "vb" + std::to_string(::getpid() % 100000) + "x" + std::to_string(host);
  const std::string cmd =
      "ip netns exec " + ns(host) + " cat /sys/class/net/" + b + "/statistics/rx_bytes";
  FILE* f = ::popen(cmd.c_str(), "r");
  if (!f) return -1;
  long long v = -1;
  if (std::fscanf(f, "%lld", &v) != 1) v = -1;
  ::pclose(f);
  return v;
}

}  // namespace lamina::testing
