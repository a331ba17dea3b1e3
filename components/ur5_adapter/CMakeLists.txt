# lamina_ur5_adapter: the UR protocol layers without DDS (comm/ sockets and framing, rt/ the
# 30003 packet, dashboard/, control/ the
# connection driver and progress tracking). The simulator (apps/simulators/ur5) reuses them.
add_library(lamina_ur5_adapter STATIC
  src/comm/tcp.cpp
  src/comm/stream_framer.cpp
  src/comm/line_framer.cpp
  src/rt/rt_packet.cpp
  src/dashboard/dashboard_client.cpp
  src/control/ur_driver.cpp
  src/control/progress_tracker.cpp)
add_library(lamina::ur5_adapter ALIAS lamina_ur5_adapter)
target_include_directories(lamina_ur5_adapter PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_ur5_adapter PUBLIC Eigen3::Eigen Threads::Threads lamina::urscript PRIVATE lamina::core lamina::warnings)
target_compile_features(lamina_ur5_adapter PUBLIC cxx_std_17)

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
    tests/progress_tracker_test.cpp)
  target_link_libraries(lamina_ur5_adapter_tests PRIVATE lamina::ur5_adapter GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_ur5_adapter_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 60)
endif()
