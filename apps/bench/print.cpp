#include <cstdarg>
#include <cstdio>
#include <vector>

#include "bench.hpp"

namespace lamina::bench {

void print(std::ostream& out, const char* format, ...) {
  va_list args;
  va_start(args, format);
  va_list again;
  va_copy(again, args);
  const int n = std::vsnprintf(nullptr, 0, format, args);
  va_end(args);
  if (n > 0) {
    std::vector<char> text(static_cast<std::size_t>(n) + 1);
    std::vsnprintf(text.data(), text.size(), format, again);
    out.write(text.data(), n);
  }
  va_end(again);
}

}  // namespace lamina::bench
