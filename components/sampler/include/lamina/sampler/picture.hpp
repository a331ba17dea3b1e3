// A picture of what the sampler did (PNG): two slices through the box (its x-z plane through
// the middle row of lights and its y-z plane through the middle column) in the window's gray,
// the box faces, each light's ray, the upper hits Q_m (green), the lower hits Q_n (red) and
// the misses (orange crosses at the light). OpenCV stays in this unit's source.
#pragma once

#include <string>

#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/volume.hpp"
#include "lamina/imaging/window.hpp"
#include "lamina/sampler/sampler.hpp"

namespace lamina::sampler {

// Throws std::runtime_error when the file cannot be written.
void save_samples_picture(const imaging::Volume& volume, const imaging::BoundingBox& box,
                          const SurfaceSamples& samples, const imaging::Window& window,
                          const std::string& png_path);

}  // namespace lamina::sampler
