# lamina_recording: the recording file (SQLite; no DDS), unit-tested alone.
find_package(PkgConfig REQUIRED)
pkg_check_modules(SQLITE3 REQUIRED IMPORTED_TARGET sqlite3)
add_library(lamina_recording STATIC src/recording.cpp)
add_library(lamina::recording ALIAS lamina_recording)
target_include_directories(lamina_recording PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_recording PUBLIC lamina::errors PRIVATE PkgConfig::SQLITE3 lamina::warnings)
target_compile_features(lamina_recording PUBLIC cxx_std_17)

# Glue: recording from DDS, replay onto DDS, and the deterministic re-run of components.
add_library(lamina_recorder STATIC src/dds_recorder.cpp src/dds_replay.cpp src/offline_replay.cpp src/decode.cpp)
add_library(lamina::recorder ALIAS lamina_recorder)
target_include_directories(lamina_recorder PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_recorder PUBLIC lamina::recording lamina::core nlohmann_json::nlohmann_json PRIVATE lamina::core_dds lamina::idl lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_recording_tests tests/recording_test.cpp)
  target_link_libraries(lamina_recording_tests PRIVATE lamina::recording GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_recording_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 60)
endif()
