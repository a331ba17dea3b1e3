# lamina_ndi_adapter: the NDI Combined API (CRC, framing, TX/BX, ROM images, start-up
# sequence, serial/TCP transports, reconnecting session). No DDS. The glue component
# (ports lamina/tracker/tool_pose and lamina/tracker/frame) is lamina_ndi_adapter_component.
add_library(lamina_ndi_adapter STATIC
  src/protocol.cpp
  src/rom.cpp
  src/transport.cpp
  src/client.cpp)
add_library(lamina::ndi_adapter ALIAS lamina_ndi_adapter)
target_include_directories(lamina_ndi_adapter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_ndi_adapter PUBLIC lamina::core Threads::Threads PRIVATE lamina::warnings)
target_compile_features(lamina_ndi_adapter PUBLIC cxx_std_17)

# The NDI simulator, on the protocol layer above.
add_subdirectory(sim)

add_library(lamina_ndi_adapter_component STATIC src/ndi_component.cpp)
add_library(lamina::ndi_adapter_component ALIAS lamina_ndi_adapter_component)
target_include_directories(lamina_ndi_adapter_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_ndi_adapter_component
  PUBLIC lamina::core
  PRIVATE lamina::ndi_adapter lamina::idl Eigen3::Eigen lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_ndi_adapter_tests
    tests/protocol_test.cpp
    tests/rom_test.cpp)
  target_link_libraries(lamina_ndi_adapter_tests PRIVATE lamina::ndi_adapter GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_ndi_adapter_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit)

  # The ndi_adapter component over DDS against the NDI simulator.
  add_executable(lamina_ndi_component_tests tests/ndi_component_test.cpp)
  target_link_libraries(lamina_ndi_component_tests PRIVATE lamina::ndi_adapter_component
                        lamina::ndi_sim lamina::core_dds lamina::idl lamina_test_support
                        GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_ndi_component_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120
                       LABELS ndi)
endif()
