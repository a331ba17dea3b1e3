// Stages 1-2 (crop and fill): exactly the voxels the box definition selects are kept, on a
// rotated, unequally scaled box checked against an independent hand computation; the crop has
// the right geometry; bad boxes and boxes outside the volume are errors.
#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include <cmath>
#include <numeric>

#include "lamina/core/errors.hpp"
#include "itk_median.hpp"
#include "lamina/imaging/phantom.hpp"
#include "lamina/roi/roi.hpp"

namespace {

using lamina::imaging::BoundingBox;
using lamina::imaging::Volume;
using lamina::roi::FillMode;
using lamina::roi::RoiOptions;

constexpr double kPi = 3.14159265358979323846;

// 1 mm voxels at integer physical coordinates (origin 0), every voxel a distinct positive value.
Volume numbered_volume(std::uint32_t n) {
  Volume v({n, n, n}, Eigen::Vector3d::Ones(), Eigen::Vector3d::Zero(), Eigen::Matrix3d::Identity(),
           std::int16_t{0});
  for (std::size_t i = 0; i < v.voxel_count(); ++i)
    v.data()[i] = static_cast<std::int16_t>(1 + i % 30000);
  return v;
}

// Box: centre (20, 21, 19) mm, rotated 30 degrees about z, scaled 3 x 1.5 x 1, bounds
// [-4, 4] x [-4, 4] x [-3, 3]: in image space 24 mm along the rotated x axis, 12 mm along the
// rotated y axis, 6 mm along z.
BoundingBox rotated_box() {
  BoundingBox b;
  b.box_id = "rotated";
  b.bounds_mm = {-4, 4, -4, 4, -3, 3};
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  Eigen::Matrix3d R;
  R << c, -s, 0, s, c, 0, 0, 0, 1;
  b.T_image_box.setIdentity();
  b.T_image_box.block<3, 3>(0, 0) = R * Eigen::Vector3d(3.0, 1.5, 1.0).asDiagonal();
  b.T_image_box.block<3, 1>(0, 3) = Eigen::Vector3d(20, 21, 19);
  return b;
}

// The definition, computed by hand (not with BoxMembership): undo the translation, rotate back
// by -30 degrees, divide by the scales, compare with the bounds.
bool inside_by_hand(const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - Eigen::Vector3d(20, 21, 19);
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  const double bx = (c * d.x() + s * d.y()) / 3.0, by = (-s * d.x() + c * d.y()) / 1.5, bz = d.z();
  return std::abs(bx) <= 4 && std::abs(by) <= 4 && std::abs(bz) <= 3;
}

// Distance of a point from the box surface in box units (for skipping points on a face).
double face_distance(const Eigen::Vector3d& p) {
  const Eigen::Vector3d d = p - Eigen::Vector3d(20, 21, 19);
  const double c = std::cos(kPi / 6), s = std::sin(kPi / 6);
  const double bx = (c * d.x() + s * d.y()) / 3.0, by = (-s * d.x() + c * d.y()) / 1.5, bz = d.z();
  return std::min(
      {std::abs(std::abs(bx) - 4), std::abs(std::abs(by) - 4), std::abs(std::abs(bz) - 3)});
}

RoiOptions fill_with(std::int16_t v) {
  RoiOptions o;
  o.fill_mode = FillMode::kValue;
  o.fill_value = v;
  return o;
}

}  // namespace

TEST(CropFill, RotatedUnequallyScaledBoxKeepsExactlyTheVoxelsOfTheDefinition) {
  const Volume v = numbered_volume(48);
  const auto crop = lamina::roi::crop_and_fill(v, rotated_box(), fill_with(-7));
  // Known points, worked by hand: (box coordinates) -> image mm = R * S * q + t.
  //  centre                          (0, 0, 0)        -> (20, 21, 19)  inside
  //  box x = +3.9 (11.7 mm along x') (3.9, 0, 0)      -> (30.13, 26.85, 19) is not a voxel centre;
  // use voxel centres instead: (30, 27, 19): d = (10, 6, 0), bx = (8.66 + 3)/3 = 3.887, by = (-5
  // + 5.196)/1.5 = 0.131 -> inside
  //  (31, 27, 19): bx = (9.526 + 3)/3 = 4.175 -> outside (beyond +x face)
  //  (20, 27, 19): d = (0, 6, 0), bx = 1, by = 5.196/1.5 = 3.464 -> inside
  //  (20, 28, 19): by = 6.062/1.5 = 4.041 -> outside (beyond +y face)
  //  (20, 21, 22): bz = 3 -> inside (on the face; faces are included)
  //  (20, 21, 23): bz = 4 -> outside
  struct Known {
    Eigen::Vector3i index;
    bool inside;
  };
  const Known known[] = {{{20, 21, 19}, true},  {{30, 27, 19}, true},  {{31, 27, 19}, false},
                         {{20, 27, 19}, true},  {{20, 28, 19}, false}, {{20, 21, 22}, true},
                         {{20, 21, 23}, false}, {{10, 15, 16}, true},  {{9, 15, 16}, false}};
  for (const auto& k : known) {
    const Eigen::Vector3d p = k.index.cast<double>();  // 1 mm voxels at the origin: index == mm
    ASSERT_EQ(inside_by_hand(p), k.inside)
        << "the hand computation disagrees with the table at " << p.transpose();
    const Eigen::Vector3i c =
        k.index -
        Eigen::Vector3i(crop.offset_voxels[0], crop.offset_voxels[1], crop.offset_voxels[2]);
    const bool in_crop = (c.array() >= 0).all() && c.x() < int(crop.volume.dims()[0]) &&
                         c.y() < int(crop.volume.dims()[1]) && c.z() < int(crop.volume.dims()[2]);
    if (!in_crop) {
      EXPECT_FALSE(k.inside) << p.transpose() << " is inside the box but outside the crop";
      continue;
    }
    const auto value = crop.volume(c.x(), c.y(), c.z());
    EXPECT_EQ(value != -7, k.inside) << "voxel " << p.transpose();
    if (k.inside) {
      EXPECT_EQ(value, v(k.index.x(), k.index.y(), k.index.z())) << "kept voxel changed";
    }
  }
  // Every voxel of the volume (outside the crop counts as filled), against the hand computation.
  std::size_t kept = 0;
  for (std::uint32_t k = 0; k < 48; ++k) {
    for (std::uint32_t j = 0; j < 48; ++j) {
      for (std::uint32_t i = 0; i < 48; ++i) {
        const Eigen::Vector3d p(i, j, k);
        const long ci = long(i) - crop.offset_voxels[0], cj = long(j) - crop.offset_voxels[1],
                   ck = long(k) - crop.offset_voxels[2];
        const bool in_crop = ci >= 0 && cj >= 0 && ck >= 0 && ci < long(crop.volume.dims()[0]) &&
                             cj < long(crop.volume.dims()[1]) && ck < long(crop.volume.dims()[2]);
        const bool selected = in_crop && crop.volume(ci, cj, ck) != -7;
        kept += selected;
        if (face_distance(p) < 1e-6) continue;  // on a face: rounding may go either way
        ASSERT_EQ(selected, inside_by_hand(p)) << "voxel " << p.transpose();
      }
    }
  }
  EXPECT_EQ(kept, crop.in_box_voxels);
  // Volume of the box: 24 x 12 mm in x-y; in z the faces z = 16 and z = 22 lie on voxel planes and
  // are included, so 7 planes of 24 x 12 = 2016 voxels, give or take the slanted x-y faces.
  EXPECT_NEAR(double(kept), 2016.0, 60.0);
}

TEST(CropFill, CropIsTheHullPlusTheMedianMarginWithTheRightGeometry) {
  Volume v = numbered_volume(40);
  BoundingBox b;
  b.box_id = "axis";
  b.bounds_mm = {10.2, 20.0, 5.0, 9.9, 30.0, 39.9};  // z reaches the last slice: margin clamped
  const auto crop = lamina::roi::crop_and_fill(v, b, fill_with(-1000));
  // In-box voxel centres: x 11..20, y 5..9, z 30..39; plus one voxel each side, clamped at z = 39.
  EXPECT_EQ(crop.offset_voxels, (std::array<std::uint32_t, 3>{10, 4, 29}));
  EXPECT_EQ(crop.volume.dims(), (lamina::imaging::Dims{12, 7, 11}));
  EXPECT_EQ(crop.in_box_voxels, 10u * 5u * 10u);
  EXPECT_TRUE(crop.volume.origin_mm().isApprox(Eigen::Vector3d(10, 4, 29)));
  EXPECT_EQ(crop.volume(0, 3, 5), -1000);         // the margin is filled
  EXPECT_EQ(crop.volume(1, 1, 1), v(11, 5, 30));  // first in-box voxel kept
  EXPECT_EQ(crop.volume(11, 6, 10), -1000);
}

TEST(CropFill, DefaultFillIsTheInBoxMinimum) {
  Volume v = numbered_volume(20);
  v(6, 6, 6) = -321;   // inside the box
  v(1, 1, 1) = -2000;  // outside: must not matter
  BoundingBox b;
  b.box_id = "min";
  b.bounds_mm = {4, 8, 4, 8, 4, 8};
  const auto crop = lamina::roi::crop_and_fill(v, b, RoiOptions{});
  EXPECT_EQ(crop.fill_value, -321);
}

TEST(CropFill, MarginMakesTheCropEqualToFilteringTheWholeVolume) {
  // Fill the whole volume by the definition and filter it with ITK: the ROI pipeline on the
  // crop must give the same voxels (the margin is what makes this true at the box boundary).
  lamina::imaging::PhantomOptions po;
  po.spacing_mm = Eigen::Vector3d(0.6, 0.6, 0.6);
  po.direction = lamina::imaging::rotation_about_axis(Eigen::Vector3d(1, 2, 3), 20.0);
  const lamina::imaging::PhantomModel model(po);
  const Volume v = lamina::imaging::generate_phantom(model);
  BoundingBox box = model.default_box();
  // Unequal scaling and a rotation on top of the anatomical frame.
  Eigen::Matrix4d extra = Eigen::Matrix4d::Identity();
  extra.block<3, 3>(0, 0) = lamina::imaging::rotation_about_axis(Eigen::Vector3d(0, 1, 1), 15.0) *
                            Eigen::Vector3d(1.2, 0.8, 1.1).asDiagonal();
  box.T_image_box = box.T_image_box * extra;
  const auto result = lamina::roi::extract_roi(v, box, fill_with(-1000));

  Volume filled = v;
  const lamina::imaging::BoxMembership m(box);
  for (std::uint32_t k = 0; k < v.dims()[2]; ++k)
    for (std::uint32_t j = 0; j < v.dims()[1]; ++j)
      for (std::uint32_t i = 0; i < v.dims()[0]; ++i)
        if (!m.contains(v.index_to_physical(Eigen::Vector3d(i, j, k)))) filled(i, j, k) = -1000;
  const Volume expected = lamina::roi::reference::itk_median3x3x3(filled);
  const auto& d = result.filtered.dims();
  std::size_t differing = 0;
  for (std::uint32_t k = 0; k < d[2]; ++k)
    for (std::uint32_t j = 0; j < d[1]; ++j)
      for (std::uint32_t i = 0; i < d[0]; ++i)
        differing += result.filtered(i, j, k) != expected(i + result.offset_voxels[0],
                                                          j + result.offset_voxels[1],
                                                          k + result.offset_voxels[2]);
  EXPECT_EQ(differing, 0u);
  EXPECT_GT(result.in_box_voxels, 1000u);
  // And the crop sits where its voxels came from.
  const Eigen::Vector3d o = v.index_to_physical(
      Eigen::Vector3d(result.offset_voxels[0], result.offset_voxels[1], result.offset_voxels[2]));
  EXPECT_LT((result.filtered.origin_mm() - o).norm(), 1e-9);
}

TEST(CropFill, BoxOutsideTheVolumeIsAnError) {
  const Volume v = numbered_volume(16);
  BoundingBox b;
  b.box_id = "far";
  b.bounds_mm = {100, 110, 0, 5, 0, 5};
  try {
    (void)lamina::roi::extract_roi(v, b);
    FAIL() << "a box outside the volume must not succeed";
  } catch (const lamina::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("outside the volume"), std::string::npos) << e.what();
  }
  // Overlapping the hull but between voxel centres: no voxel is inside.
  b.box_id = "thin";
  b.bounds_mm = {3.2, 3.8, 2, 6, 2, 6};
  try {
    (void)lamina::roi::extract_roi(v, b);
    FAIL() << "a box containing no voxel centre must not succeed";
  } catch (const lamina::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find("no voxel centre"), std::string::npos) << e.what();
  }
  // A rotated box whose hull touches the volume but whose body does not.
  BoundingBox r = rotated_box();
  r.T_image_box.block<3, 1>(0, 3) = Eigen::Vector3d(-9.5, -9.5, 8);
  EXPECT_THROW((void)lamina::roi::extract_roi(v, r), lamina::core::InvalidArgument);
}

TEST(CropFill, BadBoxesAndOptionsAreClearErrors) {
  const Volume v = numbered_volume(16);
  BoundingBox good;
  good.box_id = "ok";
  good.bounds_mm = {2, 8, 2, 8, 2, 8};
  BoundingBox nan = good;
  nan.bounds_mm[3] = std::nan("");
  BoundingBox flat = good;
  flat.bounds_mm[5] = flat.bounds_mm[4];
  BoundingBox negative = good;
  negative.bounds_mm[1] = 1;
  BoundingBox singular = good;
  singular.T_image_box(2, 2) = 0;
  BoundingBox nan_t = good;
  nan_t.T_image_box(0, 3) = std::nan("");
  for (const auto* b : {&nan, &flat, &negative, &singular, &nan_t}) {
    EXPECT_THROW((void)lamina::roi::extract_roi(v, *b), lamina::core::InvalidArgument);
  }
  RoiOptions o;
  o.isoline_gray = 1.0;
  EXPECT_THROW((void)lamina::roi::extract_roi(v, good, o), lamina::core::InvalidArgument);
  o.isoline_gray = 0.5;
  o.window.width = 0;
  EXPECT_THROW((void)lamina::roi::extract_roi(v, good, o), lamina::core::InvalidArgument);
}
