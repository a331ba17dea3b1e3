# lamina_roi: Algorithm 1 (crop to the box, fill, 3x3x3 median, isosurface) with no DDS.
# VTK (flying edges, mesh writers) is confined to src/vtk_surface.cpp; ITK appears only in the
# tests' and benchmark's reference (tests/support/itk_median.cpp), not in the library.
find_package(VTK 9.1 REQUIRED COMPONENTS CommonCore CommonDataModel FiltersCore IOGeometry IOPLY IOXML)

add_library(lamina_roi STATIC
  src/crop_fill.cpp
  src/median.cpp
  src/mesh.cpp
  src/roi.cpp
  src/vtk_surface.cpp
  src/commands.cpp)
add_library(lamina::roi ALIAS lamina_roi)
target_include_directories(lamina_roi PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_roi
  PUBLIC lamina::imaging
  PRIVATE VTK::CommonCore VTK::CommonDataModel VTK::FiltersCore VTK::IOGeometry VTK::IOPLY VTK::IOXML
          nlohmann_json::nlohmann_json Threads::Threads lamina::warnings)
target_compile_features(lamina_roi PUBLIC cxx_std_17)
set_target_properties(lamina_roi PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Glue: the `roi` component (ports in include/lamina/roi/roi_component.hpp).
add_library(lamina_roi_component STATIC src/roi_component.cpp src/sample_conversions.cpp)
add_library(lamina::roi_component ALIAS lamina_roi_component)
target_link_libraries(lamina_roi_component
  PUBLIC lamina::core
  PRIVATE lamina::roi lamina::imaging_dds lamina::warnings)

if(LAMINA_BUILD_TESTS OR LAMINA_BUILD_BENCHMARKS)
  # Debian's ITKConfig loads every enabled module, including ITKHDF5, whose FindHDF5 probes
  # with a C compiler.
  enable_language(C)
  find_package(ITK 5.2 REQUIRED COMPONENTS ITKCommon ITKSmoothing)
  add_library(lamina_roi_itk_reference STATIC tests/support/itk_median.cpp)
  target_include_directories(lamina_roi_itk_reference PUBLIC tests/support)
  target_include_directories(lamina_roi_itk_reference SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
  target_link_libraries(lamina_roi_itk_reference PUBLIC lamina::imaging PRIVATE ${ITK_LIBRARIES} lamina::warnings)
endif()

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_roi_tests
    tests/median_test.cpp
    tests/crop_fill_test.cpp
    tests/roi_phantom_test.cpp
    tests/mesh_io_test.cpp
    tests/commands_test.cpp)
  target_link_libraries(lamina_roi_tests PRIVATE lamina::roi lamina_roi_itk_reference GTest::gtest_main
                        nlohmann_json::nlohmann_json lamina::warnings)
  target_include_directories(lamina_roi_tests PRIVATE src)  # the generated network, for its own test
  gtest_discover_tests(lamina_roi_tests PROPERTIES LABELS unit TIMEOUT 300 DISCOVERY_TIMEOUT 60)

  add_executable(lamina_roi_component_tests tests/roi_component_test.cpp)
  target_link_libraries(lamina_roi_component_tests PRIVATE lamina::roi_component lamina::roi lamina::core_dds
                        lamina::imaging_dds lamina_test_support GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_roi_component_tests PROPERTIES TIMEOUT 120 LABELS dds DISCOVERY_TIMEOUT 30)
endif()

if(LAMINA_BUILD_BENCHMARKS)
  add_executable(lamina_roi_bench bench/roi_bench.cpp)
  target_link_libraries(lamina_roi_bench PRIVATE lamina::roi lamina_roi_itk_reference benchmark::benchmark
                        lamina::warnings)
endif()
