# Ground floor first (core, imaging), then the components side by side.
add_subdirectory(core)
