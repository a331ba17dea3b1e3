// Slices against voxels set to their own coordinates, so every value says where it came from.
#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/console/slices.hpp"

namespace lamina::console {
namespace {

imaging::Volume coded_volume() {
  imaging::Volume v({5, 4, 3}, {0.5, 0.75, 2.0}, {0, 0, 0}, Eigen::Matrix3d::Identity());
  for (std::uint32_t k = 0; k < 3; ++k)
    for (std::uint32_t j = 0; j < 4; ++j)
      for (std::uint32_t i = 0; i < 5; ++i)
        v(i, j, k) = static_cast<std::int16_t>(100 * k + 10 * j + i);
  return v;
}

TEST(Slices, EachAxisTakesTheRightPlane) {
  const auto v = coded_volume();
  const auto ax = extract_slice(v, SliceAxis::kAxial, 2);
  EXPECT_EQ(ax.width, 5u);
  EXPECT_EQ(ax.height, 4u);
  EXPECT_DOUBLE_EQ(ax.spacing_v_mm, 0.75);
  EXPECT_EQ(ax.voxels[3 * 5 + 4], 234);  // u = i = 4, v = j = 3
  const auto co = extract_slice(v, SliceAxis::kCoronal, 1);
  EXPECT_EQ(co.width, 5u);
  EXPECT_EQ(co.height, 3u);
  EXPECT_DOUBLE_EQ(co.spacing_v_mm, 2.0);
  EXPECT_EQ(co.voxels[2 * 5 + 3], 213);  // i = 3, j = 1, k = 2
  const auto sa = extract_slice(v, SliceAxis::kSagittal, 4);
  EXPECT_EQ(sa.width, 4u);
  EXPECT_EQ(sa.height, 3u);
  EXPECT_DOUBLE_EQ(sa.spacing_u_mm, 0.75);
  EXPECT_EQ(sa.voxels[1 * 4 + 2], 124);  // i = 4, j = 2, k = 1
  EXPECT_EQ(slice_count(v, SliceAxis::kSagittal), 5u);
}

TEST(Slices, OutOfRangeIndexIsAnError) {
  const auto v = coded_volume();
  EXPECT_THROW(extract_slice(v, SliceAxis::kAxial, 3), lamina::core::InvalidArgument);
  EXPECT_THROW(extract_slice(v, SliceAxis::kSagittal, -1), lamina::core::InvalidArgument);
  try {
    extract_slice(v, SliceAxis::kCoronal, 9);
  } catch (const lamina::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("0..3"), std::string::npos) << e.what();
  }
}

TEST(Slices, FrameCarriesGeometryAndVoxels) {
  const auto f =
      decode_frame(encode_slice(extract_slice(coded_volume(), SliceAxis::kAxial, 0), "vol"));
  EXPECT_EQ(f.header["kind"], "slice");
  EXPECT_EQ(f.header["axis"], "axial");
  EXPECT_EQ(f.header["width"], 5);
  ASSERT_EQ(f.arrays.size(), 1u);
  EXPECT_EQ(f.arrays[0].count, 20u);
  EXPECT_EQ(f.arrays[0].dtype, DType::kInt16);
}

}  // namespace
}  // namespace lamina::console
