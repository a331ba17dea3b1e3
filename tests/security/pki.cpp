#include "pki.hpp"

#include <gtest/gtest.h>

#include <chrono>
#include <map>
#include <mutex>

#include "process.hpp"

namespace lamina::testing {

const std::string& security_dir(const std::string& name) {
  static std::mutex m;
  static std::map<std::string, std::string> made;
  std::lock_guard<std::mutex> lock(m);
  auto it = made.find(name);
  if (it != made.end()) return it->second;
  const std::string dir = temp_dir("security-" + name) + "/pki";
  ChildProcess script({"/bin/bash", std::string(LAMINA_SOURCE_DIR) + "/scripts/security", "--out",
                       dir, "--days", "2"},
                      dir + ".log");
  const auto rc = script.wait(std::chrono::seconds(60));
  EXPECT_EQ(rc, 0) << script.log();
  return made.emplace(name, dir).first->second;
}

}  // namespace lamina::testing
