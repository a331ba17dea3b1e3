# lamina_safety_monitor: the rule engine (plain C++/Eigen, no DDS), unit-tested alone.
add_library(lamina_safety_monitor STATIC src/rules.cpp src/program_check.cpp src/derived_floor.cpp)
add_library(lamina::safety_monitor ALIAS lamina_safety_monitor)
target_include_directories(lamina_safety_monitor PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_safety_monitor PUBLIC Eigen3::Eigen lamina::errors PRIVATE lamina::urscript lamina::warnings)
target_compile_features(lamina_safety_monitor PUBLIC cxx_std_17)

# Glue: the `safety_monitor` component (DDS samples -> rules -> StopCommand / SafetyEvent).
add_library(lamina_safety_monitor_component STATIC src/safety_monitor_component.cpp src/dashboard_stop.cpp)
add_library(lamina::safety_monitor_component ALIAS lamina_safety_monitor_component)
target_include_directories(lamina_safety_monitor_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_safety_monitor_component
  PUBLIC lamina::core lamina::idl
  PRIVATE lamina::safety_monitor spdlog::spdlog Threads::Threads lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_safety_monitor_tests tests/rules_test.cpp)
  target_link_libraries(lamina_safety_monitor_tests PRIVATE lamina::safety_monitor lamina::urscript GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_safety_monitor_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 60)
endif()
