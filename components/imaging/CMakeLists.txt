# lamina_imaging: the in-memory volume, window and bounding box shared by every imaging
# component. Eigen and nlohmann-json only: no ITK, no DDS (ARCHITECTURE.md, ground floor).
add_library(lamina_imaging STATIC
  src/volume.cpp
  src/window.cpp
  src/bounding_box.cpp
  src/phantom.cpp)
add_library(lamina::imaging ALIAS lamina_imaging)
target_include_directories(lamina_imaging PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
# xxHash (Debian libxxhash-dev) for the volume checksum.
find_path(XXHASH_INCLUDE_DIR xxhash.h REQUIRED)
find_library(XXHASH_LIBRARY xxhash REQUIRED)
target_include_directories(lamina_imaging SYSTEM PRIVATE ${XXHASH_INCLUDE_DIR})
target_link_libraries(lamina_imaging
  PUBLIC Eigen3::Eigen lamina::errors
  PRIVATE nlohmann_json::nlohmann_json ${XXHASH_LIBRARY} Threads::Threads lamina::warnings)
target_compile_features(lamina_imaging PUBLIC cxx_std_17)
set_target_properties(lamina_imaging PROPERTIES POSITION_INDEPENDENT_CODE ON)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_imaging_tests
    tests/volume_test.cpp
    tests/window_test.cpp
    tests/bounding_box_test.cpp)
  target_link_libraries(lamina_imaging_tests PRIVATE lamina::imaging GTest::gtest_main
                        lamina::warnings)
  gtest_discover_tests(lamina_imaging_tests PROPERTIES LABELS unit)
endif()

# Glue: volumes to and from VolumeInfo/VolumeChunk (knows the IDL types; not the algorithms).
add_subdirectory(dds)
