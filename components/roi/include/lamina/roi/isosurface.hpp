// Isosurface of a volume at an intensity: VTK's vtkFlyingEdges3D run on the voxel buffer in
// place (no copy; vtkImageData borrows the buffer), in index space, and the vertices then
// mapped to physical image coordinates with the volume's origin, spacing and direction, so
// that oblique and anisotropic volumes come out in the right place. VTK's own vtkImageData
// (9.1) has a direction matrix, but vtkFlyingEdges3D ignores it; mapping ourselves is exact.
#pragma once

#include "lamina/imaging/volume.hpp"
#include "lamina/roi/mesh.hpp"

namespace lamina::roi {

// Triangles where the trilinear field crosses `isovalue` (intensity units of the volume).
// A field that never crosses gives an empty mesh, not an error: the caller decides.
// Throws core::InvalidArgument for a non-finite isovalue.
Mesh isosurface(const imaging::Volume& volume, double isovalue);

}  // namespace lamina::roi
