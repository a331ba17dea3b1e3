cmake_minimum_required(VERSION 3.25)
project(lamina VERSION 0.1.0 LANGUAGES CXX)

# Lamina: robotics middleware for robot-assisted decompressive laminectomy.
# Layout (ARCHITECTURE.md): idl/ types, components/ (core and imaging at the ground floor,
# the components side by side), apps/ (compositions and the `lamina` executable), tests/
# (cross-component tests), qos/ (XML QoS profiles).

set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE RelWithDebInfo CACHE STRING "Build type" FORCE)
endif()

option(LAMINA_BUILD_TESTS "Build the tests" ON)
option(LAMINA_BUILD_BENCHMARKS "Build the benchmarks" ON)
option(LAMINA_FUZZ "Build the libFuzzer harnesses (clang; scripts/fuzz)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/LaminaWarnings.cmake)

find_package(fastcdr REQUIRED)
find_package(fastrtps 2.9 REQUIRED)
find_package(Eigen3 3.3 REQUIRED NO_MODULE)
find_package(yaml-cpp REQUIRED)
find_package(nlohmann_json 3 REQUIRED)
find_package(spdlog REQUIRED)
find_package(CLI11 REQUIRED)
find_package(Threads REQUIRED)
find_package(Python3 REQUIRED COMPONENTS Interpreter)

if(LAMINA_BUILD_TESTS)
  enable_testing()
  find_package(GTest REQUIRED)
  include(GoogleTest)
endif()
if(LAMINA_BUILD_BENCHMARKS)
  find_package(benchmark REQUIRED)
endif()

# Where the shipped QoS profiles live; binaries find them here unless told otherwise.
set(LAMINA_QOS_DIR ${CMAKE_CURRENT_SOURCE_DIR}/qos)
set(LAMINA_SOURCE_DIR ${CMAKE_CURRENT_SOURCE_DIR})

add_subdirectory(idl)
add_subdirectory(components)
add_subdirectory(apps)
if(LAMINA_BUILD_TESTS)
  add_subdirectory(tests)
endif()
if(LAMINA_FUZZ)
  add_subdirectory(fuzz)
endif()
