# lamina_volume: loading/saving CT volumes (ITK, confined to src/itk_io.cpp), the analytic
# lumbar phantom with its ground truth, and the `info` / `phantom` commands. No DDS: the
# VolumeInfo/VolumeChunk ports are added by the glue layer.
# Debian's ITKConfig loads every enabled ITK module, including ITKHDF5, whose FindHDF5 probes
# with a C compiler; the project itself is C++ only.
enable_language(C)
find_package(ITK 5.2 REQUIRED COMPONENTS
  ITKCommon ITKIOImageBase ITKIONRRD ITKIONIFTI ITKIOMeta ITKIOGDCM ITKGDCM)
# zlib: checking .nii.gz files for truncation, which ITK's NIfTI reader does not notice.
find_package(ZLIB REQUIRED)

# lamina_volume_headers: the checks of volume headers before ITK reads them (no ITK; zlib),
# so that fuzz harnesses and tests can link them alone.
add_library(lamina_volume_headers STATIC src/header_checks.cpp)
target_include_directories(lamina_volume_headers PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include
                           PRIVATE ${CMAKE_CURRENT_SOURCE_DIR}/src)
target_link_libraries(lamina_volume_headers PUBLIC lamina::imaging lamina::errors
                      PRIVATE ZLIB::ZLIB lamina::warnings)
set_target_properties(lamina_volume_headers PROPERTIES POSITION_INDEPENDENT_CODE ON)

add_library(lamina_volume STATIC
  src/itk_io.cpp
  src/dicom_lengths.cpp
  src/volume_io.cpp
  src/phantom_files.cpp
  src/commands.cpp)
add_library(lamina::volume ALIAS lamina_volume)
target_include_directories(lamina_volume PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# ITK stays private: no public header includes it, so dependants do not pay its compile time.
target_include_directories(lamina_volume SYSTEM PRIVATE ${ITK_INCLUDE_DIRS})
target_link_libraries(lamina_volume
  PUBLIC lamina::imaging lamina::errors
  PRIVATE lamina_volume_headers ${ITK_LIBRARIES} ZLIB::ZLIB nlohmann_json::nlohmann_json Threads::Threads lamina::warnings)
target_compile_features(lamina_volume PUBLIC cxx_std_17)
set_target_properties(lamina_volume PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Glue: the `volume` component (ports lamina/volume/info and lamina/volume/chunks).
add_library(lamina_volume_component STATIC src/volume_component.cpp)
add_library(lamina::volume_component ALIAS lamina_volume_component)
target_link_libraries(lamina_volume_component
  PUBLIC lamina::core
  PRIVATE lamina::volume lamina::imaging_dds nlohmann_json::nlohmann_json lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_volume_tests
    tests/volume_io_test.cpp
    tests/phantom_test.cpp
    tests/commands_test.cpp
    tests/real_ct_test.cpp)
  target_link_libraries(lamina_volume_tests PRIVATE lamina::volume GTest::gtest_main
                        nlohmann_json::nlohmann_json lamina::warnings)
  target_compile_definitions(lamina_volume_tests PRIVATE
    LAMINA_SOURCE_DIR="${LAMINA_SOURCE_DIR}")
  # Generous timeout: the DICOM and real-CT cases do real file I/O on a shared machine.
  gtest_discover_tests(lamina_volume_tests PROPERTIES LABELS unit TIMEOUT 300 DISCOVERY_TIMEOUT 60)
endif()

if(LAMINA_BUILD_BENCHMARKS)
  add_executable(lamina_volume_bench bench/volume_io_bench.cpp)
  target_link_libraries(lamina_volume_bench PRIVATE lamina::volume benchmark::benchmark
                        lamina::warnings)
endif()

# The fuzz build compiles with clang; see cmake/itk_clang_compat.h.
if(CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  set_source_files_properties(src/itk_io.cpp PROPERTIES
    COMPILE_OPTIONS "-Wno-builtin-macro-redefined;-include;${LAMINA_SOURCE_DIR}/cmake/itk_clang_compat.h")
endif()
