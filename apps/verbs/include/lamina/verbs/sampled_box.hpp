// The imaging chain as the composed system runs it, for the verbs that work from files
// (`lamina plan`, `lamina bench grinding-sweep`): roi (crop, fill, median) then the sampler,
// giving the planner's surface grid with the same ids the components give it.
#pragma once

#include <cstdint>

#include "lamina/core/errors.hpp"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/imaging/volume.hpp"
#include "lamina/planner/surface_grid.hpp"
#include "lamina/sampler/sampler.hpp"

namespace lamina::verbs {

struct SampledBox {
  sampler::SurfaceSamples samples;
  planner::SurfaceGrid grid;  // volume id "<box>@<revision>", like the roi's filtered volume
  double roi_ms = 0, sample_ms = 0;
};

// Throws core::InvalidArgument for a bad box (see roi::extract_roi, sampler::sample_surfaces).
SampledBox sample_box(const imaging::Volume& volume, const imaging::BoundingBox& box,
                      std::uint32_t max_points, std::uint32_t box_revision);

}  // namespace lamina::verbs
