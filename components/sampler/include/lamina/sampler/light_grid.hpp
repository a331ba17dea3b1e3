// The homogeneous grid of "light sources" on the bounding box's upper and lower faces
// (METHOD §3, Eq. 1-2). Face lengths are measured in physical millimetres (T_image_box may
// scale the box unequally), so the grid is even in the patient, not in box units.
#pragma once

#include <cstdint>
#include <vector>

#include <Eigen/Core>

#include "lamina/imaging/bounding_box.hpp"

namespace lamina::sampler {

// Eq. 1-2: with s = b_l / b_w >= 1, n_w is the largest integer with (n_w + 1)(s n_w + 1) <= N.
// Lights: n_w + 1 across the width, floor(s n_w) + 1 along the length, corners included.
struct GridSize {
  std::uint32_t across_width = 0;  // n_w + 1
  std::uint32_t along_length = 0;  // floor(s n_w) + 1
  double aspect = 1.0;             // s
  std::uint32_t count() const { return across_width * along_length; }
};

// Throws core::InvalidArgument for N < 4, or a face length or width that is not positive and
// finite (a degenerate face).
GridSize grid_size(double face_length_mm, double face_width_mm, std::uint32_t max_points);

// One light: its grid cell and where it sits in box coordinates on the upper (+z) face; the
// lower-face light of the same cell has the same x, y at z = zs.
struct Light {
  std::uint32_t row = 0;  // index along the box y axis
  std::uint32_t col = 0;  // index along the box x axis
  double x_box = 0.0;
  double y_box = 0.0;
};

struct LightGrid {
  std::uint32_t rows = 0;     // along box y
  std::uint32_t cols = 0;     // along box x
  std::vector<Light> lights;  // row-major: cell index = row * cols + col
};

// The grid for a box: the longer physical edge of the z faces gets along_length lights. With
// inset_mm > 0 the lights span the face less a rim of that physical width, so the outermost
// rays run just inside the box walls rather than on them (see SamplerOptions::edge_inset_mm).
LightGrid make_light_grid(const imaging::BoundingBox& box, std::uint32_t max_points,
                          double inset_mm = 0.0);

// Physical lengths (mm) of the box's x and y edges.
Eigen::Vector2d face_edges_mm(const imaging::BoundingBox& box);

}  // namespace lamina::sampler
