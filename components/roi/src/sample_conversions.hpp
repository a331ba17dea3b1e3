// Between the IDL SurfaceMesh sample and the algorithm's Mesh.
// Glue only: this is one of the two files of the roi component that know the IDL types.
#pragma once

#include <string>

#include "imaging.h"
#include "lamina/imaging/bounding_box.hpp"
#include "lamina/roi/mesh.hpp"

namespace lamina::roi {

// Boxes: imaging::box_from_idl / box_to_idl (components/imaging/dds), shared with the sampler.

// Copies the mesh into the sample (frame_id "I"); the header's seq/source/stamp are the port's.
void fill_mesh_sample(const Mesh& mesh, lamina::SurfaceMesh& sample);
Mesh mesh_from_sample(const lamina::SurfaceMesh& sample);

}  // namespace lamina::roi
