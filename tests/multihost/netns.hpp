// Test hosts on one machine: network namespaces joined by veth links, made and removed by the
// test itself (addresses exist only inside these namespaces). Needs root and iproute2; tests
// skip cleanly without them.
#pragma once

#include <string>
#include <vector>

namespace lamina::testing {

class NetnsLab {
 public:
  // `hosts` namespaces, each joined by a veth pair to one switch (a bridge in its own
  // namespace), host h at 10.231.0.<h+1>/24: a private range that exists only inside these
  // namespaces. Multicast floods the switch like a plain office LAN.
  explicit NetnsLab(const std::string& tag, int hosts);
  ~NetnsLab();
  NetnsLab(const NetnsLab&) = delete;
  NetnsLab& operator=(const NetnsLab&) = delete;

  static bool available(std::string* why);
  const std::string& ns(int host) const { return names_.at(static_cast<size_t>(host)); }
  // argv prefix that runs a command inside host's namespace.
  std::vector<std::string> exec_in(int host) const;
  std::string address(int host) const;
  // Unplugs (or plugs back) `host`'s cable to the switch.
  void set_link(int host, bool up);
  // Bytes received so far on `host`'s end of its cable.
  long long rx_bytes(int host) const;
  bool ok() const { return ok_; }
  const std::string& error() const { return error_; }

 private:
  bool run(const std::string& cmd);
  std::vector<std::string> names_;
  std::string switch_;
  bool ok_ = true;
  std::string error_;
};

}  // namespace lamina::testing
