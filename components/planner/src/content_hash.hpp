// The planner's content hashes (plans, tours, approaches): XXH3-128 of a canonical text, and the
// fixed-point numbers those texts are written in. Private to the planner library.
#pragma once

#include <string>

namespace lamina::planner {

// 32 lowercase hex digits of XXH3-128(text), high half first; callers prefix "xxh3_128:".
std::string content_hash_hex(const std::string& text);
// v with 4 decimals, the same bytes for the same value (urscript::append_fixed).
std::string fixed4(double v);

}  // namespace lamina::planner
