// The triangle mesh the ROI component produces: the surface of the bone inside the box, in
// physical image coordinates (frame I, LPS, mm), and its export to the formats 3D Slicer and
// ParaView open (STL, PLY, VTP). Plain arrays so that the DDS glue copies them straight into
// lamina::SurfaceMesh; VTK stays inside src/vtk_surface.cpp.
#pragma once

#include <cstddef>
#include <cstdint>
#include <string>
#include <vector>

#include "lamina/imaging/volume.hpp"

namespace lamina::roi {

struct Mesh {
  std::vector<float> vertices_mm;        // x y z per vertex, frame I
  std::vector<std::uint32_t> triangles;  // three vertex indices per triangle

  std::size_t vertex_count() const { return vertices_mm.size() / 3; }
  std::size_t triangle_count() const { return triangles.size() / 3; }
  bool empty() const { return triangles.empty(); }
  // Axis-aligned bounds of the vertices (both zero for an empty mesh).
  imaging::PhysicalBounds bounds() const;
  // Total triangle area in mm^2.
  double area_mm2() const;
};

// Writes the mesh by extension: .stl (binary), .ply (binary), .vtp (VTK XML, binary appended).
// Coordinates are written as they are, LPS mm; the STL header and the PLY comments say
// "SPACE=LPS", which is how 3D Slicer (>= 4.11) tags and reads model coordinates.
// Throws core::InvalidArgument for any other extension (naming it) or an empty mesh, and
// std::runtime_error when the file cannot be written.
void save_mesh(const Mesh& mesh, const std::string& path);

// Reads back what save_mesh wrote (the same three formats), for tests and tools. Throws
// core::InvalidArgument for an unknown extension, std::runtime_error for an unreadable file.
Mesh load_mesh(const std::string& path);

}  // namespace lamina::roi
