# sampler: light grid (Eq. 1-2) and ray casting to the lamina surfaces (METHOD §3).
add_library(lamina_sampler STATIC
  src/light_grid.cpp
  src/ray_cast.cpp
  src/sampler.cpp)
add_library(lamina::sampler ALIAS lamina_sampler)
target_include_directories(lamina_sampler PUBLIC include)
target_link_libraries(lamina_sampler PUBLIC lamina::imaging PRIVATE nlohmann_json::nlohmann_json Threads::Threads lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_sampler_tests
    tests/light_grid_test.cpp
    tests/ray_cast_test.cpp
    tests/phantom_accuracy_test.cpp)
  target_link_libraries(lamina_sampler_tests PRIVATE lamina::sampler GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_sampler_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120)
endif()
