// Test support: a domain id and a temporary folder per test, and file reading.
#pragma once

#include <string>

#include "lamina/core/child_process.hpp"

namespace lamina::testing {

using core::ChildProcess;

// A DDS domain id for this test process: derived from the pid and a salt, in [1, 200], so
// parallel tests (ctest -j2) do not hear each other.
int test_domain(const std::string& salt);
// A fresh temporary directory for this test.
std::string temp_dir(const std::string& name);
std::string read_file(const std::string& path);

}  // namespace lamina::testing
