# Ground floor first (core, imaging), then the components side by side.
add_subdirectory(core)
add_subdirectory(imaging)
add_subdirectory(urscript)
add_subdirectory(volume)
add_subdirectory(roi)
add_subdirectory(sampler)
add_subdirectory(registration)
add_subdirectory(planner)
add_subdirectory(ur5_adapter)
add_subdirectory(ndi_adapter)
add_subdirectory(safety_monitor)
add_subdirectory(recorder)
add_subdirectory(console)

# Every algorithm unit test (no DDS, no child processes): label `unit`. The sanitizer build
# (scripts/sanitize) builds exactly these.
if(LAMINA_BUILD_TESTS)
  add_custom_target(lamina_unit_tests)
  add_dependencies(lamina_unit_tests
    lamina_core_tests
    lamina_imaging_tests
    lamina_urscript_tests
    lamina_recording_tests
    lamina_ur5_adapter_tests
    lamina_safety_monitor_tests
    lamina_ndi_adapter_tests
    lamina_volume_tests
    lamina_sampler_tests
    lamina_roi_tests
    lamina_planner_tests
    lamina_registration_tests
  )
endif()
