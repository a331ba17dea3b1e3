# Core: the component base, lifecycle, executor, registry, parameters and composition files
# (lamina_core, no DDS), and the DDS host that binds ports to Fast DDS (lamina_core_dds).
# lamina::errors: errors.hpp alone (header-only), for the libraries below the core that throw
# Lamina's errors without needing the rest of it (urscript, recording, volume, ...).
add_library(lamina_errors INTERFACE)
add_library(lamina::errors ALIAS lamina_errors)
target_include_directories(lamina_errors INTERFACE include)

add_library(lamina_core STATIC
  src/child_process.cpp
  src/component.cpp
  src/composition.cpp
  src/discovery_peers.cpp
  src/executor.cpp
  src/lifecycle.cpp
  src/logging.cpp
  src/parameters.cpp
  src/registry.cpp
  src/security.cpp
  src/tick_lateness.cpp)
add_library(lamina::core ALIAS lamina_core)
target_include_directories(lamina_core PUBLIC include)
target_link_libraries(lamina_core PUBLIC yaml-cpp spdlog::spdlog Threads::Threads PRIVATE lamina::warnings)
set_target_properties(lamina_core PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(lamina_core_dds STATIC src/host.cpp src/security_properties.cpp src/discovery_peers_qos.cpp)
add_library(lamina::core_dds ALIAS lamina_core_dds)
target_link_libraries(lamina_core_dds PUBLIC lamina::core lamina::idl fastrtps fastcdr PRIVATE lamina::warnings)
target_compile_definitions(lamina_core_dds PRIVATE LAMINA_DEFAULT_QOS_FILE="${LAMINA_QOS_DIR}/lamina.xml")

if(LAMINA_BUILD_TESTS)
  # Test support for every floor above (a domain id and a folder per test, child processes,
  # test components that collect samples): here, below the components it serves.
  add_library(lamina_test_support STATIC testing/process.cpp)
  target_include_directories(lamina_test_support PUBLIC testing)
  target_link_libraries(lamina_test_support PUBLIC lamina::core PRIVATE lamina::warnings)

  add_executable(lamina_core_tests
    tests/executor_test.cpp
    tests/lifecycle_test.cpp
    tests/parameters_test.cpp
    tests/registry_test.cpp
    tests/composition_test.cpp
    tests/security_test.cpp
    tests/discovery_peers_test.cpp
    tests/tick_lateness_test.cpp)
  target_link_libraries(lamina_core_tests PRIVATE lamina::core GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_core_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)
endif()
