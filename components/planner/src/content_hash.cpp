#include "content_hash.hpp"

#include <cstdio>

#include <xxhash.h>

#include "lamina/urscript/urscript.hpp"

namespace lamina::planner {

std::string content_hash_hex(const std::string& text) {
  const XXH128_hash_t h = XXH3_128bits(text.data(), text.size());
  char buf[48];
  std::snprintf(buf, sizeof buf, "%016llx%016llx", static_cast<unsigned long long>(h.high64),
                static_cast<unsigned long long>(h.low64));
  return buf;
}

std::string fixed4(double v) {
  std::string s;
  urscript::append_fixed(s, v, 4);
  return s;
}

}  // namespace lamina::planner
