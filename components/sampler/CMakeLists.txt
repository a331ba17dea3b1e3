# sampler: light grid (Eq. 1-2) and ray casting to the lamina surfaces (METHOD §3).
add_library(lamina_sampler STATIC
  src/light_grid.cpp
  src/ray_cast.cpp
  src/sampler.cpp
  src/picture.cpp)
# OpenCV draws the picture; only src/picture.cpp includes it.
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(lamina::sampler ALIAS lamina_sampler)
target_include_directories(lamina_sampler PUBLIC include)
target_link_libraries(lamina_sampler PUBLIC lamina::imaging PRIVATE ${OpenCV_LIBS} nlohmann_json::nlohmann_json Threads::Threads lamina::warnings)
target_include_directories(lamina_sampler SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})

# Glue: the `sampler` component (BoundingBox + filtered ROI in, SurfacePairs out).
add_library(lamina_sampler_component STATIC src/sampler_component.cpp)
add_library(lamina::sampler_component ALIAS lamina_sampler_component)
target_link_libraries(lamina_sampler_component PUBLIC lamina::core PRIVATE lamina::sampler lamina::imaging_dds lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_sampler_component_tests tests/sampler_component_test.cpp)
  target_link_libraries(lamina_sampler_component_tests PRIVATE lamina::sampler_component lamina::sampler
                        lamina::imaging_dds lamina::core_dds GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_sampler_component_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS dds)
  add_executable(lamina_sampler_tests
    tests/light_grid_test.cpp
    tests/ray_cast_test.cpp
    tests/phantom_accuracy_test.cpp)
  target_link_libraries(lamina_sampler_tests PRIVATE lamina::sampler GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_sampler_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 120)
endif()

if(LAMINA_BUILD_BENCHMARKS)
  add_executable(lamina_sampler_bench bench/sampler_bench.cpp)
  target_link_libraries(lamina_sampler_bench PRIVATE lamina::sampler benchmark::benchmark lamina::warnings)
endif()
