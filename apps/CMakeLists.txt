# Applications: the `lamina` executable (all compositions and tools) and its tool components.
add_library(lamina_probe STATIC tools/probe/probe.cpp)
add_library(lamina::probe ALIAS lamina_probe)
target_include_directories(lamina_probe PUBLIC tools/probe)
target_link_libraries(lamina_probe PUBLIC lamina::core lamina::idl PRIVATE lamina::warnings)

add_library(lamina_operator_tool STATIC tools/operator/operator_commands.cpp)
target_include_directories(lamina_operator_tool PUBLIC tools/operator)
target_link_libraries(lamina_operator_tool PUBLIC lamina::core PRIVATE lamina::core_dds lamina::imaging_dds nlohmann_json::nlohmann_json lamina::warnings)

find_package(OpenCV REQUIRED COMPONENTS core imgproc imgcodecs)
add_library(lamina_report_tool STATIC tools/report/report.cpp tools/report/margin.cpp)
target_include_directories(lamina_report_tool PUBLIC tools/report)
target_include_directories(lamina_report_tool SYSTEM PRIVATE ${OpenCV_INCLUDE_DIRS})
target_link_libraries(lamina_report_tool PUBLIC lamina::imaging nlohmann_json::nlohmann_json PRIVATE lamina::volume lamina::planner ${OpenCV_LIBS} lamina::warnings)

# The report rebuilt from a flight recording (volume, plan, states from the recorded samples).
add_library(lamina_report_from_recording STATIC tools/report/from_recording.cpp)
target_link_libraries(lamina_report_from_recording PUBLIC lamina_report_tool
                      PRIVATE lamina::recorder lamina::imaging_dds lamina::volume lamina::ur5_sim lamina::idl lamina::warnings)

add_library(lamina_volume_sink STATIC tools/volume_sink/volume_sink.cpp)
target_include_directories(lamina_volume_sink PUBLIC tools/volume_sink)
target_link_libraries(lamina_volume_sink PUBLIC lamina::core PRIVATE lamina::imaging_dds lamina::volume
                      nlohmann_json::nlohmann_json lamina::warnings)

# The benchmarks' support (apps/bench/bench.hpp says what they share): the one raw Fast DDS
# endpoint of their baselines.
add_library(lamina_bench_support STATIC bench/raw_endpoint.cpp)
target_include_directories(lamina_bench_support PUBLIC bench)
target_link_libraries(lamina_bench_support PUBLIC lamina::core lamina::idl fastrtps fastcdr
                      PRIVATE lamina::warnings)

# `lamina`: one file per verb in lamina/ (its CLI binding), the benchmarks in bench/.
add_executable(lamina
  lamina/main.cpp
  lamina/run.cpp
  lamina/components.cpp
  lamina/discovery.cpp
  lamina/topics.cpp
  lamina/echo.cpp
  lamina/record.cpp
  lamina/replay.cpp
  lamina/info.cpp
  lamina/phantom.cpp
  lamina/roi.cpp
  lamina/sample.cpp
  lamina/plan.cpp
  lamina/pipeline.cpp
  lamina/operator.cpp
  lamina/report.cpp
  lamina/register.cpp
  lamina/sim_ur5.cpp
  lamina/sim_ndi.cpp
  lamina/bench.cpp
  lamina/register_all.cpp
  bench/volume_transfer.cpp
  bench/ur5.cpp
  bench/ndi.cpp
  bench/stop_latency.cpp
  bench/grinding_sweep.cpp
  bench/recorder.cpp
  bench/security.cpp
  bench/console.cpp)
target_link_libraries(lamina PRIVATE lamina::core_dds lamina::imaging_dds lamina::probe lamina_operator_tool lamina_report_tool lamina_volume_sink lamina::volume_component
                      lamina::volume lamina::sampler lamina::sampler_component lamina::registration lamina::registration_component
                      lamina::roi_component lamina::roi lamina::planner lamina::planner_component CLI11::CLI11 lamina::warnings)
target_link_libraries(lamina PRIVATE lamina::ur5_adapter_component lamina::ur5_sim lamina::ur5_adapter
                      nlohmann_json::nlohmann_json)
target_link_libraries(lamina PRIVATE lamina::ndi_adapter_component lamina::ndi_sim)
target_link_libraries(lamina PRIVATE lamina::safety_monitor_component lamina::console_component)
target_link_libraries(lamina PRIVATE lamina::recorder lamina_report_from_recording)
target_link_libraries(lamina PRIVATE lamina_bench_support)
target_include_directories(lamina PRIVATE lamina bench)
target_compile_definitions(lamina PRIVATE LAMINA_SOURCE_DIR="${LAMINA_SOURCE_DIR}")
set_target_properties(lamina PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/bin)
