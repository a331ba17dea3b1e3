#include "lamina/roi/mesh.hpp"

#include <Eigen/Geometry>

#include <algorithm>

namespace lamina::roi {

imaging::PhysicalBounds Mesh::bounds() const {
  imaging::PhysicalBounds b;
  if (vertices_mm.empty()) return b;
  b.min_mm = b.max_mm = Eigen::Vector3d(vertices_mm[0], vertices_mm[1], vertices_mm[2]);
  for (std::size_t v = 0; v < vertex_count(); ++v) {
    const Eigen::Vector3d p(vertices_mm[3 * v], vertices_mm[3 * v + 1], vertices_mm[3 * v + 2]);
    b.min_mm = b.min_mm.cwiseMin(p);
    b.max_mm = b.max_mm.cwiseMax(p);
  }
  return b;
}

double Mesh::area_mm2() const {
  const auto vertex = [this](std::uint32_t i) {
    return Eigen::Vector3d(vertices_mm[3 * i], vertices_mm[3 * i + 1], vertices_mm[3 * i + 2]);
  };
  double area = 0.0;
  for (std::size_t t = 0; t < triangle_count(); ++t) {
    const Eigen::Vector3d a = vertex(triangles[3 * t]);
    area += 0.5 * (vertex(triangles[3 * t + 1]) - a).cross(vertex(triangles[3 * t + 2]) - a).norm();
  }
  return area;
}

}  // namespace lamina::roi
