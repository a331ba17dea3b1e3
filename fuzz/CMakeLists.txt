# libFuzzer harnesses for every parser of outside bytes (fuzz/README.md). Configured only with
# -DLAMINA_FUZZ=ON and clang (scripts/fuzz does both, into build-fuzz/): the whole tree is then
# compiled with -fsanitize=fuzzer-no-link,address,undefined so the libraries under test carry
# coverage and sanitizer checks, and each harness links libFuzzer's main.
if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
  message(FATAL_ERROR "LAMINA_FUZZ needs clang (libFuzzer): CXX=clang++ (scripts/fuzz sets it)")
endif()

find_package(ZLIB REQUIRED)
add_custom_target(lamina_fuzzers)

function(lamina_fuzzer name)
  lamina_fuzzer_from(${name} ${name} ${ARGN})
endfunction()

function(lamina_fuzzer_from name source)
  add_executable(${name} harnesses/${source}.cpp)
  target_link_libraries(${name} PRIVATE ${ARGN} lamina::warnings)
  target_link_options(${name} PRIVATE -fsanitize=fuzzer)
  set_target_properties(${name} PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
  add_dependencies(lamina_fuzzers ${name})
endfunction()

lamina_fuzzer(fuzz_ur_rt_packet lamina::ur5_adapter)
lamina_fuzzer(fuzz_rtde lamina::ur5_adapter)
lamina_fuzzer(fuzz_ur_dashboard_reply lamina::ur5_adapter)
lamina_fuzzer(fuzz_urscript lamina::urscript)
lamina_fuzzer(fuzz_ndi_reply lamina::ndi_adapter)
lamina_fuzzer(fuzz_ndi_rom lamina::ndi_adapter)
lamina_fuzzer(fuzz_composition lamina::core)
lamina_fuzzer(fuzz_box_json lamina::imaging)
lamina_fuzzer(fuzz_console_message lamina::console)
lamina_fuzzer(fuzz_plan_json lamina::planner)
lamina_fuzzer(fuzz_volume_header lamina::volume ZLIB::ZLIB)
lamina_fuzzer_from(fuzz_volume_dicom fuzz_volume_header lamina::volume ZLIB::ZLIB)
target_compile_definitions(fuzz_volume_dicom PRIVATE LAMINA_FUZZ_DICOM)

# Writes the seed corpora (fuzz/corpus/<harness>/) from the project's own encoders; a plain
# executable, run by `scripts/fuzz --make-seeds`.
add_executable(lamina_fuzz_seeds make_seeds.cpp)
target_link_libraries(lamina_fuzz_seeds PRIVATE lamina::ur5_adapter lamina::urscript lamina::ndi_adapter lamina::ndi_sim
                      lamina::imaging lamina::planner lamina::volume nlohmann_json::nlohmann_json lamina::warnings)
set_target_properties(lamina_fuzz_seeds PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${CMAKE_BINARY_DIR}/fuzz)
add_dependencies(lamina_fuzzers lamina_fuzz_seeds)
