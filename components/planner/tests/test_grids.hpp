// Small hand-made surface grids for the planner's tests.
#pragma once

#include <functional>

#include "lamina/planner/surface_grid.hpp"

namespace lamina::planner::test {

// rows x cols lights at spacing_mm on the x/y plane, N_d = +z; upper(x, y) and lower(x, y)
// give the surface heights (z, mm).
inline SurfaceGrid make_grid(std::uint32_t rows, std::uint32_t cols, double spacing_mm,
                             const std::function<double(double, double)>& upper,
                             const std::function<double(double, double)>& lower) {
  SurfaceGrid g;
  g.volume_id = "test-volume";
  g.box_id = "test-box";
  g.rows = rows;
  g.cols = cols;
  g.up_image = Eigen::Vector3d::UnitZ();
  for (std::uint32_t r = 0; r < rows; ++r) {
    for (std::uint32_t c = 0; c < cols; ++c) {
      SurfaceCell cell;
      cell.row = r;
      cell.col = c;
      const double x = c * spacing_mm, y = r * spacing_mm;
      cell.upper_hit = cell.lower_hit = true;
      cell.upper_image_mm = Eigen::Vector3d(x, y, upper(x, y));
      cell.lower_image_mm = Eigen::Vector3d(x, y, lower(x, y));
      g.cells.push_back(cell);
    }
  }
  return g;
}

inline SurfaceGrid flat_grid(std::uint32_t rows, std::uint32_t cols, double spacing_mm,
                             double upper_z, double lower_z) {
  return make_grid(
      rows, cols, spacing_mm, [=](double, double) { return upper_z; },
      [=](double, double) { return lower_z; });
}

}  // namespace lamina::planner::test
