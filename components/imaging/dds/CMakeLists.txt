# Glue shared by every imaging component: volumes to and from VolumeInfo/VolumeChunk.
add_library(lamina_imaging_dds STATIC src/volume_transport.cpp src/box_transport.cpp)
add_library(lamina::imaging_dds ALIAS lamina_imaging_dds)
target_include_directories(lamina_imaging_dds PUBLIC include)
target_link_libraries(lamina_imaging_dds PUBLIC lamina::imaging lamina::idl PRIVATE lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_imaging_dds_tests tests/volume_transport_test.cpp)
  target_link_libraries(lamina_imaging_dds_tests PRIVATE lamina::imaging_dds GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_imaging_dds_tests DISCOVERY_TIMEOUT 30)
endif()
