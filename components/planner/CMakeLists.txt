# planner: layered grinding path (Eq. 10, Algorithm 2), virtual force (Eq. 11-13), velocity
# (Eq. 20), verification, content hash and URScript (METHOD §5-8). No DDS in lamina_planner.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)

add_library(lamina_planner STATIC
  src/surface_grid.cpp
  src/layers.cpp
  src/virtual_force.cpp
  src/velocity.cpp
  src/plan.cpp
  src/plan_files.cpp
  src/plan_parameters.cpp
  src/burr.cpp
  src/robot_tour.cpp
  src/contact_approach.cpp
  src/content_hash.cpp
  src/picture.cpp)
add_library(lamina::planner ALIAS lamina_planner)
target_include_directories(lamina_planner PUBLIC include)
target_include_directories(lamina_planner SYSTEM PRIVATE ${XXHASH_INCLUDE_DIR} ${OpenCV_INCLUDE_DIRS})
# OpenCV is seen only by src/picture.cpp; xxHash only by src/content_hash.cpp.
target_link_libraries(lamina_planner PUBLIC lamina::imaging lamina::core Eigen3::Eigen
  PRIVATE lamina::urscript ${OpenCV_LIBS} ${XXHASH_LIBRARY} nlohmann_json::nlohmann_json Threads::Threads lamina::warnings)

# Glue: the `planner` component (SurfacePairs + Registration + volume in, GrindingPath and
# MotionProgram out).
add_library(lamina_planner_component STATIC src/planner_component.cpp)
add_library(lamina::planner_component ALIAS lamina_planner_component)
target_link_libraries(lamina_planner_component PUBLIC lamina::core PRIVATE lamina::planner lamina::imaging_dds lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_planner_tests
    tests/layers_test.cpp
    tests/velocity_test.cpp
    tests/virtual_force_test.cpp
    tests/verify_test.cpp
    tests/phantom_plan_test.cpp
    tests/burr_test.cpp
    tests/robot_tour_test.cpp)
  target_link_libraries(lamina_planner_tests PRIVATE lamina::planner lamina::urscript GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_planner_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 120)
  add_executable(lamina_planner_component_tests tests/planner_component_test.cpp)
  target_link_libraries(lamina_planner_component_tests PRIVATE lamina::planner_component lamina::planner
                        lamina::imaging_dds lamina::core_dds lamina::urscript GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_planner_component_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS dds)
endif()

if(LAMINA_BUILD_BENCHMARKS)
  add_executable(lamina_planner_bench bench/planner_bench.cpp)
  target_link_libraries(lamina_planner_bench PRIVATE lamina::planner benchmark::benchmark lamina::warnings)
endif()

# The virtual force's shift-and-add field is a plain float loop the compiler vectorises at -O3.
set_source_files_properties(src/virtual_force.cpp PROPERTIES COMPILE_OPTIONS "-O3")
