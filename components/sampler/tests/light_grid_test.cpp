#include "lamina/core/errors.hpp"
#include "lamina/sampler/light_grid.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

using namespace lamina::sampler;

TEST(LightGrid, Eq2WorkedValues) {
  // METHOD §3: a square face gives 6 x 6 = 36 for N = 48; s = 2 gives 5 x 9 = 45.
  const auto square = grid_size(20.0, 20.0, 48);
  EXPECT_EQ(square.across_width, 6u);
  EXPECT_EQ(square.along_length, 6u);
  EXPECT_EQ(square.count(), 36u);
  const auto twice = grid_size(20.0, 10.0, 48);
  EXPECT_EQ(twice.across_width, 5u);
  EXPECT_EQ(twice.along_length, 9u);
  EXPECT_EQ(twice.count(), 45u);
  // Eq. 2 is (n_w + 1)(s n_w + 1) <= N: the next n_w must not fit.
  for (double s : {1.0, 1.3, 2.0, 2.7, 4.0}) {
    for (std::uint32_t n : {10u, 48u, 100u, 10000u}) {
      const auto g = grid_size(10.0 * s, 10.0, n);
      const double nw = g.across_width - 1;
      EXPECT_LE((nw + 1) * (s * nw + 1), n + 1e-9) << s << " " << n;
      EXPECT_GT((nw + 2) * (s * (nw + 1) + 1), n) << s << " " << n;
      EXPECT_LE(g.count(), n);
    }
  }
}

TEST(LightGrid, TooFewPointsOrDegenerateFaceAreErrors) {
  EXPECT_THROW(grid_size(10, 10, 3), lamina::core::InvalidArgument);
  EXPECT_NO_THROW(grid_size(10, 10, 4));
  EXPECT_THROW(grid_size(0.0, 10, 48), lamina::core::InvalidArgument);
  EXPECT_THROW(grid_size(10, -1.0, 48), lamina::core::InvalidArgument);
  EXPECT_THROW(grid_size(std::nan(""), 10, 48), lamina::core::InvalidArgument);
  EXPECT_THROW(grid_size(100, 1, 4),
               lamina::core::InvalidArgument);  // s = 100 leaves one light across
}

TEST(LightGrid, CornersIncludedAndLengthFollowsPhysicalMillimetres) {
  lamina::imaging::BoundingBox box;
  box.box_id = "stretched";
  box.bounds_mm = {0, 10, 0, 10, -2, 2};
  // Unequal scaling: box x is stretched to 20 mm, so x is the long edge (s = 2).
  box.T_image_box.topLeftCorner<3, 3>() =
      Eigen::AngleAxisd(0.3, Eigen::Vector3d::UnitZ()).toRotationMatrix() *
      Eigen::Vector3d(2, 1, 1).asDiagonal();
  LightGrid grid;
  try {
    grid = make_light_grid(box, 48);
  } catch (const std::exception& e) {
    FAIL() << e.what();
  }
  EXPECT_EQ(grid.cols, 9u);
  EXPECT_EQ(grid.rows, 5u);
  ASSERT_EQ(grid.lights.size(), 45u);
  EXPECT_DOUBLE_EQ(grid.lights.front().x_box, 0.0);
  EXPECT_DOUBLE_EQ(grid.lights.front().y_box, 0.0);
  EXPECT_DOUBLE_EQ(grid.lights.back().x_box, 10.0);
  EXPECT_DOUBLE_EQ(grid.lights.back().y_box, 10.0);
  EXPECT_EQ(grid.lights[9].row, 1u);
  EXPECT_EQ(grid.lights[9].col, 0u);
}
