#include "sample_conversions.hpp"

namespace lamina::roi {

void fill_mesh_sample(const Mesh& mesh, lamina::SurfaceMesh& sample) {
  sample.header().frame_id("I");
  sample.vertices_mm().assign(mesh.vertices_mm.begin(), mesh.vertices_mm.end());
  sample.triangles().assign(mesh.triangles.begin(), mesh.triangles.end());
}

Mesh mesh_from_sample(const lamina::SurfaceMesh& sample) {
  Mesh mesh;
  mesh.vertices_mm.assign(sample.vertices_mm().begin(), sample.vertices_mm().end());
  mesh.triangles.assign(sample.triangles().begin(), sample.triangles().end());
  return mesh;
}

}  // namespace lamina::roi
