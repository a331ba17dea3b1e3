# lamina_registration: tool/pivot calibration, automatic fiducials, paired-point registration,
# quality (FRE/TRE) and the `lamina register` command. Eigen (+ PCL inside src/icp_pcl.cpp
# only); no DDS. The glue component (ports) is lamina_registration_component.
# PCL found by hand: Debian's PCLConfig drags in all of VTK (and VTK::mpi, which needs MPI),
# although ICP needs only these four libraries and the headers.
find_path(PCL_INCLUDE_DIR pcl/registration/icp.h PATH_SUFFIXES pcl-1.13 pcl-1.12 pcl-1.11 pcl-1.10 REQUIRED)
foreach(pcl_lib common registration search kdtree)
  find_library(PCL_${pcl_lib}_LIBRARY pcl_${pcl_lib} REQUIRED)
  list(APPEND LAMINA_PCL_LIBRARIES ${PCL_${pcl_lib}_LIBRARY})
endforeach()

add_library(lamina_registration STATIC
  src/rigid.cpp
  src/quality.cpp
  src/pivot.cpp
  src/live_pivot.cpp
  src/touch_registration.cpp
  src/offset_correction.cpp
  src/fiducials.cpp
  src/chain.cpp
  src/error_budget.cpp
  src/base_marker.cpp
  src/icp_pcl.cpp
  src/command.cpp)
add_library(lamina::registration ALIAS lamina_registration)
target_include_directories(lamina_registration PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_registration
  PUBLIC lamina::imaging Eigen3::Eigen lamina::errors
  PRIVATE nlohmann_json::nlohmann_json lamina::warnings)
# PCL is private and only icp_pcl.cpp sees its headers (they are heavy).
# -isystem: PCL headers are not warning-clean under -Wpedantic.
set_source_files_properties(src/icp_pcl.cpp PROPERTIES COMPILE_OPTIONS "-isystem;${PCL_INCLUDE_DIR}")
target_link_libraries(lamina_registration PRIVATE ${LAMINA_PCL_LIBRARIES})
target_compile_features(lamina_registration PUBLIC cxx_std_17)
set_target_properties(lamina_registration PROPERTIES POSITION_INDEPENDENT_CODE ON)

# Glue: the `registration` component (volume + tracker poses in, FiducialSet + Registration out).
add_library(lamina_registration_component STATIC src/registration_component.cpp)
add_library(lamina::registration_component ALIAS lamina_registration_component)
target_include_directories(lamina_registration_component PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_registration_component PUBLIC lamina::core
                      PRIVATE lamina::registration lamina::imaging_dds lamina::warnings)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_registration_component_tests tests/registration_component_test.cpp
    tests/tool_calibration_component_test.cpp
    tests/robot_registration_component_test.cpp)
  target_link_libraries(lamina_registration_component_tests PRIVATE lamina::registration_component
                        lamina::registration lamina::imaging_dds lamina::core_dds GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_registration_component_tests DISCOVERY_TIMEOUT 30 PROPERTIES TIMEOUT 120 LABELS dds)
  add_executable(lamina_registration_tests
    tests/rigid_test.cpp
    tests/pivot_test.cpp
    tests/live_pivot_test.cpp
    tests/error_budget_test.cpp
    tests/base_marker_test.cpp
    tests/touch_registration_test.cpp
    tests/offset_correction_test.cpp
    tests/fiducials_test.cpp
    tests/monte_carlo_test.cpp
    tests/command_test.cpp
    tests/simulation_test.cpp)
  target_link_libraries(lamina_registration_tests PRIVATE lamina::registration GTest::gtest_main
                        nlohmann_json::nlohmann_json lamina::warnings)
  target_compile_definitions(lamina_registration_tests PRIVATE
    LAMINA_REGISTRATION_EXAMPLES="${CMAKE_CURRENT_SOURCE_DIR}/examples")
  gtest_discover_tests(lamina_registration_tests PROPERTIES LABELS unit TIMEOUT 300 DISCOVERY_TIMEOUT 60)
endif()
