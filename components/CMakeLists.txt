# Ground floor first (core, imaging), then the components side by side.
add_subdirectory(core)
add_subdirectory(imaging)
add_subdirectory(volume)
add_subdirectory(roi)
add_subdirectory(sampler)
add_subdirectory(registration)
add_subdirectory(ur5_adapter)
add_subdirectory(ndi_adapter)
