# Target-scoped warnings (no global flag edits). -Wshadow=local is GCC's alone (clang: the fuzz build).
add_library(lamina_warnings INTERFACE)
target_compile_options(lamina_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU>:-Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor>
  $<$<CXX_COMPILER_ID:Clang>:-Wall -Wextra -Wpedantic -Wnon-virtual-dtor>)
add_library(lamina::warnings ALIAS lamina_warnings)
