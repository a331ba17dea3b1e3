# Applications: the `lamina` executable (all compositions and tools) and its tool components.
add_library(lamina_probe STATIC tools/probe/probe.cpp)
add_library(lamina::probe ALIAS lamina_probe)
target_include_directories(lamina_probe PUBLIC tools/probe)
target_link_libraries(lamina_probe PUBLIC lamina::core lamina::idl PRIVATE lamina::warnings)

add_executable(lamina
  lamina/main.cpp
  lamina/cmd_run.cpp
  lamina/cmd_discovery.cpp
  lamina/register_all.cpp)
target_link_libraries(lamina PRIVATE lamina::core_dds lamina::probe CLI11::CLI11 lamina::warnings)
set_target_properties(lamina PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
