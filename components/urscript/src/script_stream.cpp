#include "lamina/urscript/script_stream.hpp"

#include <cctype>

namespace lamina::urscript {

namespace {
bool blank(std::string_view s) {
  for (char c : s) {
    if (!std::isspace(static_cast<unsigned char>(c))) return false;
  }
  return true;
}

// "end" alone on its line, surrounding blanks allowed (as the controller reads it).
bool is_end_line(std::string_view line) {
  if (line.substr(0, 3) != "end") return false;
  return blank(line.substr(3));
}
}  // namespace

bool ScriptStreamReader::append(std::string_view bytes, std::vector<std::string>& out) {
  pending_.append(bytes.data(), bytes.size());
  std::size_t start = 0;
  for (std::size_t nl; (nl = pending_.find('\n', start)) != std::string::npos; start = nl + 1) {
    std::string_view line(pending_.data() + start, nl - start);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    if (collecting_def_) {
      def_text_.append(line).push_back('\n');
      if (is_end_line(line)) {
        collecting_def_ = false;
        out.push_back(std::move(def_text_));
        def_text_.clear();
      }
      continue;
    }
    if (line.substr(0, 4) == "def ") {
      collecting_def_ = true;
      def_text_.assign(line).push_back('\n');
      continue;
    }
    if (blank(line)) continue;
    out.emplace_back(line).push_back('\n');
  }
  pending_.erase(0, start);
  if (pending_.size() > kMaxLineBytes || def_text_.size() > kMaxProgramBytes) {
    pending_.clear();
    def_text_.clear();
    collecting_def_ = false;
    return false;
  }
  return true;
}

}  // namespace lamina::urscript
