#include "sample_conversions.hpp"

namespace lamina::roi {

imaging::BoundingBox box_from_sample(const lamina::BoundingBox& sample) {
  imaging::BoundingBox box;
  box.box_id = sample.box_id().to_string();
  for (int i = 0; i < 6; ++i) box.bounds_mm[i] = sample.bounds_mm()[i];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) box.T_image_box(r, c) = sample.T_image_box().m()[4 * r + c];
  }
  return box;
}

lamina::BoundingBox box_to_sample(const imaging::BoundingBox& box, std::uint32_t revision, const std::string& volume_id) {
  lamina::BoundingBox s;
  s.header().frame_id("I");
  s.box_id(box.box_id);
  s.revision(revision);
  for (int i = 0; i < 6; ++i) s.bounds_mm()[i] = box.bounds_mm[i];
  for (int r = 0; r < 4; ++r) {
    for (int c = 0; c < 4; ++c) s.T_image_box().m()[4 * r + c] = box.T_image_box(r, c);
  }
  s.volume_id(volume_id);
  return s;
}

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
