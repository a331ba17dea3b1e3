// The sampler component: casts the light grid's rays into the filtered ROI for the current
// bounding box and publishes the upper and lower lamina surface points.
//
// Ports (default topic; the parameter that sets it):
//   in  lamina/roi/box              lamina::BoundingBox   command  per box edit  (box_topic)
//   in  lamina/roi/filtered/info    lamina::VolumeInfo    latched  per box edit  (volume_prefix)
//   in  lamina/roi/filtered/chunks  lamina::VolumeChunk   bulk     per box edit  (volume_prefix)
//   out lamina/sampler/pairs        lamina::SurfacePairs  latched  per box edit  (pairs_topic)
//
// A filtered volume whose id names a box revision ("<box_id>@<revision>", set by the roi
// component) is used only with that revision of the box, so an edit never gets surface points
// from the previous box's volume. With `volume_prefix: lamina/volume` the sampler works on the
// unfiltered volume instead (no roi component in the composition).
//
// Parameters: box_topic, volume_prefix, pairs_topic, max_points (48), window_level (690),
// window_width (900), isoline_gray (170/255); see README.md.
#pragma once

#include "lamina/core/registry.hpp"

namespace lamina::sampler {

void register_components(core::ComponentRegistry& registry);

}  // namespace lamina::sampler
