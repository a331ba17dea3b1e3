// Pictures of a plan (OpenCV, PNG): the speed and the virtual force along the path, and the
// layers drawn on two sections through the volume (along a pass and across the passes).
#pragma once

#include <string>

#include "lamina/imaging/volume.hpp"
#include "lamina/imaging/window.hpp"
#include "lamina/planner/plan.hpp"

namespace lamina::planner {

// Speed (mm/s) and F_v over the path length, layer switches marked. Throws std::runtime_error
// when the file cannot be written.
void save_profile_picture(const Plan& plan, const std::string& png_path);

// Two sections through the volume, gray in `window`: the middle grid row (a pass, over the
// columns) and the middle grid column (across the passes), each with the upper surface US, the
// lower surface LS, the floor NLS and the waypoints of that row/column coloured by layer.
void save_layers_picture(const imaging::Volume& volume, const Plan& plan,
                         const imaging::Window& window, const std::string& png_path);

}  // namespace lamina::planner
