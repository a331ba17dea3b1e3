#include "process.hpp"

#include <unistd.h>

#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

namespace lamina::testing {

int test_domain(const std::string& salt) {
  const size_t h = std::hash<std::string>{}(salt) ^ (static_cast<size_t>(::getpid()) * 2654435761u);
  return 1 + static_cast<int>(h % 200);
}

std::string temp_dir(const std::string& name) {
  auto dir = std::filesystem::temp_directory_path() /
             ("lamina-test-" + name + "-" + std::to_string(::getpid()));
  std::filesystem::remove_all(dir);
  std::filesystem::create_directories(dir);
  return dir.string();
}

std::string read_file(const std::string& path) {
  std::ifstream in(path);
  std::stringstream ss;
  ss << in.rdbuf();
  return ss.str();
}

}  // namespace lamina::testing
