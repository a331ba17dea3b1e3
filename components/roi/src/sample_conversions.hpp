// Between the IDL samples (lamina::BoundingBox, lamina::SurfaceMesh) and the algorithm's types.
// Glue only: this is one of the two files of the roi component that know the IDL types.
#pragma once

#include <string>

#include "imaging.h"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/roi/mesh.hpp"

namespace lamina::roi {

// T_image_box travels row-major (m[4 * row + col]). Not validated here: the caller validates.
imaging::BoundingBox box_from_sample(const lamina::BoundingBox& sample);
lamina::BoundingBox box_to_sample(const imaging::BoundingBox& box, std::uint32_t revision, const std::string& volume_id);

// Copies the mesh into the sample (frame_id "I"); the header's seq/source/stamp are the port's.
void fill_mesh_sample(const Mesh& mesh, lamina::SurfaceMesh& sample);
Mesh mesh_from_sample(const lamina::SurfaceMesh& sample);

}  // namespace lamina::roi
