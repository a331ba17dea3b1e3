// One logger per component, all writing to stderr (stdout is for command output: `lamina echo`
// prints JSON lines there, and Fast DDS itself logs to stdout).
#pragma once

#include <memory>
#include <string>

#include <spdlog/spdlog.h>

namespace lamina::core {

std::shared_ptr<spdlog::logger> make_logger(const std::string& name);
// Sets the level of every Lamina logger ("trace", "debug", "info", "warn", "error").
void set_log_level(const std::string& level);

}  // namespace lamina::core
