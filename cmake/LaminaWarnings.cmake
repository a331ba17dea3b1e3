# Target-scoped warnings (no global flag edits).
add_library(lamina_warnings INTERFACE)
target_compile_options(lamina_warnings INTERFACE
  $<$<CXX_COMPILER_ID:GNU,Clang>:-Wall -Wextra -Wpedantic -Wshadow=local -Wnon-virtual-dtor>)
add_library(lamina::warnings ALIAS lamina_warnings)
