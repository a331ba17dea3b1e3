#include "lamina/registration/offset_correction.hpp"

#include <gtest/gtest.h>

#include <limits>

#include <Eigen/Geometry>

namespace lamina::registration {
namespace {

const Eigen::Vector3d kExpected(-487.7, -105.2, 192.4);
const Eigen::Vector3d kUp = Eigen::Vector3d(0.0, 0.6, 0.8);  // N_d tilted in R

TEST(OffsetCorrection, TheContactsDistanceAlongTheLineIsTheShiftOfTheImageInR) {
  OffsetCorrectionOptions o;
  // The bone met the bit 0.3 mm early (higher along N_d), the sideways part ignored.
  const Eigen::Vector3d side = kUp.cross(Eigen::Vector3d::UnitX()).normalized();
  auto c = correct_offset(kExpected, kUp, true, kExpected + 0.3 * kUp + 0.2 * side, o);
  ASSERT_TRUE(c.accepted) << c.refusal;
  EXPECT_NEAR(c.delta_mm, 0.3, 1e-12);
  EXPECT_LT((c.shift_robot_mm - 0.3 * kUp).norm(), 1e-12);
  // ... or late (lower): a negative shift.
  c = correct_offset(kExpected, kUp, true, kExpected - 0.45 * kUp, o);
  ASSERT_TRUE(c.accepted) << c.refusal;
  EXPECT_NEAR(c.delta_mm, -0.45, 1e-12);
  // The burr's depth at the contact force is added back when it was measured.
  o.detection_depth_mm = 0.05;
  c = correct_offset(kExpected, kUp, true, kExpected - 0.45 * kUp, o);
  EXPECT_NEAR(c.delta_mm, -0.40, 1e-12);
}

TEST(OffsetCorrection, BeyondTheLimitOrWithoutAContactTheRegistrationIsNotTrusted) {
  OffsetCorrectionOptions o;
  auto c = correct_offset(kExpected, kUp, true, kExpected + 1.3 * kUp, o);
  EXPECT_FALSE(c.accepted);
  EXPECT_NE(c.refusal.find("1.30 mm above"), std::string::npos) << c.refusal;
  EXPECT_NE(c.refusal.find("not trusted"), std::string::npos) << c.refusal;
  c = correct_offset(kExpected, kUp, true, kExpected - 1.01 * kUp, o);
  EXPECT_FALSE(c.accepted);
  EXPECT_NE(c.refusal.find("below"), std::string::npos) << c.refusal;
  // Just inside the limit: accepted.
  EXPECT_TRUE(correct_offset(kExpected, kUp, true, kExpected + 0.99 * kUp, o).accepted);
  c = correct_offset(kExpected, kUp, false, kExpected - 1.0 * kUp, o);
  EXPECT_FALSE(c.accepted);
  EXPECT_NE(c.refusal.find("no contact down to 1.00 mm"), std::string::npos) << c.refusal;
  const double nan = std::numeric_limits<double>::quiet_NaN();
  EXPECT_FALSE(correct_offset(kExpected, kUp, true, Eigen::Vector3d(nan, 0, 0), o).accepted);
  EXPECT_FALSE(correct_offset(kExpected, 2.0 * kUp, true, kExpected, o).accepted);
}

}  // namespace
}  // namespace lamina::registration
