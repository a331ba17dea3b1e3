#include "lamina/core/logging.hpp"

#include <mutex>

#include <spdlog/sinks/stdout_color_sinks.h>

namespace lamina::core {

namespace {
std::mutex& registry_mutex() {
  static std::mutex m;
  return m;
}
spdlog::sink_ptr shared_sink() {
  static auto sink = std::make_shared<spdlog::sinks::stderr_color_sink_mt>();
  return sink;
}
spdlog::level::level_enum& current_level() {
  static auto level = spdlog::level::info;
  return level;
}
}  // namespace

std::shared_ptr<spdlog::logger> make_logger(const std::string& name) {
  std::lock_guard<std::mutex> lock(registry_mutex());
  if (auto existing = spdlog::get(name)) return existing;
  auto logger = std::make_shared<spdlog::logger>(name, shared_sink());
  logger->set_level(current_level());
  logger->set_pattern("%H:%M:%S.%e %^%-5l%$ [%n] %v");
  spdlog::register_logger(logger);
  return logger;
}

void set_log_level(const std::string& level) {
  std::lock_guard<std::mutex> lock(registry_mutex());
  current_level() = spdlog::level::from_str(level);
  spdlog::set_level(current_level());
}

}  // namespace lamina::core
