#include "lamina/core/errors.hpp"
#include "lamina/imaging/bounding_box.hpp"

#include <Eigen/Geometry>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <stdexcept>
#include <string>

namespace lamina::imaging {
namespace {

// Rotated by 30 degrees about an oblique axis, scaled 2 x 1 x 0.5, translated.
BoundingBox rotated_scaled_box() {
  BoundingBox b;
  b.box_id = "lamina";
  b.bounds_mm = {-1.0, 1.0, -2.0, 2.0, 0.0, 3.0};
  const Eigen::Matrix3d R =
      Eigen::AngleAxisd(M_PI / 6.0, Eigen::Vector3d(1, 1, 0).normalized()).toRotationMatrix();
  b.T_image_box.block<3, 3>(0, 0) = R * Eigen::Vector3d(2.0, 1.0, 0.5).asDiagonal();
  b.T_image_box.block<3, 1>(0, 3) = Eigen::Vector3d(10.0, -20.0, 5.0);
  return b;
}

Eigen::Vector3d to_image(const BoundingBox& b, const Eigen::Vector3d& q_box) {
  return (b.T_image_box * q_box.homogeneous()).head<3>();
}

TEST(BoundingBox, ContainsOnRotatedUnequallyScaledBox) {
  const BoundingBox b = rotated_scaled_box();
  ASSERT_NO_THROW(b.validate());
  const BoxMembership m(b);
  struct Case {
    Eigen::Vector3d q_box;
    bool inside;
  };
  const Case cases[] = {
      {{0, 0, 1.5}, true},    {{0.99, 1.99, 2.99}, true}, {{1.01, 0, 1}, false},
      {{0, -2.01, 1}, false}, {{0, 0, -0.01}, false},     {{0, 0, 3.01}, false},
      {{-1, -2, 0}, true},    {{1, 2, 3}, true},  // corners are inclusive
  };
  for (const Case& c : cases) {
    const Eigen::Vector3d p = to_image(b, c.q_box);
    EXPECT_EQ(b.contains(p), c.inside) << c.q_box.transpose();
    EXPECT_EQ(m.contains(p), c.inside) << c.q_box.transpose();
  }
  // Scaling matters: the box x extent is 2 box units = 4 mm in the image along R*e_x, so a
  // point 3 mm out along that axis is inside, 5 mm out is not.
  const Eigen::Vector3d centre = to_image(b, {0, 0, 1.5});
  const Eigen::Vector3d ex = b.T_image_box.block<3, 1>(0, 0).normalized();
  EXPECT_TRUE(b.contains(centre + 1.9 * ex));
  EXPECT_FALSE(b.contains(centre + 2.1 * ex));
  // z extent is 3 box units * 0.5 = 1.5 mm.
  const Eigen::Vector3d ez = b.z_axis_image();
  EXPECT_NEAR(ez.norm(), 1.0, 1e-12);
  EXPECT_TRUE(b.contains(centre + 0.7 * ez));
  EXPECT_FALSE(b.contains(centre + 0.8 * ez));
  EXPECT_TRUE(b.corners_image_mm()[7].isApprox(to_image(b, {1, 2, 3}), 1e-12));
}

TEST(BoundingBox, RejectsBadBoxes) {
  auto expect_bad = [](BoundingBox b, const std::string& needle) {
    try {
      b.validate();
      ADD_FAILURE() << "accepted a bad box (" << needle << ")";
    } catch (const lamina::core::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
    }
  };
  BoundingBox b = rotated_scaled_box();
  b.bounds_mm[3] = std::nan("");
  expect_bad(b, "not finite");
  b = rotated_scaled_box();
  b.bounds_mm[1] = b.bounds_mm[0];
  expect_bad(b, "xe");
  b = rotated_scaled_box();
  b.bounds_mm[5] = -1.0;
  expect_bad(b, "ze");
  b = rotated_scaled_box();
  b.T_image_box.block<3, 1>(0, 2).setZero();
  expect_bad(b, "singular");
  b = rotated_scaled_box();
  b.T_image_box(3, 0) = 0.1;
  expect_bad(b, "last row");
  b = rotated_scaled_box();
  b.T_image_box(1, 1) = INFINITY;
  expect_bad(b, "not finite");
  b = rotated_scaled_box();
  b.box_id.clear();
  expect_bad(b, "box_id");
}

TEST(BoundingBox, JsonRoundTripIsExact) {
  const BoundingBox b = rotated_scaled_box();
  const BoundingBox r = box_from_json(box_to_json(b));
  EXPECT_EQ(r.box_id, b.box_id);
  EXPECT_EQ(r.bounds_mm, b.bounds_mm);
  EXPECT_EQ(r.T_image_box, b.T_image_box);
}

TEST(BoundingBox, JsonErrorsNameTheField) {
  auto expect_bad = [](const std::string& text, const std::string& needle) {
    try {
      box_from_json(text, "'test.json'");
      ADD_FAILURE() << "accepted " << text;
    } catch (const lamina::core::InvalidArgument& e) {
      EXPECT_NE(std::string(e.what()).find(needle), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("test.json"), std::string::npos) << e.what();
    }
  };
  const std::string T = R"("T_image_box": [[1,0,0,0],[0,1,0,0],[0,0,1,0],[0,0,0,1]])";
  expect_bad("{not json", "not valid JSON");
  expect_bad(R"({"bounds_mm": [0,1,0,1,0,1], )" + T + "}", "box_id");
  expect_bad(R"({"box_id": "a", "bounds_mm": [0,1,0,1,0], )" + T + "}", "bounds_mm");
  expect_bad(R"({"box_id": "a", "bounds_mm": [0,1,0,1,0,"x"], )" + T + "}", "bounds_mm'[5]");
  expect_bad(R"({"box_id": "a", "bounds_mm": [0,1,0,1,0,1]})", "T_image_box");
  expect_bad(
      R"({"box_id": "a", "bounds_mm": [0,1,0,1,0,1], "T_image_box": [[1,0,0,0],[0,1,0,0],[0,0,1,0]]})",
      "T_image_box");
  expect_bad(R"({"box_id": "a", "bounds_mm": [0,1,1,1,0,1], )" + T + "}", "ye");
}

TEST(BoundingBox, FileRoundTripAndMissingFile) {
  const std::string path = ::testing::TempDir() + "/lamina_box_test.json";
  save_box_json(rotated_scaled_box(), path);
  EXPECT_EQ(load_box_json(path).T_image_box, rotated_scaled_box().T_image_box);
  std::ofstream(path) << R"({"box_id": "x", "bounds_mm": [0,1,0,1,0,1]})";
  try {
    load_box_json(path);
    ADD_FAILURE();
  } catch (const lamina::core::InvalidArgument& e) {
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  EXPECT_THROW(load_box_json(path), std::runtime_error);
}

}  // namespace
}  // namespace lamina::imaging
