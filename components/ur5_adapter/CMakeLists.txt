# lamina_ur5_adapter: the UR protocol layers without DDS (comm/ sockets and framing, rt/ the
# 30003 packet, rtde/ RTDE packages and recipes (30004), dashboard/, control/ the
# connection driver and progress tracking). The simulator (sim/, `lamina sim ur5`) reuses them.
add_library(lamina_ur5_adapter STATIC
  src/comm/tcp.cpp
  src/comm/stream_framer.cpp
  src/comm/line_framer.cpp
  src/rt/rt_packet.cpp
  src/rtde/rtde.cpp
  src/dashboard/dashboard_client.cpp
  src/control/ur_driver.cpp
  src/control/rtde_session.cpp
  src/control/progress_tracker.cpp)
add_library(lamina::ur5_adapter ALIAS lamina_ur5_adapter)
target_include_directories(lamina_ur5_adapter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_ur5_adapter PUBLIC Eigen3::Eigen lamina::errors Threads::Threads lamina::urscript PRIVATE lamina::core lamina::warnings)
target_compile_features(lamina_ur5_adapter PUBLIC cxx_std_17)

# The UR5 simulator, on the protocol layers above.
add_subdirectory(sim)

# Glue: the `ur5_adapter` component.
add_library(lamina_ur5_adapter_component STATIC src/ur5_adapter_component.cpp)
add_library(lamina::ur5_adapter_component ALIAS lamina_ur5_adapter_component)
target_link_libraries(lamina_ur5_adapter_component
  PUBLIC lamina::core lamina::idl
  PRIVATE lamina::ur5_adapter nlohmann_json::nlohmann_json spdlog::spdlog lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_ur5_adapter_tests
    tests/rt_layout_test.cpp
    tests/stream_framer_test.cpp
    tests/dashboard_reply_test.cpp
    tests/progress_tracker_test.cpp
    tests/rtde_test.cpp)
  target_link_libraries(lamina_ur5_adapter_tests PRIVATE lamina::ur5_adapter GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_ur5_adapter_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 60)

  # The UR5 simulator against the adapter's protocol layers on ephemeral loopback ports (no
  # DDS), its grinding model and force timing; and the ur5_adapter component over DDS with it.
  add_executable(lamina_ur5_sim_tests
    tests/sim_adapter_test.cpp
    tests/grinding_test.cpp
    tests/sim_force_timing_test.cpp
    tests/rtde_loopback_test.cpp)
  target_link_libraries(lamina_ur5_sim_tests PRIVATE lamina::ur5_adapter lamina::ur5_sim
                        GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_ur5_sim_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS ur5)

  add_executable(lamina_ur5_dds_tests tests/adapter_dds_test.cpp)
  target_link_libraries(lamina_ur5_dds_tests PRIVATE lamina::core_dds lamina::ur5_adapter_component
                        lamina::ur5_sim lamina_test_support GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_ur5_dds_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120
                       LABELS dds)
endif()
