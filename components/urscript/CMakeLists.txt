# lamina_urscript (ground floor, no DDS): URScript text from grinding waypoints and a parser of
# the subset the project sends. The planner writes programs with it, the UR5 adapter follows
# their progress and the UR5 simulator executes them, so it lives below all three.
add_library(lamina_urscript STATIC src/urscript.cpp src/script_stream.cpp)
add_library(lamina::urscript ALIAS lamina_urscript)
target_include_directories(lamina_urscript PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
target_link_libraries(lamina_urscript PUBLIC Eigen3::Eigen lamina::errors PRIVATE lamina::warnings)
target_compile_features(lamina_urscript PUBLIC cxx_std_17)

if(LAMINA_BUILD_TESTS)
  add_executable(lamina_urscript_tests tests/urscript_test.cpp tests/script_stream_test.cpp)
  target_link_libraries(lamina_urscript_tests PRIVATE lamina::urscript GTest::gtest_main lamina::warnings)
  gtest_discover_tests(lamina_urscript_tests DISCOVERY_TIMEOUT 30 PROPERTIES LABELS unit TIMEOUT 60)
endif()
