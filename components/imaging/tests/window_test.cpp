#include "lamina/core/errors.hpp"
#include "lamina/imaging/window.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <stdexcept>

namespace lamina::imaging {
namespace {

TEST(Window, ReconstructionPresetValues) {
  const Window w = window_presets::kReconstruction;
  EXPECT_DOUBLE_EQ(w.gray(690.0), 0.5);
  EXPECT_DOUBLE_EQ(w.gray(240.0), 0.0);   // L - W/2
  EXPECT_DOUBLE_EQ(w.gray(1140.0), 1.0);  // L + W/2
  EXPECT_DOUBLE_EQ(w.gray(465.0), 0.25);
  EXPECT_DOUBLE_EQ(w.gray(-1000.0), 0.0);  // clamped
  EXPECT_DOUBLE_EQ(w.gray(3000.0), 1.0);
  // Isoline 170/255 is 840 HU under 690/900.
  EXPECT_NEAR(w.intensity_at_gray(window_presets::kReconstructionIsolineGray), 840.0, 1e-9);
  EXPECT_NEAR(w.gray(840.0), 170.0 / 255.0, 1e-12);
}

TEST(Window, VelocityPresetValues) {
  const Window w = window_presets::kVelocity;
  EXPECT_DOUBLE_EQ(w.level, 1150.0);
  EXPECT_DOUBLE_EQ(w.width, 190.0);
  EXPECT_DOUBLE_EQ(w.gray(1055.0), 0.0);
  EXPECT_DOUBLE_EQ(w.gray(1245.0), 1.0);
  EXPECT_NEAR(w.gray(1102.5), 0.25, 1e-12);
}

TEST(Window, RejectsNonPositiveWidth) {
  EXPECT_THROW((Window{100.0, 0.0}).gray(5.0), lamina::core::InvalidArgument);
  EXPECT_THROW((Window{100.0, -10.0}).gray(5.0), lamina::core::InvalidArgument);
  EXPECT_THROW((Window{std::nan(""), 10.0}).validate(), lamina::core::InvalidArgument);
  EXPECT_THROW((Window{0.0, 10.0}).intensity_at_gray(1.5), lamina::core::InvalidArgument);
}

}  // namespace
}  // namespace lamina::imaging
