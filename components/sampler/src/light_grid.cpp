#include "lamina/sampler/light_grid.hpp"

#include <algorithm>
#include <cmath>
#include <sstream>
#include <stdexcept>

#include "lamina/core/errors.hpp"

namespace lamina::sampler {

GridSize grid_size(double face_length_mm, double face_width_mm, std::uint32_t max_points) {
  if (max_points < 4) {
    throw core::InvalidArgument(
        "maximum point count N must be at least 4 (two lights per side), got " +
        std::to_string(max_points));
  }
  if (!(face_length_mm > 0.0) || !(face_width_mm > 0.0) || !std::isfinite(face_length_mm) ||
      !std::isfinite(face_width_mm)) {
    std::ostringstream os;
    os << "degenerate box face: edges " << face_length_mm << " x " << face_width_mm << " mm";
    throw core::InvalidArgument(os.str());
  }
  const double b_l = std::max(face_length_mm, face_width_mm);
  const double b_w = std::min(face_length_mm, face_width_mm);
  const double s = b_l / b_w;
  // (n + 1)(s n + 1) grows with n, so the largest admissible n is found by counting up; n = 1
  // always fits for N >= 4 only when s <= 1, so start at 0 and accept n = 0 as "corners only".
  std::uint32_t n = 0;
  auto fits = [&](std::uint32_t k) {
    return (static_cast<double>(k) + 1.0) * (s * static_cast<double>(k) + 1.0) <=
           static_cast<double>(max_points) + 1e-9;
  };
  while (fits(n + 1)) ++n;
  GridSize g;
  g.aspect = s;
  g.across_width = n + 1;
  g.along_length = static_cast<std::uint32_t>(std::floor(s * n + 1e-9)) + 1;
  if (g.across_width < 2 || g.along_length < 2) {
    std::ostringstream os;
    os << "N = " << max_points << " is too small for a face of aspect " << s
       << " (needs at least 2 x 2 lights)";
    throw core::InvalidArgument(os.str());
  }
  return g;
}

Eigen::Vector2d face_edges_mm(const imaging::BoundingBox& box) {
  const Eigen::Matrix3d A = box.T_image_box.topLeftCorner<3, 3>();
  const auto& b = box.bounds_mm;
  return {(A * Eigen::Vector3d(b[1] - b[0], 0, 0)).norm(),
          (A * Eigen::Vector3d(0, b[3] - b[2], 0)).norm()};
}

LightGrid make_light_grid(const imaging::BoundingBox& box, std::uint32_t max_points,
                          double inset_mm) {
  box.validate();
  const Eigen::Vector2d edges = face_edges_mm(box);
  const GridSize g =
      grid_size(std::max(edges.x(), edges.y()), std::min(edges.x(), edges.y()), max_points);
  LightGrid grid;
  const bool x_is_length = edges.x() >= edges.y();
  grid.cols = x_is_length ? g.along_length : g.across_width;
  grid.rows = x_is_length ? g.across_width : g.along_length;
  const auto& b = box.bounds_mm;
  // The rim in box units along x and y (the box may scale each axis differently); never more
  // than a quarter of the face, so a tiny box still gets a grid.
  const double ix = std::min(inset_mm * (b[1] - b[0]) / edges.x(), 0.25 * (b[1] - b[0]));
  const double iy = std::min(inset_mm * (b[3] - b[2]) / edges.y(), 0.25 * (b[3] - b[2]));
  const double x0 = b[0] + ix, x1 = b[1] - ix, y0 = b[2] + iy, y1 = b[3] - iy;
  grid.lights.reserve(static_cast<size_t>(grid.rows) * grid.cols);
  for (std::uint32_t r = 0; r < grid.rows; ++r) {
    for (std::uint32_t c = 0; c < grid.cols; ++c) {
      Light l;
      l.row = r;
      l.col = c;
      l.x_box = x0 + (x1 - x0) * c / (grid.cols - 1);
      l.y_box = y0 + (y1 - y0) * r / (grid.rows - 1);
      grid.lights.push_back(l);
    }
  }
  return grid;
}

}  // namespace lamina::sampler
