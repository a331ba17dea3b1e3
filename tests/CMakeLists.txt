# Cross-component tests: real Fast DDS on loopback, real processes, each isolated by domain id
# and topic names so that `ctest -j2` can run them side by side.
add_library(lamina_test_support STATIC support/process.cpp)
target_include_directories(lamina_test_support PUBLIC support)
target_link_libraries(lamina_test_support PUBLIC lamina::core PRIVATE lamina::warnings)

add_executable(lamina_dds_tests
  dds/qos_profiles_test.cpp
  dds/deployment_test.cpp
  dds/tools_test.cpp
  dds/volume_transfer_test.cpp
  dds/main.cpp)
target_link_libraries(lamina_dds_tests PRIVATE lamina::core_dds lamina::probe lamina::volume lamina_test_support
                      GTest::gtest lamina::warnings)
target_compile_definitions(lamina_dds_tests PRIVATE
  LAMINA_EXE="$<TARGET_FILE:lamina>"
  LAMINA_SOURCE_DIR="${LAMINA_SOURCE_DIR}")
add_dependencies(lamina_dds_tests lamina)
gtest_discover_tests(lamina_dds_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS dds)

# Several "PCs" on this machine: network namespaces joined by veth links (root; skipped otherwise).
add_executable(lamina_multihost_tests
  multihost/netns.cpp
  multihost/volume_across_hosts_test.cpp)
target_include_directories(lamina_multihost_tests PRIVATE multihost)
target_link_libraries(lamina_multihost_tests PRIVATE lamina::imaging lamina_test_support GTest::gtest_main
                      nlohmann_json::nlohmann_json lamina::warnings)
target_compile_definitions(lamina_multihost_tests PRIVATE
  LAMINA_EXE="$<TARGET_FILE:lamina>"
  LAMINA_SOURCE_DIR="${LAMINA_SOURCE_DIR}")
add_dependencies(lamina_multihost_tests lamina)
gtest_discover_tests(lamina_multihost_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 180 LABELS multihost)

# NDI adapter against the NDI simulator (in process and as `lamina sim ndi` child processes),
# and the ndi_adapter component over DDS.
add_executable(lamina_ndi_integration_tests
  ndi/ndi_tracking_test.cpp
  ndi/ndi_component_test.cpp)
target_link_libraries(lamina_ndi_integration_tests PRIVATE lamina::ndi_adapter lamina::ndi_adapter_component
                      lamina::ndi_sim lamina::registration lamina::core_dds lamina_test_support
                      GTest::gtest_main lamina::warnings)
target_compile_definitions(lamina_ndi_integration_tests PRIVATE LAMINA_EXE="$<TARGET_FILE:lamina>")
add_dependencies(lamina_ndi_integration_tests lamina)
gtest_discover_tests(lamina_ndi_integration_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS ndi)
