// Eq. 16 and Eq. 20: limits, monotonicity, refusals.
#include <cmath>

#include <gtest/gtest.h>

#include "lamina/core/errors.hpp"
#include "lamina/planner/velocity.hpp"

using namespace lamina::planner;

TEST(Velocity, Eq20Limits) {
  VelocityOptions o;                                         // 10..25 mm/s, C_m 0.5
  EXPECT_DOUBLE_EQ(grinding_speed_mm_s(0.0, 1.0, o), 25.0);  // no bone, no depth: v_max
  for (double phi : {0.0, 0.3, 0.7, 1.0})
    EXPECT_DOUBLE_EQ(grinding_speed_mm_s(1.0, phi, o), 10.0);  // all cortical: v_min
  // By hand: F_v = 0.5, phi = 0.5: arccos(0.5) = pi/3, sqrt(0.25 - 0.0625) = 0.4330127.
  const double removal = M_PI / 3 - std::sqrt(0.1875);
  EXPECT_NEAR(grinding_speed_mm_s(0.5, 0.5, o), 0.5 * 15.0 * 0.5 / (0.5 + removal) + 10.0, 1e-12);
}

TEST(Velocity, MonotonicInForceAndInDepth) {
  VelocityOptions o;
  for (double cm : {0.1, 0.3, 0.5, 0.7, 0.9}) {
    o.c_m = cm;
    double last = 1e9;
    for (double fv = 0; fv <= 1.0 + 1e-12; fv += 0.05) {
      const double v = grinding_speed_mm_s(fv, 0.8, o);
      EXPECT_LE(v, last + 1e-12);
      last = v;
    }
    last = 1e9;
    for (double depth = 0; depth <= 1.5 + 1e-12; depth += 0.05) {
      const double v = grinding_speed_mm_s(0.3, phi_of_depth(depth, 1.5), o);
      EXPECT_LE(v, last + 1e-12) << "C_m " << cm << " depth " << depth;
      last = v;
    }
  }
}

TEST(Velocity, SmallerCmSlowsDeepCutsMore) {
  VelocityOptions a, b;
  a.c_m = 0.1;
  b.c_m = 0.9;
  EXPECT_LT(grinding_speed_mm_s(0.2, 0.5, a), grinding_speed_mm_s(0.2, 0.5, b));
}

TEST(Velocity, Refusals) {
  VelocityOptions o;
  o.c_m = 0;
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
  o.c_m = -0.5;
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
  o = VelocityOptions{};
  o.v_min_mm_s = 30;
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
  o = VelocityOptions{};
  o.mode = VelocityMode::Constant;
  o.constant_speed_mm_s = 40;
  EXPECT_THROW(o.validate(), lamina::core::InvalidArgument);
  EXPECT_THROW(phi_of_depth(2.0, 1.5),
               lamina::core::InvalidArgument);  // deeper than the burr radius
  EXPECT_THROW(phi_of_depth(-0.1, 1.5), lamina::core::InvalidArgument);
  EXPECT_DOUBLE_EQ(phi_of_depth(0.75, 1.5), 0.5);
}

TEST(Velocity, ConstantModeIgnoresTheImage) {
  VelocityOptions o;
  o.mode = VelocityMode::Constant;
  o.constant_speed_mm_s = 17.5;
  EXPECT_DOUBLE_EQ(grinding_speed_mm_s(0.0, 1.0, o), 17.5);
  EXPECT_DOUBLE_EQ(grinding_speed_mm_s(1.0, 0.2, o), 17.5);
}
