# lamina_console: the surgeon's console web server (Boost.Beast HTTP + WebSocket, header-only,
# Debian's libboost-dev), the browser message mapping and the slices. No DDS here.
# lamina_console_component: the DDS glue, component type `console`.
find_package(Boost 1.74 REQUIRED)

add_library(lamina_console STATIC
  src/web_server.cpp
  src/messages.cpp
  src/slices.cpp)
add_library(lamina::console ALIAS lamina_console)
target_include_directories(lamina_console PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_console
  PUBLIC lamina::imaging nlohmann_json::nlohmann_json Threads::Threads
  PRIVATE Boost::headers lamina::warnings)
target_compile_features(lamina_console PUBLIC cxx_std_17)
set_target_properties(lamina_console PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Glue: the `console` component (ports in include/lamina/console/console_component.hpp).
add_library(lamina_console_component STATIC src/console_component.cpp)
add_library(lamina::console_component ALIAS lamina_console_component)
target_include_directories(lamina_console_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_console_component
  PUBLIC lamina::core
  PRIVATE lamina::console lamina::imaging_dds nlohmann_json::nlohmann_json lamina::warnings)
# Where the page and node_modules (three.js) are, unless the `web_root` parameter says otherwise.
target_compile_definitions(lamina_console_component PRIVATE
  LAMINA_CONSOLE_WEB_DIR="${CMAKE_CURRENT_SOURCE_DIR}/web")

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_console_tests
    tests/web_server_test.cpp
    tests/messages_test.cpp
    tests/slices_test.cpp)
  target_link_libraries(lamina_console_tests PRIVATE lamina::console Boost::headers GTest::gtest_main
                        nlohmann_json::nlohmann_json lamina::warnings)
  gtest_discover_tests(lamina_console_tests TEST_PREFIX console. PROPERTIES TIMEOUT 60 DISCOVERY_TIMEOUT 30)
endif()

if(LAMINA_BUILD_TESTS)
  # The glue over real Fast DDS on loopback and a real WebSocket client on 127.0.0.1.
  add_executable(lamina_console_component_tests tests/console_component_test.cpp)
  target_link_libraries(lamina_console_component_tests PRIVATE lamina::console_component lamina::console lamina::core_dds
                        lamina::idl lamina_test_support Boost::headers GTest::gtest_main nlohmann_json::nlohmann_json
                        lamina::warnings)
  gtest_discover_tests(lamina_console_component_tests TEST_PREFIX console. PROPERTIES TIMEOUT 120 LABELS dds
                       DISCOVERY_TIMEOUT 30)
endif()
